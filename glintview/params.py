"""Parameters: each declared once, and that declaration drives everything else.

A :class:`Param` carries the name (the scene file's dotted key), type,
default, range, slider scale, unit and a one-line meaning. The same object
validates scene files and ``--set`` values, feeds the uniform of the same
name, and builds the viewer's slider. Core parameters are declared in this
module; a glint method declares its own switches in its GLSL file
(``// @param`` lines, see :mod:`glintview.methods`).
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Iterable, Iterator, Mapping

from glintview.errors import BadInput

KINDS = ("float", "int", "bool", "choice", "vec2", "vec3", "rgb", "file")


@dataclass(frozen=True)
class Param:
    key: str  # dotted scene key, e.g. "material.density"
    kind: str  # one of KINDS
    default: object
    doc: str  # one line: what it means to a user
    lo: float | None = None
    hi: float | None = None
    scale: str = "linear"  # "linear" or "log": how a slider moves through the range
    unit: str = ""
    uniform: str | None = None  # GLSL uniform fed from this value, if any
    choices: tuple[str, ...] = ()
    define: str | None = None  # or a GLSL define: a program variant per value (code the GPU should not carry)

    def __post_init__(self):
        assert self.kind in KINDS, self.kind
        assert self.scale in ("linear", "log")
        object.__setattr__(self, "default", self.parse(self.default, f"declaration of {self.key}"))

    @property
    def name(self) -> str:
        return self.key.rsplit(".", 1)[-1]

    def expected(self) -> str:
        """What a valid value looks like, for error messages."""
        rng = ""
        if self.lo is not None and self.hi is not None:
            rng = f" in [{_fmt(self.lo)}, {_fmt(self.hi)}]"
        return {
            "float": f"a number{rng}",
            "int": f"an integer{rng}",
            "bool": "true or false",
            "choice": "one of " + ", ".join(repr(c) for c in self.choices),
            "vec2": f"a number or [x, y]{rng}",
            "vec3": f"[x, y, z]{rng}",
            "rgb": f"a number or [r, g, b]{rng}",
            "file": "a file path" + (" or " + " or ".join(repr(c) for c in self.choices) if self.choices else "")
                    + (' ("" for none)' if not self.choices else ""),
        }[self.kind] + (f" ({self.unit})" if self.unit else "")

    def parse(self, value, where: str):
        """Return the normalised value, or raise BadInput naming ``where`` and the key."""

        def fail(why: str = ""):
            raise BadInput(f"{where}: {self.key}: expected {self.expected()}, got {value!r}{why}")

        def number(v) -> float:
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                fail()
            v = float(v)
            if not math.isfinite(v):
                fail()
            if (self.lo is not None and v < self.lo) or (self.hi is not None and v > self.hi):
                fail(" (out of range)")
            return v

        k = self.kind
        if k == "float":
            return number(value)
        if k == "int":
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            if isinstance(value, bool) or not isinstance(value, int):
                fail()
            number(value)
            return int(value)
        if k == "bool":
            if isinstance(value, bool):
                return value
            if isinstance(value, int) and value in (0, 1):
                return bool(value)
            fail()
        if k == "choice":
            if not isinstance(value, str) or value not in self.choices:
                fail()
            return value
        if k == "file":
            # a path (a scene file's relative path is resolved against its folder by glintview.scene),
            # a keyword of ``choices``, or "" for none; whether the file exists and reads is checked
            # where it is loaded, with the file named
            if not isinstance(value, str) or "\0" in value or (value != value.strip()):
                fail()
            return value
        n = {"vec2": 2, "vec3": 3, "rgb": 3}[k]
        if isinstance(value, (int, float)) and not isinstance(value, bool) and k != "vec3":
            return (number(value),) * n
        if not isinstance(value, (list, tuple)) or len(value) != n:
            fail()
        return tuple(number(v) for v in value)

    def parse_text(self, text: str, where: str):
        """Parse a ``--set`` value: TOML-like literals (1e8, [0.2, 0.1], true, zk16)."""
        import tomllib

        if self.kind == "file":
            return self.parse(text[1:-1] if len(text) >= 2 and text[0] == text[-1] == '"' else text, where)
        try:
            value = tomllib.loads(f"v = {text}")["v"]
        except tomllib.TOMLDecodeError:
            value = text  # a bare word: a choice such as zk16
        return self.parse(value, where)

    def define_value(self, value) -> int | float:
        """The value as a define's text: bool and choice as int (the choice's index)."""
        v = self.uniform_value(value)
        return int(v) if isinstance(v, bool) else v

    def uniform_value(self, value):
        if self.kind == "bool":
            return int(value)
        if self.kind == "choice":
            return self.choices.index(value)
        return value


def _fmt(x: float) -> str:
    return f"{x:g}"


from glintview.views import NAMES as VIEWS  # noqa: E402

# The core declaration. Method choices are filled in by registry() from the
# files found under shaders/glints/.
CORE: tuple[Param, ...] = (
    Param("material.roughness", "vec2", (0.3, 0.3), "alpha_g: global Beckmann roughness along u and v; the look from afar",
          lo=0.01, hi=1.0, uniform="uRoughness"),
    Param("material.micro_roughness", "vec2", (0.06, 0.06),
          "alpha_l: microdetail roughness along u and v, below alpha_g on each axis; the size and softness of one glint",
          lo=0.001, hi=0.99, scale="log", uniform="uMicroRoughness"),
    Param("material.density", "float", 1e6, "N_mu: microdetails per unit of texture area; fewer means sparser glints",
          lo=1.0, hi=1e15, scale="log", unit="per uv unit^2", uniform="uDensity"),
    Param("material.density_randomization", "float", 0.0,
          "sigma of the log-normal per-cell density factor (mean 1); 0 switches it off",
          lo=0.0, hi=3.0, uniform="uDensityRandomization"),
    Param("material.max_anisotropy", "float", 16.0, "longest footprint axis over the shortest that is sampled (talk: 16)",
          lo=1.0, hi=64.0, scale="log", uniform="uMaxAnisotropy"),
    Param("material.f0", "rgb", (0.96, 0.96, 0.97), "Schlick reflectance at normal incidence (the specular colour)",
          lo=0.0, hi=1.0, uniform="uF0"),
    Param("material.diffuse", "rgb", (0.0, 0.0, 0.0),
          "Lambertian albedo under the glints (snow's white body); 0: glints only",
          lo=0.0, hi=1.0, uniform="uDiffuse"),
    Param("material.uv_scale", "vec2", (1.0, 1.0),
          "texture coordinates are multiplied by this (u, v) before anything samples them: the glint density "
          "and the maps are per unit of scaled texture area, so a mesh with another uv layout needs another scale",
          # 1e-3 to 1e3: with the probe's extent (1e-7 to 1e7) and density (to 1e15) every footprint's
          # N_mu A stays within float32 (1e6 made inf in the fuzz: 4e38 microdetails in a pixel)
          lo=1e-3, hi=1e3, scale="log", uniform="uUvScale"),
    # Maps: images in (scaled) uv space, mipmapped, sampled per pixel (glintview/maps.py). Data maps
    # scale their parameter; colour maps replace it.
    Param("material.density_map", "file", "",
          "greyscale image (PNG 0..1, or EXR) that multiplies material.density per texel: where glitter goes"),
    Param("material.roughness_map", "file", "",
          "image that multiplies material.roughness per texel (R along u, G along v; grey: both); "
          "the result is kept in [0.01, 1]"),
    Param("material.micro_roughness_map", "file", "",
          "image that multiplies material.micro_roughness per texel (R along u, G along v; grey: both); "
          "kept below the roughness on each axis"),
    Param("material.diffuse_map", "file", "",
          "colour image (sRGB PNG, or linear EXR) that replaces material.diffuse per texel"),
    Param("material.f0_map", "file", "",
          "colour image (sRGB PNG, or linear EXR) that replaces material.f0 per texel"),
    Param("light.type", "choice", "directional", "directional (sun-like) or point light", choices=("directional", "point"),
          uniform="uLightType"),
    Param("light.elevation", "float", 60.0, "directional light: angle above the tangent plane (z = 0 plane of the world)",
          lo=-90.0, hi=90.0, unit="degrees"),
    Param("light.azimuth", "float", 0.0, "directional light: angle from +u (world +x) toward +v (world +y)",
          lo=-360.0, hi=360.0, unit="degrees"),
    Param("light.position", "vec3", (0.0, 0.0, 5.0), "point light: world position", lo=-1e6, hi=1e6),
    Param("light.intensity", "float", 3.0, "irradiance at normal incidence (directional) or intensity (point, per sr)",
          lo=1e-4, hi=1e6, scale="log", uniform="uLightIntensity"),
    Param("light.color", "rgb", (1.0, 1.0, 1.0), "light colour (linear)", lo=0.0, hi=1.0, uniform="uLightColor"),
    Param("light.shadows", "bool", False,
          "shadows from the glint light (a filtered shadow map): no glint and no direct light where it is blocked"),
    Param("light.shadow_resolution", "int", 2048, "the shadow map's width and height in texels",
          lo=256, hi=8192, scale="log", unit="texels"),
    Param("environment.map", "file", "none",
          "light around the glints: 'none', 'sky' (an analytic daylight sky whose sun is the light's direction) "
          "or an equirectangular .hdr/.exr image; lights the smooth part of the material and the background",
          choices=("none", "sky")),
    Param("environment.intensity", "float", 1.0,
          "multiplies the environment's radiance ('sky': its irradiance on a level surface, light.intensity's units)",
          lo=0.0, hi=1e4, scale="log"),
    Param("environment.rotation", "float", 0.0, "turns the environment about the world's up axis (+z)",
          lo=-360.0, hi=360.0, unit="degrees"),
    Param("environment.background", "bool", True, "show the environment behind the scene (else a dark grey)"),
    Param("probe.extent", "float", 1.0, "probe: texture-space width (in u) that the image width covers",
          lo=1e-7, hi=1e7, scale="log", unit="uv units"),
    Param("probe.tilt", "float", 0.0, "probe: plane turned about u; footprint anisotropy 1/cos(tilt)",
          lo=0.0, hi=89.9, unit="degrees"),
    Param("probe.uv_offset", "float", 0.0, "probe: added to both texture coordinates (far-from-origin tests)",
          lo=-1e9, hi=1e9, unit="uv units"),
    Param("render.exposure", "float", 0.0, "exposure before the filmic curve", lo=-20.0, hi=20.0, unit="stops"),
    Param("render.view", "choice", "beauty", "what the shading pass writes: the image, or a measurement/debug view",
          choices=VIEWS, uniform="uView"),
)


class Registry:
    """The set of parameters a session knows: the core ones and every method's own."""

    def __init__(self, params: Iterable[Param]):
        self._params = {p.key: p for p in params}

    def __contains__(self, key: str) -> bool:
        return key in self._params

    def __getitem__(self, key: str) -> Param:
        return self._params[key]

    def __iter__(self) -> Iterator[Param]:
        return iter(self._params.values())

    def get(self, key: str, where: str) -> Param:
        if key not in self._params:
            raise BadInput(f"{where}: {key}: unknown key{self._hint(key)}")
        return self._params[key]

    def _hint(self, key: str) -> str:
        if key == "render.size":
            return " for --set; the image size is --size WIDTHxHEIGHT (or render.size in a scene file)"
        table = key.split(".", 1)[0]
        if table == "camera":
            return (" for --set: cameras are not parameters; pick a preset with --camera NAME "
                    "(or edit the [camera.NAME] tables of the scene file; docs/scene-reference.md)")
        if table in ("geometry", "scene"):
            return (f" for --set: [{table}] is not a parameter table; edit it in the scene file "
                    f"(docs/scene-reference.md)")
        same_leaf = [k for k in self._params if k.rsplit(".", 1)[-1] == key.rsplit(".", 1)[-1]]
        near = same_leaf or difflib.get_close_matches(key, list(self._params), n=1, cutoff=0.75)
        return f"; did you mean {near[0]}?" if near else ""

    def defaults(self) -> "Values":
        return Values({p.key: p.default for p in self})

    def parse_assignment(self, text: str, where: str = "--set") -> tuple[str, object]:
        """``KEY=VALUE`` from the command line."""
        key, sep, value = text.partition("=")
        if not sep or not key.strip():
            raise BadInput(f"{where}: {text!r}: expected KEY=VALUE, for example material.density=1e8")
        p = self.get(key.strip(), where)
        return p.key, p.parse_text(value.strip(), where)


class Values(Mapping):
    """An immutable mapping of parameter key to normalised value."""

    def __init__(self, data: Mapping[str, object]):
        self._data = MappingProxyType(dict(data))

    def __getitem__(self, key):
        return self._data[key]

    def __iter__(self):
        return iter(self._data)

    def __len__(self):
        return len(self._data)

    def replace(self, changes: Mapping[str, object]) -> "Values":
        merged = dict(self._data)
        merged.update(changes)
        return Values(merged)

    def __repr__(self):
        return f"Values({dict(self._data)!r})"


def check_constraints(values: Mapping[str, object], where: str) -> None:
    """Relations between parameters that no single range can express."""
    ag, al = values["material.roughness"], values["material.micro_roughness"]
    for axis, g, l in zip("uv", ag, al):
        if not l < g:
            raise BadInput(
                f"{where}: material.micro_roughness: alpha_l must stay below alpha_g on each axis "
                f"(the microdetail distribution has alpha_mu^2 = alpha_g^2 - alpha_l^2), "
                f"but along {axis} alpha_l = {l:g} >= alpha_g = {g:g}"
            )


@dataclass(frozen=True)
class Light:
    """The light as the renderer needs it (derived from the light.* parameters)."""

    kind: str
    direction: tuple[float, float, float]  # toward the light, world (= tangent frame for the probe)
    position: tuple[float, float, float]
    radiance: tuple[float, float, float] = field(default=(1.0, 1.0, 1.0))


def light_direction(elevation_deg: float, azimuth_deg: float) -> tuple[float, float, float]:
    """docs/accuracy.md section 2: elevation above the plane, azimuth from +u toward +v."""
    e, a = math.radians(elevation_deg), math.radians(azimuth_deg)
    return (math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e))


def light_of(values: Mapping[str, object]) -> Light:
    i = values["light.intensity"]
    return Light(
        kind=values["light.type"],
        direction=light_direction(values["light.elevation"], values["light.azimuth"]),
        position=values["light.position"],
        radiance=tuple(c * i for c in values["light.color"]),
    )
