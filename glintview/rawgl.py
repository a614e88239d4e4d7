"""The system GL library through ctypes, for the few calls moderngl does not offer well.

glvnd's libOpenGL dispatches to whichever context is current (EGL or GLX),
so these calls act on moderngl's context. Used for leak-free compile checks
(glintview.glsl.library) and 64-bit, non-blocking timer queries
(glintview.timing).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools


def candidates() -> list[str]:
    """GL libraries to try, in order: glvnd's window-system-neutral libOpenGL first, then libGL."""
    names = ["libOpenGL.so.0", "libGL.so.1", ctypes.util.find_library("OpenGL"), ctypes.util.find_library("GL")]
    return list(dict.fromkeys(n for n in names if n))


@functools.lru_cache(maxsize=1)
def library() -> ctypes.CDLL | None:
    for name in candidates():
        try:
            return ctypes.CDLL(name)
        except OSError:
            continue
    return None


def function(lib: ctypes.CDLL, name: str, restype, *argtypes):
    f = getattr(lib, name)
    f.restype, f.argtypes = restype, argtypes
    return f
