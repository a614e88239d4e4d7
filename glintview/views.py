"""What the shading pass can write (``render.view``), and how each is shown.

The tonemap pass colours the scalar views with the ramp below over
[lo, hi] (log2 of the value where ``log``); the viewer's legend draws from
the same numbers, so the picture and its legend cannot disagree.
"""

from dataclasses import dataclass


@dataclass(frozen=True)
class View:
    name: str
    doc: str
    lo: float = 0.0
    hi: float = 1.0
    log: bool = False  # ramp over log2(value)

    def ramp_position(self, value: float) -> float:
        import math

        v = math.log2(max(value, 1e-30)) if self.log else value
        return min(max((v - self.lo) / (self.hi - self.lo), 0.0), 1.0)


VIEWS = (
    View("beauty", "the image: F G D~ / (4 n.l n.v) times the light, tonemapped"),
    View("ndf-ratio", "X = D~ / D_g(h): the glint NDF over the smooth NDF (docs/accuracy.md); 1 means smooth", -4.0, 4.0, True),
    View("level", "continuous level of detail: log2 of the texture cell size", -16.0, 0.0),
    View("cells", "texture cells evaluated for the pixel", 0.0, 64.0),
    View("expected", "expected reflecting microdetails N P_g in the footprint", -7.0, 14.0, True),
    View("anisotropy", "footprint anisotropy after the clamp", 0.0, 4.0, True),
    View("points", "microdetails placed and tested against the footprint for the pixel", 0.0, 64.0),
)

NAMES = tuple(v.name for v in VIEWS)


def by_name(name: str) -> View:
    return VIEWS[NAMES.index(name)]


def index(name: str) -> int:
    return NAMES.index(name)


# The ramp of the scalar views: (position, linear RGB) stops, shared with
# shaders/tonemap.frag (which receives them as uniforms).
RAMP = (
    (0.00, (0.0, 0.0, 0.0)),
    (0.25, (0.05, 0.05, 0.45)),
    (0.50, (0.65, 0.10, 0.45)),
    (0.75, (1.00, 0.55, 0.05)),
    (1.00, (1.00, 1.00, 0.85)),
)
