"""A glTF or GLB file made ready for trimesh: references checked, counts checked, materials neutralised.

Before trimesh sees a glTF, its JSON is read here:

- every ``buffers[].uri`` and ``images[].uri`` is checked by
  :func:`glintview.geometry.assets.check_reference` (no URL, nothing outside
  the file's folder); a buffer that is not there is an error naming it;
- the vertex and triangle counts the accessors state are checked against
  :mod:`glintview.geometry.limits`;
- compressed geometry (Draco, meshopt) is refused: trimesh would need a
  decoder that is not installed and would leave zeros in its place;
- the file's materials are replaced by glTF's default material and its
  images and textures dropped. glintview draws only the geometry (the glint
  material and its maps are the scene's), so no image is decoded; and
  trimesh 5.2.5 keeps ``TEXCOORD_0`` only for primitives that name a
  material (exchange/gltf ``_read_buffers``), so a primitive without one is
  given the default material, which is what the glTF spec says it has.
"""

from __future__ import annotations

import json
import struct
from dataclasses import dataclass
from pathlib import Path

from glintview.errors import BadInput
from glintview.geometry import assets, limits

_GLB_MAGIC = b"glTF"
_JSON, _BIN = 0x4E4F534A, 0x004E4942
_COMPRESSION = ("KHR_draco_mesh_compression", "EXT_meshopt_compression", "KHR_meshopt_compression")


@dataclass
class Prepared:
    data: bytes  # what trimesh parses
    companions: dict[str, bytes | None]  # every referenced file, by its name in the file: bytes (None: absent)


def prepare(path: Path, data: bytes, binary: bool) -> Prepared:
    header, chunks = _split_glb(path, data) if binary else (_json(path, data), [])
    if not isinstance(header, dict):
        raise BadInput(f"{path}: not a glTF file: the JSON is not an object")
    for ext in header.get("extensionsUsed", []) or []:
        if ext in _COMPRESSION:
            raise BadInput(f"{path}: the geometry is compressed ({ext}), which glintview does not read; "
                           f"export it without mesh compression")
    companions: dict[str, bytes | None] = {}
    for kind in ("buffers", "images"):
        for i, item in enumerate(_list(header, kind, path)):
            uri = item.get("uri") if isinstance(item, dict) else None
            if uri is None:
                continue  # the GLB's own chunk, or an image in a buffer view
            if not isinstance(uri, str):
                raise BadInput(f"{path}: {kind}[{i}].uri: expected a string, got {uri!r}")
            if uri[:5].lower() == "data:":
                if not assets.is_embedded(uri):
                    raise BadInput(f"{path}: {kind}[{i}].uri: a data: URI that is not base64; only embedded "
                                   f"base64 data (data:...;base64,...) is read")
                continue
            real = assets.check_reference(uri, path, uri=True)
            if kind == "buffers":
                blob = assets.read_companion(real)
                if blob is None:
                    raise BadInput(f"{path}: buffers[{i}]: the buffer file {uri!r} it refers to is missing "
                                   f"(looked for {real})")
                companions[uri] = blob
    vertices, triangles = stated_counts(header)
    limits.check(vertices, triangles, path, stated=True)
    _neutral_materials(header)
    text = json.dumps(header, separators=(",", ":")).encode("utf-8")
    return Prepared(_join_glb(text, chunks) if binary else text, companions)


def stated_counts(header: dict) -> tuple[int, int]:
    """Vertices and triangles the accessors state, each mesh counted once per node that draws it."""
    accessors = header.get("accessors", []) if isinstance(header.get("accessors"), list) else []

    def count(i) -> int:
        if isinstance(i, int) and 0 <= i < len(accessors) and isinstance(accessors[i], dict):
            c = accessors[i].get("count", 0)
            return c if isinstance(c, int) and c > 0 else 0
        return 0

    uses: dict[int, int] = {}
    for node in header.get("nodes", []) if isinstance(header.get("nodes"), list) else []:
        if isinstance(node, dict) and isinstance(node.get("mesh"), int):
            uses[node["mesh"]] = uses.get(node["mesh"], 0) + 1
    vertices = triangles = 0
    for m, mesh in enumerate(header.get("meshes", []) if isinstance(header.get("meshes"), list) else []):
        prims = mesh.get("primitives", []) if isinstance(mesh, dict) else []
        for p in prims if isinstance(prims, list) else []:
            if not isinstance(p, dict) or not isinstance(p.get("attributes"), dict):
                continue
            n = count(p["attributes"].get("POSITION"))
            k = count(p["indices"]) if "indices" in p else n
            vertices += max(uses.get(m, 1), 1) * n
            triangles += max(uses.get(m, 1), 1) * (k // 3)
    return vertices, triangles


def _neutral_materials(header: dict) -> None:
    materials = header.get("materials")
    n = len(materials) if isinstance(materials, list) else 0
    header["materials"] = [{} for _ in range(n)]
    default = None
    for mesh in header.get("meshes", []) if isinstance(header.get("meshes"), list) else []:
        for p in mesh.get("primitives", []) if isinstance(mesh, dict) else []:
            if isinstance(p, dict) and not (isinstance(p.get("material"), int) and 0 <= p["material"] < n):
                if default is None:
                    default = len(header["materials"])
                    header["materials"].append({})
                p["material"] = default
    for key in ("images", "textures", "samplers"):
        header.pop(key, None)


def _list(header: dict, key: str, path: Path) -> list:
    value = header.get(key, [])
    if not isinstance(value, list):
        raise BadInput(f"{path}: {key}: expected a list, got {type(value).__name__}")
    return value


def _json(path: Path, data: bytes):
    try:
        return json.loads(data.decode("utf-8-sig"))
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise BadInput(f"{path}: not a glTF file: its JSON does not parse ({e})") from None


def _split_glb(path: Path, data: bytes) -> tuple[dict, list[tuple[int, bytes]]]:
    """GLB: a 12 byte header (magic, version, length), then chunks of (length, type, data)."""
    if len(data) < 20 or data[:4] != _GLB_MAGIC:
        raise BadInput(f"{path}: not a GLB file (it does not start with the 'glTF' magic and a header)")
    version, length = struct.unpack_from("<II", data, 4)
    if version != 2:
        raise BadInput(f"{path}: GLB version {version}; glintview reads glTF 2.0")
    if length > len(data):
        raise BadInput(f"{path}: truncated GLB: the header says {length} bytes, the file has {len(data)}")
    chunks, at = [], 12
    while at + 8 <= length:
        size, kind = struct.unpack_from("<II", data, at)
        if at + 8 + size > length:
            raise BadInput(f"{path}: truncated GLB: a chunk of {size} bytes at offset {at} runs past the end")
        chunks.append((kind, data[at + 8:at + 8 + size]))
        at += 8 + size
    if not chunks or chunks[0][0] != _JSON:
        raise BadInput(f"{path}: corrupt GLB: the first chunk is not JSON")
    return _json(path, chunks[0][1]), chunks[1:]


def _join_glb(text: bytes, chunks: list[tuple[int, bytes]]) -> bytes:
    text += b" " * (-len(text) % 4)  # the spec pads JSON with spaces to 4 bytes
    body = struct.pack("<II", len(text), _JSON) + text
    for kind, blob in chunks:
        blob += b"\0" * (-len(blob) % 4)
        body += struct.pack("<II", len(blob), kind) + blob
    return _GLB_MAGIC + struct.pack("<II", 2, 12 + len(body)) + body
