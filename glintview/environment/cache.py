"""Prefiltered environments cached on disk by content, like the method textures (glintview/textures.py).

Folder: ``environment/`` beside the textures' folder under the user's cache
(``$GLINTVIEW_CACHE_DIR/environment``, else ``$XDG_CACHE_HOME/glintview/environment``,
else ``~/.cache/glintview/environment``), one ``NAME-KEY.npz`` per entry, KEY a
hash of what makes it (a source image's bytes, or the sky's parameters) and
``VERSION``; bump VERSION when the prefiltering changes, so a stale file is
never read. Written through glintview.output.atomic_write_bytes; an unreadable
file is made again; an unwritable folder costs a warning and the data lives in
memory for the process.
"""

from __future__ import annotations

import hashlib
import io
import json
from pathlib import Path
from typing import Callable

import numpy as np

from glintview import textures
from glintview.errors import notice
from glintview.output import atomic_write_bytes

VERSION = 1
# In-process copies, most recently used last, at most MEMORY_ENTRIES of them: every sun direction is a sky
# of its own (a few MB), so a light slider dragged under the sky made one per frame, all kept (the viewer
# soak grew by 17 MB a round; docs/reliability.md). The renderer keeps MAX_ENVIRONMENTS on the GPU.
MEMORY_ENTRIES = 8
# On disk, at most DISK_ENTRIES of each kind (sky, file, brdf), the least recently written removed: the
# viewer soak's light, moving under the sky, left 416 skies (1.5 GB) in the folder.
DISK_ENTRIES = 32
_memory: dict[str, dict[str, np.ndarray]] = {}


def folder() -> Path:
    return textures.cache_dir().parent / "environment"


def key(what: dict) -> str:
    blob = json.dumps({"version": VERSION, **what}, sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def cached(name: str, what: dict, make: Callable[[], dict[str, np.ndarray]], where: str) -> dict[str, np.ndarray]:
    """The arrays ``make()`` returns, from memory, else the cache folder, else made (and stored)."""
    k = f"{name}-{key(what)}"
    if k in _memory:
        _memory[k] = _memory.pop(k)  # most recently used last
        return _memory[k]
    path = folder() / f"{k}.npz"
    arrays = None
    try:
        with np.load(path, allow_pickle=False) as f:
            arrays = {n: f[n] for n in f.files}
        if not arrays or not all(np.all(np.isfinite(a)) for a in arrays.values()):
            arrays = None
    except (OSError, ValueError, EOFError, KeyError):
        arrays = None  # absent, partial or malformed: make it again
    if arrays is None:
        arrays = make()
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            atomic_write_bytes(path, buf.getvalue())
            _prune(path.parent, name)
        except OSError as e:
            notice(f"{where}: cannot cache the prefiltered environment in {path.parent} ({e.strerror or e}); "
                   f"it is kept in memory only")
        except Exception as e:  # noqa: BLE001 (BadInput of a folder that vanished: the same, a warning)
            notice(f"{where}: cannot cache the prefiltered environment in {path.parent} ({e}); "
                   f"it is kept in memory only")
    _memory[k] = arrays
    while len(_memory) > MEMORY_ENTRIES:
        del _memory[next(iter(_memory))]
    return arrays


def _prune(folder_: Path, name: str) -> None:
    """Keep the DISK_ENTRIES most recently written entries of kind ``name``."""
    entries = []
    for p in folder_.glob(f"{name}-*.npz"):
        try:
            entries.append((p.stat().st_mtime_ns, p))
        except OSError:
            continue  # removed meanwhile (another process pruning)
    for _, p in sorted(entries, reverse=True)[DISK_ENTRIES:]:
        try:
            p.unlink()
        except OSError:
            pass


def forget_memory() -> None:
    """Drop the in-process copies (tests: make the next load read the disk)."""
    _memory.clear()
