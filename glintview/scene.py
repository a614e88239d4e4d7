"""Scene files (TOML): geometry, cameras, light, material and render settings.

Layout (every table optional but ``geometry``, or ``probe`` instead of it)::

    [scene]     name, description
    [geometry]  generator = "terrain", args = { ... }        (glintview.geometry)
                or file = "model.glb", up = "y"              (a mesh file)
    [probe]     extent, tilt, uv_offset                      (docs/accuracy.md section 2)
    [camera]    default = "isotropic"
    [camera.NAME]  position, target, up, fov | ortho = true, height
    [light] [material] [material.METHOD] [render]            (glintview.params)
    [render]    size = [W, H], exposure, view

A mesh file (.obj, .gltf, .glb, .ply) given where a scene is expected
becomes a scene of its own (:func:`mesh_file_scene`): the default glint
material on a grey body, a sky and shadows, and cameras that frame it.

Every key is checked: an unknown key, a wrong type or a value out of range
is an error naming the file and the dotted key, so a typo never passes.
The layout is declared once below (``TABLES``, ``CAMERA_KEYS``, ...);
docs/scene-reference.md is generated from it (glintview/scene_reference.py).
"""

from __future__ import annotations

import math
import os
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Mapping

from glintview import geometry
from glintview.output import atomic_write_bytes
from glintview.errors import BadInput
from glintview.params import Registry, Values, check_constraints


@dataclass(frozen=True)
class Camera:
    name: str
    position: tuple[float, float, float]
    target: tuple[float, float, float]
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    fov: float = 45.0  # vertical, degrees (perspective)
    ortho: bool = False
    height: float = 2.0  # world units the image height covers (orthographic)
    width: float | None = None  # world units the image width covers (orthographic); None: height * aspect


@dataclass(frozen=True)
class Scene:
    path: Path | None
    name: str
    description: str
    generator: str
    args: Mapping[str, object]
    cameras: Mapping[str, Camera]
    default_camera: str
    values: Values
    size: tuple[int, int]
    is_probe: bool = False
    registry: Registry | None = field(default=None, compare=False, repr=False)
    animation: object = None  # the [animation] table: a glintview.animate.table.Animation, or None
    file: str | None = None  # [geometry] file: an absolute path to a mesh file (then generator is "")
    up: str | None = None  # [geometry] up of the mesh file: "y", "z", or None for the format's default

    def with_values(self, changes: Mapping[str, object], where: str | None = None) -> "Scene":
        """A copy with parameters changed; values are validated and normalised by their declaration.

        ``where`` names the source of the changes in error messages (default: the scene).
        """
        where = where or self.label
        if self.registry is not None:
            changes = {k: self.registry.get(k, where).parse(v, where) for k, v in changes.items()}
        values = self.values.replace(changes)
        check_constraints(values, where)
        s = replace(self, values=values)
        return _with_probe(s) if self.is_probe else s

    @property
    def label(self) -> str:
        return str(self.path) if self.path else self.name

    def camera(self, name: str | None) -> Camera:
        name = name or self.default_camera
        if name not in self.cameras:
            raise BadInput(f"{self.label}: camera {name!r}: no such camera; expected one of {', '.join(self.cameras)}")
        return self.cameras[name]

    def mesh(self):
        if self.file is not None:
            return geometry.load_file(self.file, self.up)
        return geometry.build(self.generator, dict(self.args))


# The declaration of a scene file's layout: every top-level table, and the keys
# that are not parameters (those are declared in glintview/params.py and the
# method files). It validates scene files and is docs/scene-reference.md's source.
TABLES: dict[str, str] = {
    "scene": "name and description of the scene (optional)",
    "geometry": "the mesh: a named procedural generator and its arguments, or a mesh file (a mesh scene needs it)",
    "probe": "instead of [geometry]: the static probe plane of docs/accuracy.md section 2, with its own "
             "orthographic camera (keys: the probe.* parameters)",
    "camera": "`default`, the preset used when none is named, and one [camera.NAME] table per preset",
    "light": "the light (keys: the light.* parameters)",
    "material": "the material (keys: the material.* parameters); [material.METHOD] holds a method's own switches",
    "environment": "the light around the glints: a sky or an image (keys: the environment.* parameters)",
    "render": "image size and what is written (keys: size and the render.* parameters)",
    "animation": "the scene's default animation for `glintview animate` (glintview/animate/table.py; below)",
}
SCENE_KEYS: dict[str, str] = {
    "name": "a short name (default: the file's stem); shown by the viewer and in messages",
    "description": "one line: what the scene shows",
}
GEOMETRY_KEYS: dict[str, str] = {
    "generator": "the name of a generator (below)",
    "args": "an inline table of the generator's arguments, e.g. { size = 20.0, resolution = 126 }; "
            "an argument left out takes its default",
    "file": "instead of a generator: a mesh file, .obj, .gltf, .glb or .ply (a path relative to the scene "
            "file's folder); its geometry, normals and first texture coordinates are used, not its materials. "
            "Without [camera.NAME] tables the scene gets the cameras `isotropic` and `grazing` that frame the mesh",
    "up": 'with file: the file\'s up axis, "y" or "z" (default: "y" for .gltf, .glb and .obj, "z" for .ply); '
          "glintview's world is +z up, and a +y-up file is turned by 90 degrees about x",
}
DEFAULT_SIZE = (256, 256)
SIZE_DOC = f"[width, height] in pixels, 1 to 16384 each (default {list(DEFAULT_SIZE)}); --size overrides it"
_STRUCTURAL_TOP = set(TABLES)


@dataclass(frozen=True)
class CameraKey:
    """One key of a ``[camera.NAME]`` table: declared once, it validates and documents (docs/scene-reference.md)."""

    name: str
    kind: str  # "vec3", "number" or "bool"
    default: object  # None: no default (required, or, for width, derived)
    doc: str
    lo: float | None = None
    hi: float | None = None
    required: bool = False

    def expected(self) -> str:
        if self.kind == "vec3":
            return "[x, y, z]"
        if self.kind == "bool":
            return "true or false"
        return f"a number in [{self.lo:g}, {self.hi:g}]"

    def parse(self, value, key: str, where: str):
        if self.kind == "vec3":
            return _vec3(value, key, where)
        if self.kind == "bool":
            return _bool(value, key, where)
        return _number(value, key, where, self.lo, self.hi)


CAMERA_KEYS: dict[str, CameraKey] = {k.name: k for k in (
    CameraKey("position", "vec3", None, "the eye, in world units", required=True),
    CameraKey("target", "vec3", (0.0, 0.0, 0.0), "the point looked at (must differ from position)"),
    CameraKey("up", "vec3", (0.0, 0.0, 1.0), "the image's up direction (must not be parallel to target - position)"),
    CameraKey("fov", "number", 45.0, "perspective: vertical field of view, degrees", 1.0, 170.0),
    CameraKey("ortho", "bool", False, "orthographic projection instead of perspective"),
    CameraKey("height", "number", 2.0, "orthographic: world units the image height covers", 1e-9, 1e9),
    CameraKey("width", "number", None, "orthographic: world units the image width covers (default: height x aspect)",
              1e-9, 1e9),
)}

# The smallest angle between the view direction and ``up`` that still fixes
# the image's roll: below it the look-at basis (cross(forward, up)) is noise.
_MIN_UP_ANGLE_DEG = 0.01


def check_camera(cam: Camera, where: str, key: str | None = None) -> None:
    """Reject a camera whose view is undefined: eye on the target, or ``up`` along the view direction."""
    key = key or f"camera.{cam.name}"
    eye, target, up = (tuple(map(float, v)) for v in (cam.position, cam.target, cam.up))
    forward = tuple(t - e for t, e in zip(target, eye))
    dist = math.sqrt(sum(f * f for f in forward))
    scale = max(1.0, *map(abs, eye), *map(abs, target))
    if dist <= 1e-9 * scale:
        raise BadInput(f"{where}: {key}.position, {key}.target: the eye is on the target ({list(eye)}); "
                       f"expected two different points (the camera looks from position toward target)")
    up_len = math.sqrt(sum(u * u for u in up))
    if up_len == 0.0:
        raise BadInput(f"{where}: {key}.up: expected a nonzero direction, got {list(up)}")
    cos = sum(f * u for f, u in zip(forward, up)) / (dist * up_len)
    if abs(cos) >= math.cos(math.radians(_MIN_UP_ANGLE_DEG)):
        across = min(range(3), key=lambda i: abs(forward[i]))  # the world axis most across the view
        hint = [1.0 if i == across else 0.0 for i in range(3)]
        raise BadInput(f"{where}: {key}.up: {list(up)} is parallel to the view direction (target - position = "
                       f"{[round(f, 6) for f in forward]}); expected a direction across the view, "
                       f"for example {hint}")


def load(path: str | os.PathLike, registry: Registry) -> Scene:
    """A scene file, or a mesh file (.obj, .gltf, .glb, .ply) as the scene :func:`mesh_file_scene` makes."""
    path = Path(path)
    if geometry.is_mesh_file(path):
        return mesh_file_scene(path, registry)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise BadInput(f"{path}: no such scene file") from None
    except OSError as e:
        raise BadInput(f"{path}: cannot read: {e.strerror}") from None
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        if path.suffix.lower() != ".toml":  # most likely a mesh in a format glintview does not read
            kind = f"extension {path.suffix!r}" if path.suffix else "no extension"
            raise BadInput(f"{path}: neither a scene file nor a mesh file glintview reads ({kind}); expected a "
                           f".toml scene file or a mesh file, one of {', '.join(geometry.MESH_EXTENSIONS)}") from None
        raise BadInput(f"{path}: not valid TOML: {e}") from None
    return parse(data, registry, str(path), path)


# What a mesh file given as a scene is shown with: a material that makes the user's asset readable
# (fpp's silver glitter, the parameter defaults, over a mid-grey diffuse body, 18% as a grey card,
# so the shape reads where no glint is), the sky around it and shadows from the glint light.
MESH_FILE_DEFAULTS = {
    "material": {"method": "fpp", "diffuse": 0.18},
    "environment": {"map": "sky", "intensity": 0.5},  # the shipped scenes: 0.3 to 0.5 under a light of 1.5 to 3
    "light": {"shadows": True},
}


def mesh_file_scene(path: str | os.PathLike, registry: Registry) -> Scene:
    """The scene of a mesh file alone: :data:`MESH_FILE_DEFAULTS`, cameras that frame the mesh
    (glintview/geometry/framing.py: ``isotropic``, the default, and ``grazing``), named after the file."""
    path = Path(path)
    geometry.load_file(path)  # a bad file: BadInput naming it alone (the user gave no scene file)
    data = {
        "scene": {"name": path.stem, "description": f"the mesh file {path.name} in glintview's default glint material"},
        "geometry": {"file": str(path.absolute())},
        **{table: dict(values) for table, values in MESH_FILE_DEFAULTS.items()},
    }
    return parse(data, registry, str(path), path)


def framing_cameras(mesh) -> dict[str, Camera]:
    """``isotropic`` and ``grazing`` presets framing ``mesh``'s bounding sphere (glintview/geometry/framing.py)."""
    from glintview.geometry import framing

    return {name: Camera(name=name, position=eye, target=target, fov=fov)
            for name, (eye, target, fov) in framing.views(mesh.positions).items()}


def parse(data: dict, registry: Registry, where: str, path: Path | None = None) -> Scene:
    for key in data:
        if key not in _STRUCTURAL_TOP:
            raise BadInput(f"{where}: {key}: unknown table; expected one of {', '.join(sorted(_STRUCTURAL_TOP))}")
    meta = _table(data, "scene", where)
    for key in meta:
        if key not in SCENE_KEYS:
            raise BadInput(f"{where}: scene.{key}: unknown key; expected {' or '.join(SCENE_KEYS)}")
    name = _string(meta.get("name", path.stem if path else "scene"), "scene.name", where)
    description = _string(meta.get("description", ""), "scene.description", where)

    is_probe = "probe" in data
    if is_probe and "geometry" in data:
        raise BadInput(f"{where}: geometry: a probe scene makes its own plane; remove [geometry] or [probe]")
    if not is_probe and "geometry" not in data:
        raise BadInput(f"{where}: a scene needs a [geometry] table (generator = ... or file = ...) or a [probe] table")
    geo = _table(data, "geometry", where)
    for key in geo:
        if key not in GEOMETRY_KEYS:
            raise BadInput(f"{where}: geometry.{key}: unknown key; expected one of {', '.join(GEOMETRY_KEYS)}")
    mesh_file, up = _mesh_file(geo, where, path)
    if mesh_file is not None:
        generator, args = "", {}
    else:
        if "up" in geo:
            raise BadInput(f"{where}: geometry.up: the up axis of a mesh file; it needs geometry.file")
        generator = "quad" if is_probe else _string(geo.get("generator"), "geometry.generator", where)
        args = _table(geo, "args", where, prefix="geometry.")
        geometry.validate(generator, args, where)

    # Parameters: every remaining leaf must be a declared parameter.
    values: dict[str, object] = {}
    for table in ("light", "material", "render", "probe", "environment"):
        for key, value in _leaves(_table(data, table, where), table):
            if key == "render.size":
                continue
            p = registry.get(key, where)
            values[key] = resolve_file(p, p.parse(value, where), path)
    merged = registry.defaults().replace(values)
    check_constraints(merged, where)

    render = _table(data, "render", where)
    size = _size(render.get("size", list(DEFAULT_SIZE)), "render.size", where)

    framing = framing_cameras(geometry.load_file(mesh_file, up)) if mesh_file is not None else None
    cameras, default_camera = _cameras(_table(data, "camera", where), where, framing)
    animation = None
    if "animation" in data:
        from glintview.animate import table as animation_table

        animation = animation_table.parse(data["animation"], where, registry, cameras, is_probe)
    scene = Scene(
        path=path, name=name, description=description, generator=generator, args=args, cameras=cameras,
        default_camera=default_camera, values=merged, size=size, is_probe=is_probe, registry=registry,
        animation=animation, file=mesh_file, up=up,
    )
    if is_probe:
        scene = _with_probe(scene)
    elif not cameras:
        raise BadInput(f"{where}: camera: a scene needs at least one [camera.NAME] table")
    return scene


def _mesh_file(geo: dict, where: str, path: Path | None) -> tuple[str | None, str | None]:
    """``[geometry] file`` (and ``up``) checked and loaded: the file's absolute path, or (None, None)."""
    if "file" not in geo:
        return None, None
    for other in ("generator", "args"):
        if other in geo:
            raise BadInput(f"{where}: geometry.{other}: the geometry is a generator or a mesh file, not both; "
                           f"remove geometry.{other} or geometry.file")
    value = _string(geo["file"], "geometry.file", where)
    if not value.strip() or "\0" in value:
        raise BadInput(f"{where}: geometry.file: expected the path of a mesh file "
                       f"({', '.join(geometry.MESH_EXTENSIONS)}), got {value!r}")
    up = geo.get("up")
    if up is not None and up not in geometry.UP_AXES:
        raise BadInput(f"{where}: geometry.up: expected one of {', '.join(map(repr, geometry.UP_AXES))}, got {up!r}")
    base = path.parent if path is not None else Path.cwd()
    file = str((Path(value) if os.path.isabs(value) else base / value).absolute())
    try:
        geometry.load_file(file, up)
    except BadInput as e:
        raise BadInput(f"{where}: geometry.file: {e}") from None
    return file, up


def resolve_file(p, value, scene_path: Path | None):
    """A ``file`` parameter's path made absolute: a scene file's relative paths are relative to its folder."""
    if p.kind != "file" or not value or value in p.choices:
        return value
    base = scene_path.parent if scene_path is not None else Path.cwd()
    return os.path.normpath(os.path.join(base.absolute(), value))  # an absolute value stays itself


def _with_probe(scene: Scene) -> Scene:
    """docs/accuracy.md section 2: an orthographic view of a plane turned about u.

    The plane stays in the world's z = 0 plane, so its tangent frame is the
    world frame (u = x, v = y, n = z) and the light's elevation and azimuth
    are tangent-frame angles as the ruler defines them; the camera turns
    instead, looking along -(0, sin t, cos t): the view direction in the
    tangent frame is (0, sin t, cos t). The image width covers ``extent`` of
    u, its height ``extent`` of the projected v, i.e. extent / cos t of v.
    """
    v = scene.values
    extent, tilt = v["probe.extent"], math.radians(v["probe.tilt"])
    s, c = math.sin(tilt), math.cos(tilt)
    # A margin keeps the plane's edge out of the image; uv = world xy + offset
    # (the offset is applied by the shader in split integer + fraction form).
    w, h = 1.5 * extent, 1.5 * extent / c
    args = {"width": w, "height": h, "uv_width": w, "uv_height": h}
    # far enough that the near end of a steeply tilted plane (0.75 h s from
    # the target along the view) stays in front of the camera
    dist = extent * (2.0 + h / extent * s)
    camera = Camera(
        name="probe", position=(0.0, dist * s, dist * c), target=(0.0, 0.0, 0.0),
        up=(0.0, c, -s), ortho=True, height=extent, width=extent,
    )
    return replace(scene, generator="quad", args=args, cameras={"probe": camera}, default_camera="probe")


def _cameras(table: dict, where: str, fallback: dict[str, Camera] | None = None) -> tuple[dict[str, Camera], str]:
    """The [camera.NAME] presets; ``fallback`` (a mesh file's framing cameras) where the table has none."""
    default = table.get("default")
    cams = {}
    for name, spec in table.items():
        if name == "default":
            continue
        key = f"camera.{name}"
        if not isinstance(spec, dict):
            raise BadInput(f"{where}: {key}: expected a table [camera.{name}] with position, target, ...")
        for k in spec:
            if k not in CAMERA_KEYS:
                raise BadInput(f"{where}: {key}.{k}: unknown key; expected one of {', '.join(CAMERA_KEYS)}")
        for k in CAMERA_KEYS:
            if CAMERA_KEYS[k].required and k not in spec:
                raise BadInput(f"{where}: {key}.{k}: missing; expected {CAMERA_KEYS[k].expected()}")
        v = {k: CAMERA_KEYS[k].parse(spec[k], f"{key}.{k}", where) for k in spec}
        cam = Camera(name=name, **{k: v.get(k, CAMERA_KEYS[k].default) for k in CAMERA_KEYS})
        check_camera(cam, where, key)
        cams[name] = cam
    if not cams and fallback:
        cams = dict(fallback)
    if default is None:
        default = next(iter(cams), "")
    elif not isinstance(default, str) or default not in cams:
        raise BadInput(f"{where}: camera.default: expected the name of a [camera.NAME] table ({', '.join(cams)}), got {default!r}")
    return cams, default


def _table(data: dict, key: str, where: str, prefix: str = "") -> dict:
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise BadInput(f"{where}: {prefix}{key}: expected a table, got {value!r}")
    return value


def _leaves(table: dict, prefix: str):
    for key, value in table.items():
        dotted = f"{prefix}.{key}"
        if isinstance(value, dict):
            yield from _leaves(value, dotted)
        else:
            yield dotted, value


def _string(value, key, where) -> str:
    if not isinstance(value, str):
        raise BadInput(f"{where}: {key}: expected a string, got {value!r}")
    return value


def _bool(value, key, where) -> bool:
    if not isinstance(value, bool):
        raise BadInput(f"{where}: {key}: expected true or false, got {value!r}")
    return value


def _number(value, key, where, lo, hi) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (lo <= value <= hi):
        raise BadInput(f"{where}: {key}: expected a number in [{lo:g}, {hi:g}], got {value!r}")
    return float(value)


def _vec3(value, key, where) -> tuple[float, float, float]:
    if (not isinstance(value, list) or len(value) != 3
            or any(isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) for x in value)):
        raise BadInput(f"{where}: {key}: expected [x, y, z], got {value!r}")
    return tuple(float(x) for x in value)


def _size(value, key, where) -> tuple[int, int]:
    if (not isinstance(value, list) or len(value) != 2
            or any(isinstance(x, bool) or not isinstance(x, int) or not 1 <= x <= 16384 for x in value)):
        raise BadInput(f"{where}: {key}: expected [width, height] in pixels (1 to 16384), got {value!r}")
    return (value[0], value[1])


def parse_size(text: str, where: str = "--size") -> tuple[int, int]:
    w, sep, h = text.lower().partition("x")
    try:
        size = (int(w), int(h))
    except ValueError:
        size = None
    if not sep or size is None or not all(1 <= x <= 16384 for x in size):
        raise BadInput(f"{where}: expected WIDTHxHEIGHT (1 to 16384 each), for example 256x256; got {text!r}")
    return size


# ---------------------------------------------------------------- writing

def dumps(scene: Scene, registry: Registry, base: Path | None = None) -> str:
    """The scene as TOML text that :func:`parse` reads back to the same values.

    ``base``: the folder the text will be saved in; file parameters are written relative to it.
    """
    out = [f"[scene]\nname = {_toml(scene.name)}\ndescription = {_toml(scene.description)}\n"]
    if not scene.is_probe and scene.file is not None:
        # relative to the folder the text is saved in, as file parameters are
        file = os.path.relpath(scene.file, base) if base is not None else scene.file
        out.append(f"[geometry]\nfile = {_toml(file)}\n" + (f"up = {_toml(scene.up)}\n" if scene.up else ""))
    elif not scene.is_probe:
        out.append(f"[geometry]\ngenerator = {_toml(scene.generator)}\n")
        if scene.args:
            out.append("args = { " + ", ".join(f"{k} = {_toml(v)}" for k, v in scene.args.items()) + " }\n")
    if not scene.is_probe:
        out.append("")
        out.append(f"[camera]\ndefault = {_toml(scene.default_camera)}\n")
        for cam in scene.cameras.values():
            lines = [f"[camera.{cam.name}]", f"position = {_toml(cam.position)}", f"target = {_toml(cam.target)}",
                     f"up = {_toml(cam.up)}", f"fov = {_toml(cam.fov)}"]
            if cam.ortho:
                lines += ["ortho = true", f"height = {_toml(cam.height)}"]
                if cam.width is not None:
                    lines.append(f"width = {_toml(cam.width)}")
            out.append("\n".join(lines) + "\n")
    tables: dict[str, list[str]] = {}
    for p in registry:
        if p.key not in scene.values:
            continue
        table, _, leaf = p.key.rpartition(".")
        if table == "probe" and not scene.is_probe:
            continue
        value = scene.values[p.key]
        if p.kind == "file" and value and value not in p.choices and base is not None:
            value = os.path.relpath(value, base)
        tables.setdefault(table, []).append(f"{leaf} = {_toml(value)}")
    tables.setdefault("render", []).insert(0, f"size = {_toml(list(scene.size))}")
    for table, lines in tables.items():
        out.append(f"[{table}]\n" + "\n".join(lines) + "\n")
    return "\n".join(out)


def save(scene: Scene, registry: Registry, path: str | os.PathLike) -> None:
    """Write atomically: a crash or error never leaves a half-written file behind."""
    path = Path(path)
    if not path.parent.is_dir():
        raise BadInput(f"{path}: the folder {path.parent} does not exist")
    atomic_write_bytes(path, dumps(scene, registry, path.absolute().parent).encode("utf-8"))


def _toml(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ("inf" if v > 0 else "-inf") if not math.isnan(v) else "nan"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} as TOML")
