"""What a long-running process holds: live GL objects (by name, through the system GL library) and resident memory.

The viewer's scripted ``report`` includes both (``resources``), so a soak can
compare them after the first and the last cycle.
"""

from __future__ import annotations

import ctypes
import re
import time

from glintview import rawgl

KINDS = ("Program", "Shader", "Texture", "Buffer", "Framebuffer", "VertexArray", "Renderbuffer", "Query")
# How a fresh name of each kind is made and deleted: it tells how far the names in use reach.
_FRESH = {"Texture": "Textures", "Buffer": "Buffers", "Framebuffer": "Framebuffers",
          "VertexArray": "VertexArrays", "Renderbuffer": "Renderbuffers", "Query": "Queries"}
GL_VERTEX_SHADER = 0x8B31
FLOOR = 8192  # names scanned at least
TAIL = 1024  # past the fresh name, scanned further while this many names hold a live one


def _fresh_name(lib, kind: str) -> int:
    """A name of ``kind`` made now and deleted at once (0 where it cannot be made). Mesa never hands a
    deleted name out again (its next name is one past the highest ever made: the viewer soak's skies,
    uploaded again and again, had taken texture names past 8192 by its minute 13, and a scan of 1..8192
    then missed 15 live textures, which read as a fall of its GL objects); another GL may reuse the lowest
    free one, which the scan's tail (gl_objects) is for, as far as it reaches."""
    c_uint = ctypes.c_uint
    try:
        if kind in _FRESH:
            gen = rawgl.function(lib, f"glGen{_FRESH[kind]}", None, ctypes.c_int, ctypes.POINTER(c_uint))
            delete = rawgl.function(lib, f"glDelete{_FRESH[kind]}", None, ctypes.c_int, ctypes.POINTER(c_uint))
            name = c_uint(0)
            gen(1, ctypes.byref(name))
            delete(1, ctypes.byref(name))
            return name.value
        if kind == "Program":
            make = rawgl.function(lib, "glCreateProgram", c_uint)
            name = make()
            rawgl.function(lib, "glDeleteProgram", None, c_uint)(name)
            return name
        if kind == "Shader":
            make = rawgl.function(lib, "glCreateShader", c_uint, ctypes.c_uint)
            name = make(GL_VERTEX_SHADER)
            rawgl.function(lib, "glDeleteShader", None, c_uint)(name)
            return name
    except AttributeError:
        pass
    return 0


def gl_objects() -> dict[str, int] | None:
    """Live objects of each kind in the current context (glIs* over the names in use); None without GL.

    The names scanned reach past a fresh name of the kind (at least 1..FLOOR), and on while the last
    TAIL names scanned hold a live object: names are not reused on Mesa, so a long run's names reach past
    any fixed limit. On a GL that reuses the lowest free name, live names beyond a gap of TAIL free names
    above the fresh one would be missed."""
    lib = rawgl.library()
    if lib is None:
        return None
    out = {}
    for kind in KINDS:
        try:
            f = rawgl.function(lib, f"glIs{kind}", ctypes.c_ubyte, ctypes.c_uint)
        except AttributeError:
            continue
        top = max(FLOOR, _fresh_name(lib, kind) + TAIL)
        count, name = 0, 0
        while True:
            tail = 0
            for name in range(name + 1, top + 1):
                if f(name):
                    count += 1
                    tail += name > top - TAIL
            if not tail:
                break
            top += TAIL
        out[kind] = count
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


def python_heap() -> dict:
    """Python's own share: live objects the collector tracks, pymalloc blocks in use, and (when tracing,
    e.g. under PYTHONTRACEMALLOC) the bytes tracemalloc sees, with the largest growths since the first call."""
    import gc
    import sys
    import tracemalloc

    out = {"gc_objects": len(gc.get_objects()), "blocks": sys.getallocatedblocks(),
           "gc_collections": [s["collections"] for s in gc.get_stats()]}
    if tracemalloc.is_tracing():
        global _first_snapshot
        out["traced_kb"] = tracemalloc.get_traced_memory()[0] // 1024
        snap = tracemalloc.take_snapshot().filter_traces([tracemalloc.Filter(False, tracemalloc.__file__)])
        if _first_snapshot is None:
            _first_snapshot = snap
        else:
            top = snap.compare_to(_first_snapshot, "lineno")[:12]
            out["traced_growth"] = [f"{s.size_diff // 1024:+d} KiB, {s.count_diff:+d} blocks: {s.traceback[0]}"
                                    for s in top]
    return out


_first_snapshot = None


def malloc_kb() -> dict | None:
    """glibc's heap over all its arenas (malloc_info), in KiB: obtained from the system, free in its bins
    (held, not returned: fragmentation), in use (the difference), and in mmapped chunks; None elsewhere."""
    from glintview.libc import function

    open_memstream = function("open_memstream", ctypes.c_void_p, ctypes.POINTER(ctypes.c_void_p),
                              ctypes.POINTER(ctypes.c_size_t))
    malloc_info = function("malloc_info", ctypes.c_int, ctypes.c_int, ctypes.c_void_p)
    fclose = function("fclose", ctypes.c_int, ctypes.c_void_p)
    c_free = function("free", None, ctypes.c_void_p)
    if any(f is None for f in (open_memstream, malloc_info, fclose, c_free)):
        return None
    # the buffer as a plain address: a c_char_p cast to c_void_p holds itself in a cycle (one per report)
    buf, size = ctypes.c_void_p(), ctypes.c_size_t()
    fp = open_memstream(ctypes.byref(buf), ctypes.byref(size))
    if not fp:
        return None
    malloc_info(0, fp)
    fclose(fp)
    xml = ctypes.string_at(buf.value, size.value).decode("ascii", "replace")
    c_free(buf)
    tail = xml[xml.rfind("</heap>"):]  # the totals over every arena follow the last heap
    def total(kind, what="total"):
        m = re.search(rf'<{what} type="{kind}"(?: count="\d+")? size="(\d+)"', tail)
        return int(m.group(1)) if m else 0

    system, free = total("current", "system"), total("fast") + total("rest")
    return {"system": system // 1024, "free": free // 1024, "in_use": (system - free) // 1024,
            "mmapped": total("mmap") // 1024, "arenas": xml.count("<heap nr=")}


_MAPPING = re.compile(r"^[0-9a-f]+-[0-9a-f]+ \S{4} ")  # a mapping's first line in /proc/PID/smaps
_SHARED = ("/memfd:", "/SYSV", "/dev/", "anon_inode:")


def mappings_kb(smaps: str = "/proc/self/smaps") -> dict | None:
    """Resident memory by mapping (``smaps``: this process's), in KiB; None without /proc.

    - ``heap``: the main heap (brk);
    - ``large``: anonymous maps of 1 MiB or more, not executable: glibc's maps of large blocks (skies,
      images, arrays), Python's 1 MiB arenas, threads' heaps and stacks, the software renderer's textures;
    - ``small``: other anonymous maps (the main stack, JIT code, small maps);
    - ``files``: mapped files (libraries, the font);
    - ``shared``: shared memory and devices (memfd, System V segments, deleted files, /dev, dma-bufs).

    Which of these grows says where a leak is (docs/reliability.md: with glibc's heap statistics beside
    them, the viewer soak's slope was free memory glibc kept, not live data)."""
    out = {"heap": 0, "large": 0, "small": 0, "files": 0, "shared": 0}
    kind = None
    try:
        with open(smaps, encoding="ascii", errors="replace") as f:
            for line in f:
                if line.startswith("Rss:"):
                    if kind is not None:
                        out[kind] += int(line.split()[1])
                elif _MAPPING.match(line):
                    head = line.split(None, 5)
                    path = head[5].strip() if len(head) > 5 else ""
                    lo, _, hi = head[0].partition("-")
                    if path == "[heap]":
                        kind = "heap"
                    elif path.startswith(_SHARED) or path.endswith("(deleted)"):
                        kind = "shared"
                    elif path.startswith("/"):
                        kind = "files"
                    elif (not path or path.startswith("[anon:")) and "x" not in head[1] \
                            and int(hi, 16) - int(lo, 16) >= 1 << 20:
                        kind = "large"
                    else:
                        kind = "small"
    except OSError:
        return None
    return out


def trim() -> bool:
    """Give the free memory glibc's heaps hold back to the system (malloc_trim(0)); False where there is none."""
    from glintview.libc import function

    malloc_trim = function("malloc_trim", ctypes.c_int, ctypes.c_size_t)
    return bool(malloc_trim(0)) if malloc_trim is not None else False


class Trimmer:
    """``trim`` (malloc_trim(0)) when asked to (after a rebuild), and at most every ``every_s`` seconds
    otherwise: a long session's arrays, coming and going, leave free memory in glibc's main heap that it
    holds on to (docs/reliability.md, the viewer soak). ``count``: the trims so far; ``ms``, ``max_ms``:
    the thread time they took in all and the longest (a trim runs inside a frame)."""

    def __init__(self, every_s: float, now: float, trim=trim):
        self.every_s, self.last, self._trim = every_s, now, trim
        self.count, self.ms, self.max_ms = 0, 0.0, 0.0

    def __call__(self, now: float, force: bool = False) -> bool:
        """Trim if forced or due at ``now`` (a monotonic clock's seconds); True if it did."""
        if not force and now - self.last < self.every_s:
            return False
        self.last = now
        q = time.thread_time()
        self._trim()
        ms = (time.thread_time() - q) * 1e3
        self.count += 1
        self.ms += ms
        self.max_ms = max(self.max_ms, ms)
        return True

    def summary(self) -> dict:
        return {"count": self.count, "ms": round(self.ms, 3), "max_ms": round(self.max_ms, 3)}


M_MMAP_THRESHOLD = -3


def mmap_large_allocations(threshold: int = 1 << 20) -> bool:
    """Have glibc map every allocation of ``threshold`` bytes or more on its own (mallopt M_MMAP_THRESHOLD,
    which also stops glibc raising the threshold after each large free), so a large array (an image, a
    sky) goes back to the system when freed instead of leaving a hole in a heap; False where there is none."""
    from glintview.libc import function

    mallopt = function("mallopt", ctypes.c_int, ctypes.c_int, ctypes.c_int)
    return bool(mallopt(M_MMAP_THRESHOLD, threshold)) if mallopt is not None else False
