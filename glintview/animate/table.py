"""The scene file's ``[animation]`` table: a scene's default animation, declared once.

The declaration below (``KEYS``, ``CAMERA_KEY_FIELDS``, ``LIGHT_KEY_FIELDS``)
validates the table (every error names the file and the dotted key, exit
status 2) and is the source of its section of docs/scene-reference.md::

    [animation]
    motion = "light"              # orbit, dolly, camera, light, slide or ramp
    fps = 24
    interpolation = "catmull-rom" # or "linear": between camera and light keys
    light = [ { time = 0.0, elevation = 8.0, azimuth = 100.0 },
              { time = 4.0, elevation = 40.0, azimuth = 160.0 } ]

``glintview animate SCENE`` without a motion option renders it; the options
(``--orbit``, ``--light-path``, ...) override it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from glintview.animate.keyframes import INTERPOLATIONS
from glintview.errors import BadInput

MOTIONS: dict[str, str] = {
    "orbit": "the camera circles its target about its up axis by `orbit` degrees",
    "dolly": "the camera moves from one preset to another (`dolly`, default isotropic to grazing)",
    "camera": "the camera follows the `camera` keys (time, position, target)",
    "light": "the light follows the `light` keys (time, elevation, azimuth): the sun moving over the snow",
    "slide": "the texture slides under the camera by `slide` pixels per frame (probe scenes: the flicker test "
             "of docs/accuracy.md section 4)",
    "ramp": "one declared parameter moves from one value to another (`ramp`): what a slider does over time",
}
DEFAULT_FRAMES = 48  # motions without keys
DEFAULT_FPS = 24.0
NUMERIC_KINDS = ("float", "int", "vec2", "vec3", "rgb")


@dataclass(frozen=True)
class Key:
    """One key of the ``[animation]`` table (or of one of its keyframes)."""

    name: str
    expected: str
    default: object
    doc: str


KEYS: dict[str, Key] = {k.name: k for k in (
    Key("motion", "one of " + ", ".join(f'"{m}"' for m in MOTIONS), None,
        "the scene's default animation (required): " + "; ".join(f"`{m}`: {d}" for m, d in MOTIONS.items())),
    Key("frames", "an integer in [2, 100000]", None,
        f"frames of the sequence (default: keys' time span x fps + 1 for camera and light keys, "
        f"else {DEFAULT_FRAMES}); --frames overrides it"),
    Key("fps", "a number in [1, 240]", DEFAULT_FPS, "frames per second of the video; --fps overrides it"),
    Key("interpolation", " or ".join(f'"{i}"' for i in INTERPOLATIONS), "catmull-rom",
        "between camera and light keys: straight lines, or a Catmull-Rom curve through every key"),
    Key("orbit", "a number in [-3600, 3600]", 360.0, "orbit: degrees the camera turns (360: a seamless loop)"),
    Key("dolly", '["PRESET", "PRESET"]', ("isotropic", "grazing"), "dolly: from and to camera presets"),
    Key("slide", "a number in (0, 64]", 0.125, "slide: pixels per frame (the flicker test moves 1/8)"),
    Key("ramp", "{ key = \"KEY\", from = VALUE, to = VALUE }", None,
        "ramp: a declared number parameter and its first and last values (log-scale parameters move "
        "geometrically)"),
    Key("camera", "an array of { time, position, target }", (), "camera: the keys, two or more (fields below)"),
    Key("light", "an array of { time, elevation, azimuth }", (), "light: the keys, two or more (fields below)"),
)}
CAMERA_KEY_FIELDS: dict[str, Key] = {k.name: k for k in (
    Key("time", "a number (seconds), increasing from key to key", None, "when the camera is here"),
    Key("position", "[x, y, z]", None, "the eye"),
    Key("target", "[x, y, z]", None, "the point looked at (default: the base camera's target)"),
)}
LIGHT_KEY_FIELDS: dict[str, Key] = {k.name: k for k in (
    Key("time", "a number (seconds), increasing from key to key", None, "when the light is here"),
    Key("elevation", "a number in [-90, 90] (degrees)", None, "above the tangent plane (as light.elevation)"),
    Key("azimuth", "a number in [-360, 360] (degrees)", None, "from +u toward +v (as light.azimuth)"),
)}


@dataclass(frozen=True)
class Ramp:
    key: str
    start: object
    end: object


@dataclass(frozen=True)
class CameraKeyframe:
    time: float
    position: tuple[float, float, float]
    target: tuple[float, float, float] | None = None


@dataclass(frozen=True)
class LightKeyframe:
    time: float
    elevation: float
    azimuth: float


@dataclass(frozen=True)
class Animation:
    motion: str
    frames: int | None = None
    fps: float = DEFAULT_FPS
    interpolation: str = "catmull-rom"
    orbit: float = 360.0
    dolly: tuple[str, str] = ("isotropic", "grazing")
    slide: float = 0.125
    ramp: Ramp | None = None
    camera: tuple[CameraKeyframe, ...] = field(default=())
    light: tuple[LightKeyframe, ...] = field(default=())


def _number(value, key: str, where: str, lo: float, hi: float, lo_open: bool = False) -> float:
    ok = (not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(value)
          and (lo < value if lo_open else lo <= value) and value <= hi)
    if not ok:
        rng = f"({lo:g}, {hi:g}]" if lo_open else f"[{lo:g}, {hi:g}]"
        raise BadInput(f"{where}: {key}: expected a number in {rng}, got {value!r}")
    return float(value)


def _vec3(value, key: str, where: str) -> tuple[float, float, float]:
    if (not isinstance(value, list) or len(value) != 3
            or any(isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) for x in value)):
        raise BadInput(f"{where}: {key}: expected [x, y, z], got {value!r}")
    return tuple(float(x) for x in value)


def check_ramp(key: str, start, end, registry, where: str, label: str) -> Ramp:
    """A ramp of a declared number parameter; ``label`` names the key or option in messages."""
    p = registry.get(key, f"{where}: {label}")
    if p.kind not in NUMERIC_KINDS:
        raise BadInput(f"{where}: {label}: {p.key} is a {p.kind} ({p.expected()}); a ramp moves a number "
                       f"parameter (to see two values side by side, use --compare {p.key}=VALUE)")
    a, b = p.parse(start, f"{where}: {label} (from)"), p.parse(end, f"{where}: {label} (to)")
    if p.scale == "log":
        for v in (a, b):
            if any(x <= 0 for x in (v if isinstance(v, tuple) else (v,))):
                raise BadInput(f"{where}: {label}: {p.key} moves on a log scale: expected values above 0, got {v!r}")
    return Ramp(p.key, a, b)


def _keys(raw, name: str, fields: dict[str, Key], where: str) -> list[dict]:
    key = f"animation.{name}"
    if not isinstance(raw, list) or len(raw) < 2 or not all(isinstance(k, dict) for k in raw):
        raise BadInput(f"{where}: {key}: expected an array of two or more tables "
                       f"{{ {', '.join(fields)} }} (or [[{key}]] tables), got {raw!r}")
    out, last = [], -math.inf
    for i, k in enumerate(raw, 1):
        here = f"{key}[{i}]"
        for f in k:
            if f not in fields:
                raise BadInput(f"{where}: {here}.{f}: unknown key; expected one of {', '.join(fields)}")
        for f, decl in fields.items():
            if decl.default is None and f != "target" and f not in k:
                raise BadInput(f"{where}: {here}.{f}: missing; expected {decl.expected}")
        t = _number(k["time"], f"{here}.time", where, -1e9, 1e9)
        if t <= last:
            raise BadInput(f"{where}: {here}.time: {t:g} does not come after the key before it ({last:g}); "
                           f"expected times increasing from key to key (keys counted from 1)")
        last = t
        out.append({"here": here, **k, "time": t})
    return out


def parse(raw: dict, where: str, registry, cameras, is_probe: bool) -> Animation:
    """The ``[animation]`` table ``raw`` of scene ``where``, checked against the scene's cameras and kind."""
    if not isinstance(raw, dict):
        raise BadInput(f"{where}: animation: expected a table, got {raw!r}")
    for k in raw:
        if k not in KEYS:
            raise BadInput(f"{where}: animation.{k}: unknown key; expected one of {', '.join(KEYS)}")
    if "motion" not in raw:
        raise BadInput(f"{where}: animation.motion: missing; expected {KEYS['motion'].expected}")
    motion = raw["motion"]
    if motion not in MOTIONS:
        raise BadInput(f"{where}: animation.motion: expected {KEYS['motion'].expected}, got {motion!r}")
    spec: dict = {"motion": motion}
    if "frames" in raw:
        f = raw["frames"]
        if isinstance(f, bool) or not isinstance(f, int) or not 2 <= f <= 100000:
            raise BadInput(f"{where}: animation.frames: expected {KEYS['frames'].expected}, got {f!r}")
        spec["frames"] = f
    if "fps" in raw:
        spec["fps"] = _number(raw["fps"], "animation.fps", where, 1.0, 240.0)
    if "interpolation" in raw:
        if raw["interpolation"] not in INTERPOLATIONS:
            raise BadInput(f"{where}: animation.interpolation: expected {KEYS['interpolation'].expected}, "
                           f"got {raw['interpolation']!r}")
        spec["interpolation"] = raw["interpolation"]
    if "orbit" in raw:
        spec["orbit"] = _number(raw["orbit"], "animation.orbit", where, -3600.0, 3600.0)
    if "dolly" in raw or motion == "dolly":
        d = raw.get("dolly", list(KEYS["dolly"].default))
        if not (isinstance(d, list) and len(d) == 2 and all(isinstance(x, str) for x in d)):
            raise BadInput(f"{where}: animation.dolly: expected {KEYS['dolly'].expected}, got {d!r}")
        for name in d:
            if name not in cameras:
                raise BadInput(f"{where}: animation.dolly: {name!r}: no such camera preset; expected one of "
                               f"{', '.join(cameras) or '(none)'}")
        spec["dolly"] = tuple(d)
    if "slide" in raw:
        spec["slide"] = _number(raw["slide"], "animation.slide", where, 0.0, 64.0, lo_open=True)
    if motion == "slide" and not is_probe:
        raise BadInput(f"{where}: animation.motion: \"slide\" moves the texture by pixels per frame, which only "
                       f"the probe scene's fixed pixel footprint defines; for a mesh scene use motion = \"ramp\" "
                       f"with ramp = {{ key = \"probe.uv_offset\", from = 0.0, to = 1.0 }}")
    if "ramp" in raw:
        r = raw["ramp"]
        if not isinstance(r, dict) or set(r) != {"key", "from", "to"} or not isinstance(r.get("key"), str):
            raise BadInput(f"{where}: animation.ramp: expected {KEYS['ramp'].expected}, got {r!r}")
        spec["ramp"] = check_ramp(r["key"], r["from"], r["to"], registry, where, "animation.ramp")
    if "camera" in raw:
        keys = _keys(raw["camera"], "camera", CAMERA_KEY_FIELDS, where)
        spec["camera"] = tuple(CameraKeyframe(
            k["time"], _vec3(k["position"], f"{k['here']}.position", where),
            _vec3(k["target"], f"{k['here']}.target", where) if "target" in k else None) for k in keys)
    if "light" in raw:
        keys = _keys(raw["light"], "light", LIGHT_KEY_FIELDS, where)
        spec["light"] = tuple(LightKeyframe(
            k["time"], _number(k["elevation"], f"{k['here']}.elevation", where, -90.0, 90.0),
            _number(k["azimuth"], f"{k['here']}.azimuth", where, -360.0, 360.0)) for k in keys)
    needs = {"camera": "camera", "light": "light", "ramp": "ramp"}
    if motion in needs and needs[motion] not in spec:
        raise BadInput(f"{where}: animation.{needs[motion]}: missing; motion = \"{motion}\" needs it "
                       f"({KEYS[needs[motion]].expected})")
    return Animation(**spec)


def reference() -> list[str]:
    """The table's section of docs/scene-reference.md (glintview/scene_reference.py)."""
    def _v(v):
        if v is None:
            return "–"
        if isinstance(v, tuple):
            return "`[" + ", ".join(f'"{x}"' for x in v) + "]`" if v else "–"
        if isinstance(v, str):
            return f'`"{v}"`'
        return f"`{v:g}`"

    out = ["## [animation]", "",
           "A scene's default animation: what `glintview animate SCENE` renders when no motion option is "
           "given (`make demo` renders it for every shipped scene). A scene without the table orbits its "
           "default camera (a probe scene: slides its texture by 1/8 pixel per frame).", "",
           "| key | value | default | meaning |", "|---|---|---|---|"]
    for k in KEYS.values():
        out.append(f"| `{k.name}` | {k.expected} | {_v(k.default)} | {k.doc.replace('|', '/')} |")
    for name, fields in (("camera", CAMERA_KEY_FIELDS), ("light", LIGHT_KEY_FIELDS)):
        out += ["", f"Each key of `animation.{name}` (counted from 1 in messages):", "",
                "| field | value | meaning |", "|---|---|---|"]
        out += [f"| `{f.name}` | {f.expected} | {f.doc} |" for f in fields.values()]
    out += ["", "Frames are spread evenly over the keys' time span, so the first and last frames sit on the "
            "first and last keys; with the default frame count (span x fps + 1) a key at time t falls on "
            "frame (t - t_first) x fps.", ""]
    return out
