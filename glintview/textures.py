"""Method data textures: made by a generator function at first use, cached on disk by their arguments.

A method file declares what it needs (``shaders/README.md``, "Textures")::

    // @texture dict generator=glintview.peers.dictionary:generate nlevels=16 n=192 filter=linear "..."

``generator`` names a function of the glintview package (``module:function``)
called with the declared arguments as keywords; it returns a numpy array
``(height, width, components)`` (components 1 to 4) of float32 or uint32.
The array is stored under the user's cache folder
(``$GLINTVIEW_CACHE_DIR``, else ``$XDG_CACHE_HOME/glintview``, else
``~/.cache/glintview``) in ``textures/NAME-KEY.npy``, KEY a hash of the
generator, its ``VERSION`` attribute and the arguments, so a changed argument
or algorithm makes a new file and never reads a stale one. Files are written
to a temporary name in the same folder and renamed into place (atomic: two
processes generating at once both end with a whole file). An unreadable or
malformed cache file is made again; a cache folder that cannot be written
costs a warning and the array is kept in memory only.
"""

from __future__ import annotations

import hashlib
import importlib
import json
import os
import tempfile
from pathlib import Path

import numpy as np

from glintview.errors import BadInput, notice

DTYPES = {np.dtype("float32"): "f4", np.dtype("uint32"): "u4"}
_memory: dict[str, np.ndarray] = {}


def generator_of(spec: str):
    """The function ``package.module:function`` of the glintview package; BadInput if there is none."""
    module, sep, func = spec.partition(":")
    if not sep or not module or not func:
        raise BadInput(f"generator={spec!r}: expected MODULE:FUNCTION, e.g. glintview.peers.noise:generate")
    if module != "glintview" and not module.startswith("glintview."):
        raise BadInput(f"generator={spec!r}: the generator must be a function of the glintview package")
    try:
        mod = importlib.import_module(module)
    except ImportError as e:
        raise BadInput(f"generator={spec!r}: cannot import {module}: {e}") from None
    fn = getattr(mod, func, None)
    if not callable(fn):
        raise BadInput(f"generator={spec!r}: {module} has no function {func}")
    return fn


def cache_dir() -> Path:
    """The folder the textures are cached in (see the module's doc)."""
    root = os.environ.get("GLINTVIEW_CACHE_DIR")
    if root:
        return Path(root) / "textures"
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg) if xdg else Path.home() / ".cache"
    return base / "glintview" / "textures"


def cache_key(decl) -> str:
    """A hash of what makes the texture: generator, its VERSION and the arguments (not their order)."""
    version = getattr(generator_of(decl.generator), "VERSION", 0)
    blob = json.dumps({"generator": decl.generator, "version": version, "args": sorted(decl.args)},
                      sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def cache_path(decl) -> Path:
    return cache_dir() / f"{decl.name}-{cache_key(decl)}.npy"


def check_array(arr, where: str) -> np.ndarray:
    """The generator's result as a (H, W, C) array of a texture dtype; WorkFailed-style ValueError otherwise."""
    arr = np.asarray(arr)
    if arr.ndim == 2:
        arr = arr[:, :, None]
    if arr.ndim != 3 or not 1 <= arr.shape[2] <= 4 or arr.shape[0] < 1 or arr.shape[1] < 1:
        raise ValueError(f"{where}: a texture generator must return (height, width, 1..4 components), "
                         f"got shape {arr.shape}")
    if arr.dtype not in DTYPES:
        raise ValueError(f"{where}: a texture generator must return float32 or uint32, got {arr.dtype}")
    if arr.dtype == np.float32 and not np.all(np.isfinite(arr)):
        raise ValueError(f"{where}: the generated texture has non-finite values")
    return np.ascontiguousarray(arr)


def _write_atomic(path: Path, arr: np.ndarray, meta: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    for target, write in ((path, lambda f: np.save(f, arr, allow_pickle=False)),
                          (path.with_suffix(".json"), lambda f: f.write(json.dumps(meta, indent=1).encode()))):
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", dir=target.parent)
        try:
            os.fchmod(fd, 0o644)  # mkstemp's 0600 would hide a shared cache from other users
            with os.fdopen(fd, "wb") as f:
                write(f)
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, target)
        except BaseException:
            try:
                os.unlink(tmp)
            except OSError:
                pass
            raise


def load(decl) -> np.ndarray:
    """The texture of a declaration: from memory, else the cache folder, else generated (and cached)."""
    key = cache_key(decl)
    if key in _memory:
        return _memory[key]
    where = f"{decl.where or decl.name}: @texture {decl.name}"
    path = cache_dir() / f"{decl.name}-{key}.npy"
    arr = None
    try:
        arr = check_array(np.load(path, allow_pickle=False), str(path))
    except (OSError, ValueError, EOFError):
        arr = None  # absent, partial or malformed: make it again
    if arr is None:
        arr = check_array(generator_of(decl.generator)(**dict(decl.args)), where)
        meta = {"generator": decl.generator, "args": dict(decl.args), "shape": list(arr.shape), "dtype": str(arr.dtype)}
        try:
            _write_atomic(path, arr, meta)
        except OSError as e:
            notice(f"{where}: cannot cache the texture in {path.parent} ({e.strerror or e}); it is kept in memory only")
    _memory[key] = arr
    return arr


def forget_memory() -> None:
    """Drop the in-process copies (tests: make the next load read the disk)."""
    _memory.clear()
