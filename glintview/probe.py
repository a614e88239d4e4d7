"""The ruler's adapter to the renderer: render the probe scene and measure it.

A sweep point is a set of parameter changes applied to ``scenes/probe.toml``;
:func:`measure_point` renders its ``ndf-ratio`` view (at several uv offsets
when more independent pixels are wanted) and returns the exact model beside
the measured figures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Mapping

import numpy as np

from glintview import ruler
from glintview.errors import WorkFailed
from glintview.scene import Scene
from glintview.session import Session

# Independent repeats move the texture by a whole number of uv units far
# beyond the footprint, so that no texture cell is shared between repeats.
REPEAT_SHIFT = 64.0


@dataclass(frozen=True)
class Point:
    changes: Mapping[str, object]
    model: ruler.Model
    figures: ruler.Figures


def repeat_shift(values: Mapping[str, object]) -> float:
    """A whole number of uv units beyond the plane's span, so that repeats share no texture cell."""
    span = 1.5 * values["probe.extent"] / math.cos(math.radians(values["probe.tilt"]))
    return max(REPEAT_SHIFT, REPEAT_SHIFT * math.ceil(2.0 * span / REPEAT_SHIFT))


def ndf_ratio(session: Session, scene: Scene, size: int) -> np.ndarray:
    """The probe's X = D~ / D_g per pixel; every pixel must show the plane (a gap would read as X = 0)."""
    session.renderer.render(scene.with_values({"render.view": "ndf-ratio"}), None, (size, size))
    hdr = session.renderer.read_hdr()
    if not np.all(hdr[..., 3] == 1.0):
        raise WorkFailed(f"{scene.label}: the probe plane does not cover the whole image "
                         f"({np.mean(hdr[..., 3] != 1.0):.1%} of the pixels are background)")
    return hdr[..., 0]


def view_image(session: Session, scene: Scene, view: str, size: int) -> np.ndarray:
    session.renderer.render(scene.with_values({"render.view": view}), None, (size, size))
    return session.renderer.read_hdr()[..., 0]


def repeats_for(m: ruler.Model, size: int, target_se: float, most: int = 64) -> int:
    """Independent images needed for a standard error of the mean of ``target_se``.

    Under the exact model a pixel has standard deviation sigma; neighbouring
    pixels share texture cells, which we allow for with a factor
    ruler.CORRELATION_ALLOWANCE on the variance of the mean (measured: the
    batch-means SE is 1.2 to 1.8 times the iid one at these footprints).
    """
    if not math.isfinite(m.sigma):
        return most
    pixels = ruler.CORRELATION_ALLOWANCE * (m.sigma / target_se) ** 2
    return max(1, min(most, math.ceil(pixels / (size * size))))


def measure_point(session: Session, base: Scene, changes: Mapping[str, object], size: int = 128,
                  repeats: int | None = None, target_se: float = 0.004) -> Point:
    """Render and measure one sweep point; ``repeats`` None chooses enough images for ``target_se``."""
    scene = base.with_values(dict(changes))
    if repeats is None:
        repeats = repeats_for(ruler.model(scene.values, size), size, target_se)
    offset = scene.values["probe.uv_offset"]
    shift = repeat_shift(scene.values)
    images = [ndf_ratio(session, scene.with_values({"probe.uv_offset": offset + shift * r}), size)
              for r in range(repeats)]
    m = ruler.model(scene.values, size)
    return Point(changes=dict(changes), model=m, figures=ruler.measure(images, m))


def default_sweep(values: Mapping[str, object]) -> list[dict]:
    """docs/accuracy.md section 2 in a form that runs in seconds: one axis at a time.

    Footprint size over 8 octaves in quarter-octave steps (crossing every
    level transition), tilts 0 to 80 degrees, uv offsets 0, 1e3, 1e5, 1e7,
    alpha_l / alpha_g from 0.05 to 0.9 and two anisotropic roughnesses; the
    other settings are the scene's.
    """
    extent = values["probe.extent"]
    points: list[dict] = []
    # A over 8 octaves in quarter octaves: the linear size over 4 octaves in
    # eighths, crossing four level transitions with eight points each
    for k in range(0, 33):
        points.append({"probe.extent": extent * 2.0 ** (k / 8.0 - 2.0)})
    for tilt in (30.0, 60.0, 75.0, 80.0):
        # the light follows the view's mirror direction (10 degrees higher),
        # so the half vector stays near the normal, where glints are
        points.append({"probe.tilt": tilt, "light.elevation": min(90.0 - tilt + 10.0, 90.0), "light.azimuth": -90.0})
    for offset in (1e3, 1e5, 1e7):
        points.append({"probe.uv_offset": offset})
    ag = values["material.roughness"]
    for ratio in (0.05, 0.2, 0.5, 0.9):
        points.append({"material.micro_roughness": tuple(a * ratio for a in ag)})
    # anisotropic roughness (the exact model per axis: ruler.p22), stretched
    # 3:1 one way and the other, the light on either side
    for (gu, gv), (lu, lv), az in (((0.15, 0.45), (0.03, 0.06), 90.0), ((0.4, 0.2), (0.08, 0.02), -90.0)):
        points.append({"material.roughness": (gu, gv), "material.micro_roughness": (lu, lv), "light.azimuth": az})
    return points


def run_sweep(session: Session, base: Scene, points: Iterable[Mapping], size: int, repeats: int | None = None,
              progress=None, target_se: float = 0.004) -> list[Point]:
    points = list(points)
    out = []
    for i, changes in enumerate(points):
        out.append(measure_point(session, base, changes, size, repeats, target_se))
        if progress:
            progress(i + 1, len(points))
    return out
