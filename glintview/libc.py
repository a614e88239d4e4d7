"""The C library through ctypes, opened once for the process.

Each ``ctypes.CDLL`` made is a reference cycle (the library object and the
function-pointer class it makes for itself), which only a collection frees.
The viewer soak's report made one per report (glibc's heap statistics) and
the viewer one per hot-reload rebuild (malloc_trim). Young collections free
such a cycle when it dies young, so in the viewer it cost little; with the
collector off, 340 reports' worth left 10,540 objects in cycles (2.4 MB).
It was suspected of the viewer soak's slope in memory and was not its cause
(docs/reliability.md, the findings; tests/test_libc.py); one library object
is simply the right way.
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
