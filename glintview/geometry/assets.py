"""What a mesh file may read besides itself: files in its own folder, and nothing else.

A mesh file is data, never a reason to reach out. Its references (a glTF's
buffers and images, an OBJ's ``mtllib``, an MTL's texture maps, a PLY's
``TextureFile`` comment) are checked before anything is parsed, and the
parser (trimesh) reads through :class:`FolderResolver`, which applies the same
rules to every name it is asked for, so trimesh itself never opens a path.
The rules (:func:`check_reference`):

- a URL is refused: any ``scheme:`` (``http:``, ``https:``, ``file:``, ...).
  The one exception is a glTF ``data:`` URI holding base64
  (``data:...;base64,...``): the data is embedded in the file, and trimesh
  decodes it in memory (``exchange/gltf _uri_to_bytes``), so nothing is
  fetched. Other ``data:`` forms (percent-encoded text) are refused: trimesh
  would take them for file names.
- an absolute path (``/x``, ``C:\\x``, ``\\\\server\\share``) is refused;
- a relative path is resolved against the real folder of the mesh file with
  every symlink followed; if the result is outside that folder (``../``, or a
  symlink leading out), it is refused. Subfolders are fine. Backslashes count
  as separators (Windows exporters write them), and glTF URIs are
  percent-decoded first, as the glTF spec says they are encoded.

Each refusal is :class:`~glintview.errors.BadInput` naming the mesh file,
the reference and the rule.
"""

from __future__ import annotations

import hashlib
import os
import re
import urllib.parse
from pathlib import Path, PurePosixPath

import trimesh.resolvers

from glintview.errors import BadInput

_SCHEME = re.compile(r"^[A-Za-z][A-Za-z0-9+.\-]*:")
_DRIVE = re.compile(r"^[A-Za-z]:")


def check_reference(name: str, mesh_path: Path, *, uri: bool = False, via: str | None = None) -> Path:
    """The file ``name`` (a reference inside ``mesh_path``, or inside its companion ``via``, such as an
    OBJ's material library) may be read from: its real path, or BadInput."""
    folder = mesh_path.resolve().parent

    def refuse(why: str):
        who = f"its material library {via!r} refers" if via else "refers"
        raise BadInput(f"{mesh_path}: {who} to {name!r}: {why}; a mesh file may only refer to files in its "
                       f"own folder ({folder}), so that loading it never reaches out")

    text = name.strip()
    if not text:
        refuse("an empty file name")
    if "\0" in text:
        refuse("a file name with a NUL character")
    if _SCHEME.match(text) and not _DRIVE.match(text):
        refuse("a URL (nothing is fetched)")
    if uri:
        text = urllib.parse.unquote(text)
    text = text.replace("\\", "/")
    if text.startswith("/") or _DRIVE.match(text):
        refuse("an absolute path")
    path = (folder / PurePosixPath(text)).resolve()
    if not path.is_relative_to(folder):
        refuse("a path outside the mesh file's folder" + (" (through a symlink)" if ".." not in text.split("/") else ""))
    return path


def is_embedded(uri: str) -> bool:
    """A glTF ``data:`` URI whose payload trimesh decodes in memory (base64)."""
    head, sep, _ = uri.partition(",")
    return uri[:5].lower() == "data:" and bool(sep) and head.lower().endswith(";base64")


def digest(data: bytes | None) -> str:
    return "missing" if data is None else hashlib.sha256(data).hexdigest()


class FolderResolver(trimesh.resolvers.Resolver):
    """trimesh's access to a mesh file's companions: only what :func:`check_reference` allows.

    ``preread`` holds the companions already read (and checked) before the
    parse, so they are read once and hash as what was parsed. A name trimesh
    asks for that breaks a rule is recorded in ``refused`` and raised; the
    caller raises the first refusal after the parse, since trimesh catches
    some errors of optional files (materials) and goes on.
    """

    def __init__(self, mesh_path: Path, preread: dict[str, bytes | None], uri: bool):
        self.mesh_path = mesh_path
        self.file_name = mesh_path.name  # trimesh names a nameless OBJ object after it
        self.preread = dict(preread)
        self.uri = uri
        self.refused: list[BadInput] = []

    def get(self, name: str) -> bytes:
        if name in self.preread:
            data = self.preread[name]
        else:
            try:
                path = check_reference(name, self.mesh_path, uri=self.uri)
            except BadInput as e:
                self.refused.append(e)
                raise
            data = read_companion(path)
            self.preread[name] = data
        if data is None:
            raise FileNotFoundError(name)
        return data

    def write(self, name, data):
        raise BadInput(f"{self.mesh_path}: loading a mesh never writes files")

    def namespaced(self, namespace: str):
        raise BadInput(f"{self.mesh_path}: refers into {namespace!r}: archives are not read")

    def keys(self):
        return iter(())  # nothing is listed: trimesh asks for names, and each is checked


def read_companion(path: Path) -> bytes | None:
    """A checked companion's bytes, or None if it is not there (a folder counts as absent)."""
    try:
        return path.read_bytes() if path.is_file() else None
    except OSError:
        return None


# ------------------------------------------------------------ references, before the parse

def obj_references(text: bytes) -> list[str]:
    """The material libraries an OBJ names (``mtllib a.mtl b.mtl``; names with spaces are one name)."""
    names = []
    for m in re.finditer(rb"^[ \t]*mtllib[ \t]+([^\r\n]+)", text, re.MULTILINE):
        names.append(m.group(1).decode("utf-8", "replace").strip())
    return names


_MTL_MAP = re.compile(rb"^[ \t]*(map_\w+|bump|disp|decal|refl|norm)[ \t]+([^\r\n]+)", re.MULTILINE | re.IGNORECASE)


def mtl_references(text: bytes) -> list[str]:
    """The image files an MTL names; the name is the last word (options such as ``-s 1 1 1`` come first)."""
    out = []
    for m in _MTL_MAP.finditer(text):
        words = m.group(2).decode("utf-8", "replace").split()
        if words:
            out.append(words[-1])
    return out


def ply_header(data: bytes, where: Path) -> tuple[dict[str, int], list[str]]:
    """A PLY header's element counts and its ``comment TextureFile`` names (trimesh would read those)."""
    end = data.find(b"end_header")
    if not data.startswith(b"ply") or end < 0:
        raise BadInput(f"{where}: not a PLY file (no 'ply' ... 'end_header' header)")
    counts, textures = {}, []
    for line in data[:end].decode("ascii", "replace").splitlines():
        words = line.split()
        if len(words) >= 3 and words[0] == "element":
            try:
                counts[words[1]] = int(words[2])
            except ValueError:
                raise BadInput(f"{where}: PLY header: element {words[1]}: count {words[2]!r} is not a number") from None
        elif len(words) >= 3 and words[0] == "comment" and words[1].lower() == "texturefile":
            textures.append(line.split(None, 2)[2].strip())
    return counts, textures
