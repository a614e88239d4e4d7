"""Mesh files (.obj, .gltf, .glb, .ply) read into a :class:`~glintview.geometry.mesh.Mesh`.

The parsing is trimesh's (a declared dependency): it is well kept, its core
needs only numpy, and one library reads all four formats, scene graphs
included, so glintview has no parser of its own to get wrong. glintview
takes only the geometry: positions, triangles, normals, the first set of
texture coordinates and the node transforms; the file's materials and images
are not read (the glint material and its maps are the scene's).

What a file becomes:

- **Units and up axis.** Positions are taken as world units. glintview's
  world is +z up; ``up = "y"`` turns a +y-up file by +90 degrees about x
  ((x, y, z) -> (x, -z, y): +y becomes +z, and glTF's front, +z, faces -y,
  toward the default cameras). The default per format (:data:`DEFAULT_UP`):
  glTF and GLB "y" (the glTF spec's axis), OBJ "y" (what Blender, Maya and
  most tools write), PLY "z" (scanned and CAD data; Blender's PLY export).
- **Scene graphs** are flattened: every node that draws a mesh contributes
  its triangles, transformed by its world transform (normals by the inverse
  transpose; a mirroring transform has its triangles' winding reversed so
  they stay counter-clockwise seen from the normal side).
- **Texture coordinates** from the file (glTF's ``TEXCOORD_0``, whose v trimesh
  turns to point up, as OBJ's and PLY's do); a part without them gets the box
  projection of :mod:`glintview.geometry.uvgen` and a notice says so.
- **Normals** from the file, else area-weighted (:mod:`glintview.geometry.tangents`);
  a normal in the file that is zero or not finite is replaced by the computed one.
- **Tangents** from the uv layout (:mod:`glintview.geometry.tangents`).
- **Bad data** is bad input (:class:`~glintview.errors.BadInput`, exit 2, the
  file named): an empty or corrupt file, no triangles, non-finite positions or
  texture coordinates, indices out of range, only zero-area triangles, a mesh
  over :mod:`glintview.geometry.limits`, a reference refused by
  :mod:`glintview.geometry.assets`. Zero-area triangles among good ones
  (an area below 1e-7 of the longest edge squared: zero at float32 precision)
  are dropped, with their count in a notice.

:func:`load` caches by content (:mod:`glintview.geometry.meshcache`).
"""

from __future__ import annotations

import io
import logging
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from glintview.errors import BadInput
from glintview.geometry import assets, gltfprep, limits, tangents, uvgen
from glintview.geometry.mesh import Mesh, from_arrays

FORMATS = {".obj": "obj", ".gltf": "gltf", ".glb": "glb", ".ply": "ply"}
EXTENSIONS = tuple(FORMATS)
DEFAULT_UP = {"obj": "y", "gltf": "y", "glb": "y", "ply": "z"}
UP_AXES = ("y", "z")
_DEGENERATE = 1e-7  # twice the area over the longest edge squared, at or below which a triangle has no area

# trimesh logs through the logging module; without a handler, Python's last-resort handler would print
# its warnings on stderr between glintview's own messages. An application that configures logging still
# gets them.
logging.getLogger("trimesh").addHandler(logging.NullHandler())

_Y_UP_TO_Z_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


@dataclass(frozen=True)
class MeshInfo:
    """What loading found, for messages and tests."""

    path: Path
    format: str
    up: str
    vertices: int
    triangles: int
    generated_uv_parts: int = 0  # parts (nodes) given box-projected uvs
    parts: int = 1
    dropped_degenerate: int = 0
    degenerate_uv: int = 0  # triangles with a zero uv area (no tangent of their own)
    replaced_normals: int = 0
    handedness: np.ndarray | None = field(default=None, repr=False, compare=False)  # +1/-1 per vertex
    notices: tuple[str, ...] = ()
    companions: tuple[str, ...] = ()  # the names of the referenced files read


def format_of(path: Path) -> str:
    """The format of a mesh file by its extension, or BadInput listing the accepted ones."""
    fmt = FORMATS.get(path.suffix.lower())
    if fmt is None:
        got = f"extension {path.suffix!r}" if path.suffix else "no extension"
        raise BadInput(f"{path}: not a mesh file glintview reads ({got}); expected one of {', '.join(EXTENSIONS)}")
    return fmt


def resolve_up(fmt: str, up: str | None) -> str:
    return DEFAULT_UP[fmt] if up is None else up


def read_bytes(path: Path) -> bytes:
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise BadInput(f"{path}: no such mesh file") from None
    except IsADirectoryError:
        raise BadInput(f"{path}: a folder, not a mesh file") from None
    except OSError as e:
        raise BadInput(f"{path}: cannot read the mesh file: {e.strerror or e}") from None
    if not data.strip():
        raise BadInput(f"{path}: the mesh file is empty")
    return data


def companions(path: Path, fmt: str, data: bytes) -> tuple[bytes, dict[str, bytes | None]]:
    """What trimesh will parse and the referenced files it may read, every reference checked first."""
    if fmt in ("gltf", "glb"):
        prepared = gltfprep.prepare(path, data, binary=fmt == "glb")
        return prepared.data, prepared.companions
    found: dict[str, bytes | None] = {}
    if fmt == "obj":
        for name in assets.obj_references(data):
            blob = assets.read_companion(assets.check_reference(name, path))
            found[name] = blob
            for image in assets.mtl_references(blob or b""):
                assets.check_reference(image, path, via=name)  # not read: materials are not used
    else:
        counts, images = assets.ply_header(data, path)
        limits.check(max(counts.get("vertex", 0), 0), max(counts.get("face", 0), 0), path, stated=True)
        for image in images:
            assets.check_reference(image, path)
    return data, found


def parse(path: Path, fmt: str, up: str, data: bytes, found: dict[str, bytes | None]) -> tuple[Mesh, MeshInfo]:
    """Parse checked bytes (see :func:`companions`) and build the Mesh."""
    import trimesh

    resolver = assets.FolderResolver(path, found, uri=fmt in ("gltf", "glb"))
    try:
        scene = trimesh.load(io.BytesIO(data), file_type=fmt, resolver=resolver, force="scene", process=False,
                             skip_materials=fmt in ("obj", "ply"))
    except BadInput:
        raise
    except MemoryError:
        raise BadInput(f"{path}: the mesh file is too large to load in the memory available") from None
    except Exception as e:  # a parser's error on bad data: the file is what is wrong
        if resolver.refused:
            raise resolver.refused[0] from None
        raise BadInput(f"{path}: cannot read this {fmt.upper()} file: {_reason(e)}") from None
    if resolver.refused:
        raise resolver.refused[0]
    parts = list(_parts(scene, path, up))
    if not parts:
        raise BadInput(f"{path}: the file holds no triangles (an empty mesh)")
    return build(path, fmt, up, parts, tuple(found))


def _reason(e: Exception) -> str:
    text = str(e).strip().splitlines()
    return (text[0][:200] if text else "") or type(e).__name__


@dataclass
class Part:
    positions: np.ndarray  # (n, 3) float64, world, +z up
    faces: np.ndarray  # (m, 3) int64
    normals: np.ndarray | None
    uvs: np.ndarray | None


def _parts(scene, path: Path, up: str):
    import trimesh

    turn = _Y_UP_TO_Z_UP if up == "y" else np.eye(3)
    for node in scene.graph.nodes_geometry:
        transform, name = scene.graph[node]
        geo = scene.geometry.get(name)
        if not isinstance(geo, trimesh.Trimesh) or len(geo.faces) == 0:
            continue  # lines and point clouds draw nothing here
        v = np.asarray(geo.vertices, dtype=np.float64)
        f = np.asarray(geo.faces, dtype=np.int64).reshape(-1, 3)
        if f.min() < 0 or f.max() >= len(v):
            raise BadInput(f"{path}: corrupt mesh: a triangle refers to vertex {int(f.max()) + 1 if f.max() >= len(v) else int(f.min())} "
                           f"of {len(v)}")
        # normals the file gave: trimesh holds them in its cache (it computes them only when asked)
        normals = np.asarray(geo.vertex_normals, dtype=np.float64) if "vertex_normals" in geo._cache else None
        uv = getattr(geo.visual, "uv", None) if isinstance(geo.visual, trimesh.visual.TextureVisuals) else None
        uv = np.asarray(uv, dtype=np.float64) if uv is not None and len(uv) == len(v) else None
        if normals is not None and normals.shape != v.shape:
            normals = None
        m = turn @ np.asarray(transform, dtype=np.float64)[:3, :3]
        offset = turn @ np.asarray(transform, dtype=np.float64)[:3, 3]
        with np.errstate(all="ignore"):
            positions = v @ m.T + offset
            if normals is not None:
                normals = normals @ np.linalg.inv(m) if abs(np.linalg.det(m)) > 0 else None
        if np.linalg.det(m) < 0:
            f = f[:, [0, 2, 1]]  # a mirroring transform turns the winding: keep it counter-clockwise
        yield Part(positions, f, normals, uv)


def build(path: Path, fmt: str, up: str, parts: list[Part], companion_names=()) -> tuple[Mesh, MeshInfo]:
    """Check, clean and complete the parts (normals, uvs, tangents) into one Mesh."""
    bad = sum(int(np.count_nonzero(~np.isfinite(p.positions).all(axis=1))) for p in parts)
    if bad:
        raise BadInput(f"{path}: {_vertices(bad)} NaN or infinite positions")
    bad = sum(int(np.count_nonzero(~np.isfinite(p.uvs).all(axis=1))) for p in parts if p.uvs is not None)
    if bad:
        raise BadInput(f"{path}: {_vertices(bad)} NaN or infinite texture coordinates")
    total = sum(len(p.faces) for p in parts)
    limits.check(sum(len(p.positions) for p in parts), total, path)
    kept, dropped = [], 0
    for p in parts:
        keep = ~degenerate(p.positions, p.faces)
        dropped += int(np.count_nonzero(~keep))
        if keep.any():
            kept.append(Part(p.positions, p.faces[keep], p.normals, p.uvs))
    if not kept:
        raise BadInput(f"{path}: all {total} triangles are degenerate (zero area); nothing to draw")

    positions, normals, uvs, faces, offset = [], [], [], [], 0
    generated = replaced = 0
    for p in kept:
        computed = tangents.area_weighted_normals(p.positions, p.faces)
        if p.normals is None:
            n = computed
        else:
            length = np.linalg.norm(p.normals, axis=1)
            good = np.isfinite(length) & (length > 0)
            replaced += int(np.count_nonzero(~good[np.unique(p.faces)]))
            n = np.where(good[:, None], p.normals / np.where(good, length, 1.0)[:, None], computed)
        pos, f, uv = p.positions, p.faces, p.uvs
        if uv is None:
            generated += 1
            src, f, uv = uvgen.box_projection(pos, f)
            pos, n = pos[src], n[src]
        else:
            used = np.unique(f)  # drop vertices no triangle uses (a scene's leftovers, dropped triangles')
            remap = np.full(len(pos), -1, dtype=np.int64)
            remap[used] = np.arange(len(used))
            pos, n, uv, f = pos[used], n[used], uv[used], remap[f]
        positions.append(pos)
        normals.append(n)
        uvs.append(uv)
        faces.append(f + offset)
        offset += len(pos)
    positions, normals, uvs, faces = map(np.concatenate, (positions, normals, uvs, faces))
    src, faces, tan, hand, degenerate_uv = tangents.frames(positions, normals, uvs, faces)
    limits.check(len(src), len(faces), path)
    mesh = from_arrays(positions[src], normals[src], tan, uvs[src], faces)

    notices = []
    if generated:
        of = "it has" if generated == len(kept) else f"{generated} of its {len(kept)} parts have"
        notices.append(f"{path}: {of} no texture coordinates; generated a box projection in world units "
                       f"(1 uv unit = 1 world unit; material.uv_scale scales it)")
    if dropped:
        notices.append(f"{path}: dropped {dropped} of {total} triangles with zero area")
    if replaced:
        notices.append(f"{path}: {replaced} normals in the file are zero or not finite; computed from the triangles instead")
    info = MeshInfo(path=path, format=fmt, up=up, vertices=len(src), triangles=len(faces), generated_uv_parts=generated,
                    parts=len(kept), dropped_degenerate=dropped, degenerate_uv=degenerate_uv, replaced_normals=replaced,
                    handedness=hand.astype(np.float32), notices=tuple(notices), companions=tuple(companion_names))
    return mesh, info


def degenerate(positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Per triangle: no area at float32 precision (or a repeated corner)."""
    p = positions.astype(np.float32).astype(np.float64)  # the positions the GPU will see
    a, b, c = p[faces[:, 0]], p[faces[:, 1]], p[faces[:, 2]]
    twice_area = np.linalg.norm(np.cross(b - a, c - a), axis=1)
    longest = np.max([np.sum((b - a) ** 2, 1), np.sum((c - b) ** 2, 1), np.sum((a - c) ** 2, 1)], axis=0)
    repeated = (faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2]) | (faces[:, 0] == faces[:, 2])
    return repeated | (twice_area <= _DEGENERATE * longest)


def _vertices(n: int) -> str:
    return "1 vertex has" if n == 1 else f"{n} vertices have"
