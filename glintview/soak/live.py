"""What a long-running process holds: live GL objects (by name, through the system GL library) and resident memory.

The viewer's scripted ``report`` includes both (``resources``), so a soak can
compare them after the first and the last cycle.
"""

from __future__ import annotations

import ctypes

from glintview import rawgl

KINDS = ("Program", "Shader", "Texture", "Buffer", "Framebuffer", "VertexArray", "Renderbuffer", "Query")


def gl_objects(limit: int = 8192) -> dict[str, int] | None:
    """Live objects of each kind among the names 1..limit in the current context (glIs*); None without GL."""
    lib = rawgl.library()
    if lib is None:
        return None
    out = {}
    for kind in KINDS:
        try:
            f = rawgl.function(lib, f"glIs{kind}", ctypes.c_ubyte, ctypes.c_uint)
        except AttributeError:
            continue
        out[kind] = sum(1 for i in range(1, limit + 1) if f(i))
    out["total"] = sum(out.values())
    return out


def rss_kb() -> int | None:
    """This process's resident memory (VmRSS), in KiB; None where /proc is missing."""
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None
