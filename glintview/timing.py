"""Per-pass timers with the rules of PLATFORM.md, shared by the harness and the viewer.

* On a real GPU: ``GL_TIME_ELAPSED`` queries in a ring per pass, read with
  an availability check and as 64-bit results, so nothing in the measured
  loop waits for the GPU; the first result after a (re)compile is dropped.
* On a software rasterizer (llvmpipe) the timer queries do not measure
  rasterisation (PLATFORM.md: 30 to 250 times low), so each pass is timed as
  wall time between two ``ctx.finish()`` calls.

Every figure carries the name of the timer that produced it (``kind``).
"""

from __future__ import annotations

import contextlib
import ctypes
import time
from collections import defaultdict, deque

import moderngl

from glintview import rawgl
from glintview.context import info

WALL = "wall-clock (ctx.finish)"
GPU = "gpu (GL_TIME_ELAPSED)"

GL_TIME_ELAPSED = 0x88BF
GL_QUERY_RESULT = 0x8866
GL_QUERY_RESULT_AVAILABLE = 0x8867


class WallTimer:
    """Wall time of each pass, bracketed by ctx.finish() (the only honest timer on llvmpipe)."""

    kind = WALL

    def __init__(self, ctx: moderngl.Context, history: int = 1000):
        self.ctx = ctx
        self.samples: dict[str, deque] = defaultdict(lambda: deque(maxlen=history))
        self._skip_next = False

    @contextlib.contextmanager
    def section(self, name: str):
        self.ctx.finish()
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.ctx.finish()
            if not self._skip_next:
                self.samples[name].append((time.perf_counter() - t0) * 1e3)

    def frame_end(self) -> None:
        """Call after a frame: the frame after a discard() is over and counts no longer."""
        self._skip_next = False

    def collect(self, wait: bool = False) -> None:
        """Wall samples are complete when taken."""

    def clear(self) -> None:
        """Drop the samples taken so far (after warm-up frames)."""
        for s in self.samples.values():
            s.clear()

    def discard(self) -> None:
        """clear(), and skip the passes of the next frame: on llvmpipe the first draw
        after a (re)compile includes compiling the shader (measured 169 ms against 20)."""
        self.clear()
        self._skip_next = True


class _Queries:
    def __init__(self, lib):
        u, i = ctypes.c_uint, ctypes.c_int
        self.Gen = rawgl.function(lib, "glGenQueries", None, i, ctypes.POINTER(u))
        self.Delete = rawgl.function(lib, "glDeleteQueries", None, i, ctypes.POINTER(u))
        self.Begin = rawgl.function(lib, "glBeginQuery", None, u, u)
        self.End = rawgl.function(lib, "glEndQuery", None, u)
        self.GetI = rawgl.function(lib, "glGetQueryObjectiv", None, u, u, ctypes.POINTER(i))
        self.GetU64 = rawgl.function(lib, "glGetQueryObjectui64v", None, u, u, ctypes.POINTER(ctypes.c_uint64))


class GpuTimer:
    """GL_TIME_ELAPSED in a ring of queries per pass; results read when available."""

    kind = GPU

    def __init__(self, ctx: moderngl.Context, ring: int = 64, history: int = 1000):
        lib = rawgl.library()
        if lib is None:
            raise RuntimeError("no GL library for timer queries")
        self.ctx = ctx
        self.gl = _Queries(lib)
        self.ring = ring
        self.samples: dict[str, deque] = defaultdict(lambda: deque(maxlen=history))
        self._free: dict[str, list[int]] = {}
        self._pending: dict[str, deque] = defaultdict(deque)
        self._skip: set[str] = set()
        self.untimed = 0  # sections that found the ring full (the CPU ran `ring` frames ahead)

    def _query(self, name: str) -> int | None:
        if name not in self._free:
            ids = (ctypes.c_uint * self.ring)()
            self.gl.Gen(self.ring, ids)
            self._free[name] = list(ids)
            self._skip.add(name)  # first result after start (a compile) is unreliable
        free = self._free[name]
        if not free:
            self.untimed += 1  # ring full: this frame's pass goes untimed
            return None
        return free.pop()

    @contextlib.contextmanager
    def section(self, name: str):
        q = self._query(name)
        if q is not None:
            self.gl.Begin(GL_TIME_ELAPSED, q)
        try:
            yield
        finally:
            if q is not None:
                self.gl.End(GL_TIME_ELAPSED)
                self._pending[name].append(q)

    def collect(self, wait: bool = False) -> None:
        """Move finished results into ``samples``; never blocks unless ``wait``."""
        self.ctx.flush()  # without a flush a query's result may never become available
        available = ctypes.c_int(0)
        result = ctypes.c_uint64(0)
        for name, pending in self._pending.items():
            while pending:
                q = pending[0]
                self.gl.GetI(q, GL_QUERY_RESULT_AVAILABLE, ctypes.byref(available))
                if not available.value and not wait:
                    break
                self.gl.GetU64(q, GL_QUERY_RESULT, ctypes.byref(result))
                pending.popleft()
                self._free[name].append(q)
                if name in self._skip:
                    self._skip.discard(name)
                    continue
                self.samples[name].append(result.value / 1e6)

    def clear(self) -> None:
        """Drop the samples taken so far (after warm-up frames); results in flight are waited for."""
        self.collect(wait=True)
        for s in self.samples.values():
            s.clear()

    def discard(self) -> None:
        """clear(), and mark the next result of every pass unreliable (after a recompile)."""
        self.clear()
        self._skip.update(self._free)

    def frame_end(self) -> None:
        """GPU results are dropped per pass when they arrive: nothing to do."""

    def release(self) -> None:
        self.collect(wait=True)
        for ids in self._free.values():
            arr = (ctypes.c_uint * len(ids))(*ids)
            self.gl.Delete(len(ids), arr)
        self._free.clear()


def timer_for(ctx: moderngl.Context, force: str | None = None):
    """The right timer for this renderer: wall clock on software GL, GPU queries otherwise."""
    if force == "wall" or (force is None and info(ctx).is_software):
        return WallTimer(ctx)
    try:
        return GpuTimer(ctx)
    except (RuntimeError, AttributeError):
        return WallTimer(ctx)
