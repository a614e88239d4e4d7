"""The C library through ctypes, opened once for the process.

Each ``ctypes.CDLL`` made is a reference cycle (the library object and the
function-pointer class it makes for itself), which only a full collection
frees; the viewer freezes start-up's objects (glintview/viewer/app.py), after
which a full collection comes rarely, so a CDLL made per call stays. The viewer
soak's report made one per report (glibc's heap statistics) and the viewer one
per hot-reload rebuild (malloc_trim): 340 reports' worth grew a process by
2.4 MB that no collection ran to free, the slope its resident memory showed
(docs/reliability.md, the findings; tests/test_libc.py).
"""

from __future__ import annotations

import ctypes
import functools


@functools.cache
def libc() -> ctypes.CDLL | None:
    """The process's C library (what ``dlopen(NULL)`` finds); None where there is none to open (Windows)."""
    try:
        return ctypes.CDLL(None)
    except (OSError, TypeError):
        return None


@functools.cache
def function(name: str, restype, *argtypes):
    """The C library's ``name`` with these types, made once per signature (a pointer of its own: ``lib[name]``,
    not the attribute ctypes shares between callers); None where the library or the call is missing. The
    pointer is shared by every caller of that signature (threads too): never set its types again."""
    lib = libc()
    if lib is None:
        return None
    try:
        f = lib[name]
    except AttributeError:
        return None
    f.restype, f.argtypes = restype, list(argtypes)
    return f
