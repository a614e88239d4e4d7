"""Mesh files cached by content, in memory, as the generators are (glintview/geometry/__init__.py).

The key of a mesh is a hash of the file's bytes, of every file it refers to
(a glTF's buffers, an OBJ's material libraries; "missing" for one that is
not there) and of the up axis. The same content is one :class:`Mesh` object
(the renderer keeps its GPU copy by the object's identity, so an unchanged
file is neither parsed nor uploaded again); an edited file gets a new key
and is parsed again, whatever its name.

The renderer asks for the scene's mesh every frame, so a file is not re-read
each time: per path the (device, inode, size, mtime, ctime) of the file and of
its companions are remembered with the key they had, and while they are
unchanged the key stands. When they change (an edit, or a ``touch``), the
bytes are read and hashed again; the same content then finds its mesh
without a parse. At most ``MAX_MESHES`` meshes are kept (least recently used
dropped); the memory a mesh holds is about its vertex and index buffers.
Nothing is cached on disk: parsing is numpy work on the file's arrays, and a
disk copy would cost about as much to read back.
"""

from __future__ import annotations

import hashlib
import os
from collections import OrderedDict
from pathlib import Path

from glintview.errors import notice
from glintview.geometry import assets, meshfile
from glintview.geometry.mesh import Mesh

MAX_MESHES = 8

_meshes: OrderedDict[str, tuple[Mesh, meshfile.MeshInfo]] = OrderedDict()
_seen: dict[tuple[str, str], tuple[tuple, str]] = {}  # (real path, up) -> (stat signature, key)
parses = 0  # how many files were parsed: the tests' evidence that a cached file is not


def load(path: str | os.PathLike, up: str | None = None) -> tuple[Mesh, meshfile.MeshInfo]:
    """The Mesh of a mesh file and what loading found; BadInput naming the file on any problem."""
    global parses
    path = Path(path)
    fmt = meshfile.format_of(path)
    if up is not None and up not in meshfile.UP_AXES:
        raise ValueError(f"up must be one of {meshfile.UP_AXES}, not {up!r}")
    up = meshfile.resolve_up(fmt, up)
    real = str(path.resolve())
    seen = _seen.get((real, up))
    if seen is not None and seen[1] in _meshes and _signature(path, seen[0][1]) == seen[0]:
        _meshes.move_to_end(seen[1])
        return _meshes[seen[1]]
    data = meshfile.read_bytes(path)
    parsed, found = meshfile.companions(path, fmt, data)
    names = tuple(sorted(found))
    h = hashlib.sha256(f"{fmt}\0{up}\0".encode())
    h.update(hashlib.sha256(data).digest())
    for name in names:
        h.update(f"\0{name}\0{assets.digest(found[name])}".encode())
    key = h.hexdigest()
    signature = _signature(path, names)
    if key not in _meshes:
        parses += 1
        mesh, info = meshfile.parse(path, fmt, up, parsed, found)
        for text in info.notices:
            notice(text)
        _meshes[key] = (mesh, info)
        while len(_meshes) > MAX_MESHES:
            _meshes.popitem(last=False)
    _meshes.move_to_end(key)
    _seen[(real, up)] = (signature, key)
    return _meshes[key]


def _signature(path: Path, names: tuple[str, ...]) -> tuple:
    stats = []
    for p in [path] + [assets.check_reference(n, path, uri=path.suffix.lower() in (".gltf", ".glb")) for n in names]:
        try:
            s = os.stat(p)
            stats.append((s.st_dev, s.st_ino, s.st_size, s.st_mtime_ns, s.st_ctime_ns))
        except OSError:
            stats.append(None)
    return (tuple(stats), names)


def forget() -> None:
    """Drop every cached mesh (tests)."""
    _meshes.clear()
    _seen.clear()
