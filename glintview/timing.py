"""Per-pass timers with the rules of docs/platform.md, shared by the harness, the viewer and the study.

* On a real GPU: ``GL_TIME_ELAPSED`` queries in a ring per pass, read with
  an availability check and as 64-bit results, so nothing in the measured
  loop waits for the GPU.
* On a software rasterizer (llvmpipe) the timer queries do not measure
  rasterisation (docs/platform.md: 30 to 250 times low), so each pass is timed as
  wall time between two ``ctx.finish()`` calls.

The protocol the renderer follows (glintview/renderer.py): ``frame_begin``
with the programs of the frame, then one ``section(name)`` per pass. The
first frame a timer sees a program in is not counted: it includes compiling
it (a lazy driver or llvmpipe's JIT compiles at the first draw, not at
link), and llvmpipe's first query after a compile returned 0xFFFFFFFF.

The timer is chosen by :func:`timer_for`: ``auto`` (wall clock on a software
rasterizer, GPU queries otherwise), or ``wall`` / ``gpu`` by request (the
bench's ``--timer``, or ``GLINTVIEW_TIMER`` for every command). A request
that cannot be met is an error; ``auto`` falling back says so in its label.
Every figure carries the name of the timer that produced it (``kind``).
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import time
from collections import defaultdict, deque
from typing import Hashable, Iterable

import moderngl

from glintview import rawgl
from glintview.context import ContextInfo, info
from glintview.errors import BadInput, WorkFailed

WALL = "wall-clock (ctx.finish)"
GPU = "gpu (GL_TIME_ELAPSED)"
# GL_TIME_ELAPSED on a software rasterizer times command submission, not the rasterisation
GPU_ON_SOFTWARE = GPU + " on software GL: not rasterisation time"

REQUESTS = ("auto", "wall", "gpu")
ENV = "GLINTVIEW_TIMER"
HISTORY = 1000  # samples kept per pass unless a caller needs more (the bench asks for --frames)
RING = 64  # queries in flight per pass: the CPU may run this many frames ahead of the GPU

GL_TIME_ELAPSED = 0x88BF
GL_QUERY_RESULT = 0x8866
GL_QUERY_RESULT_AVAILABLE = 0x8867
NO_RESULT = 0xFFFFFFFF  # what llvmpipe returned for the first query after a compile: not a time


def requested() -> str:
    """The timer asked for through ``GLINTVIEW_TIMER`` (``auto`` when unset)."""
    value = os.environ.get(ENV, "").strip().lower() or "auto"
    if value not in REQUESTS:
        raise BadInput(f"{ENV}={os.environ[ENV]}: expected one of {', '.join(REQUESTS)}")
    return value


def choose(gl: ContextInfo, request: str = "auto") -> str:
    """``wall`` or ``gpu`` for a renderer and a request (auto: the wall clock on software GL)."""
    if request not in REQUESTS:
        raise BadInput(f"--timer {request}: expected one of {', '.join(REQUESTS)}")
    if request != "auto":
        return request
    return "wall" if gl.is_software else "gpu"


class _Frames:
    """Which frames count: not the first one a program is timed in, nor the one after a discard()."""

    def __init__(self):
        self._seen: set = set()
        self._skip_next = False
        self.skipping = False  # the frame being drawn is not counted

    def begin(self, programs: Iterable[Hashable]) -> None:
        new = set(programs) - self._seen
        self._seen |= new
        self.skipping = self._skip_next or bool(new)
        self._skip_next = False

    def skip_next(self) -> None:
        self._skip_next = True

    def end(self) -> None:
        self.skipping = False


class WallTimer:
    """Wall time of each pass, bracketed by ctx.finish() (the only honest timer on llvmpipe)."""

    kind = WALL
    warning: str | None = None  # why this timer was chosen over the one asked for, if it was
    untimed = 0  # every section is timed

    def __init__(self, ctx: moderngl.Context, history: int = HISTORY, kind: str | None = None):
        self.ctx = ctx
        self.history = history
        self.samples: dict[str, deque] = defaultdict(lambda: deque(maxlen=history))
        self.changes = 0  # samples added or cleared so far: how a chart tells new ones in a full history
        self.frames = _Frames()
        self.dropped = 0
        if kind:
            self.kind = kind

    def frame_begin(self, programs: Iterable[Hashable] = ()) -> None:
        """Before a frame's passes, with the programs it draws with (the renderer calls it)."""
        self.frames.begin(programs)

    @contextlib.contextmanager
    def section(self, name: str):
        self.ctx.finish()
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.ctx.finish()
            if self.frames.skipping:
                self.dropped += 1
            else:
                self.samples[name].append((time.perf_counter() - t0) * 1e3)
                self.changes += 1

    def frame_end(self) -> None:
        """After a frame: the frame after a discard() is over and counts no longer."""
        self.frames.end()

    def collect(self, wait: bool = False) -> None:
        """Wall samples are complete when taken."""

    def held(self) -> int:
        """GL queries held: none (the clock is the host's)."""
        return 0

    def clear(self) -> None:
        """Drop the samples taken so far (after warm-up frames)."""
        for s in self.samples.values():
            s.clear()
        self.changes += 1

    def discard(self) -> None:
        """clear(), and skip the passes of the next frame: on llvmpipe the first draw
        after a (re)compile includes compiling the shader (measured 169 ms against 20)."""
        self.clear()
        self.frames.skip_next()

    def release(self) -> None:
        """Nothing to release."""


class Queries:
    """The GL query calls the GPU timer needs, through ctypes (moderngl's Query blocks and wraps at 32 bits)."""

    def __init__(self, lib):
        u, i = ctypes.c_uint, ctypes.c_int
        try:
            self._gen = rawgl.function(lib, "glGenQueries", None, i, ctypes.POINTER(u))
            self._delete = rawgl.function(lib, "glDeleteQueries", None, i, ctypes.POINTER(u))
            self._begin = rawgl.function(lib, "glBeginQuery", None, u, u)
            self._end = rawgl.function(lib, "glEndQuery", None, u)
            self._get_i = rawgl.function(lib, "glGetQueryObjectiv", None, u, u, ctypes.POINTER(i))
            self._get_u64 = rawgl.function(lib, "glGetQueryObjectui64v", None, u, u, ctypes.POINTER(ctypes.c_uint64))
            self._flush = rawgl.function(lib, "glFlush", None)
        except AttributeError as e:  # ctypes: "undefined symbol: glGetQueryObjectui64v"
            raise RuntimeError(f"the GL library {getattr(lib, '_name', lib)} lacks a timer-query call ({e})") from None

    def gen(self, n: int) -> list[int]:
        ids = (ctypes.c_uint * n)()
        self._gen(n, ids)
        return list(ids)

    def delete(self, ids: list[int]) -> None:
        if ids:
            self._delete(len(ids), (ctypes.c_uint * len(ids))(*ids))

    def begin(self, q: int) -> None:
        self._begin(GL_TIME_ELAPSED, q)

    def end(self) -> None:
        self._end(GL_TIME_ELAPSED)

    def available(self, q: int) -> bool:
        v = ctypes.c_int(0)
        self._get_i(q, GL_QUERY_RESULT_AVAILABLE, ctypes.byref(v))
        return bool(v.value)

    def result_ns(self, q: int) -> int:
        """The result; waits for it if it is not available yet."""
        v = ctypes.c_uint64(0)
        self._get_u64(q, GL_QUERY_RESULT, ctypes.byref(v))
        return v.value

    def flush(self) -> None:
        self._flush()


class GpuTimer:
    """GL_TIME_ELAPSED in a ring of queries per pass; results read when available, oldest first.

    ``untimed`` counts the sections that found their ring full (the CPU ran
    ``ring`` frames ahead of the GPU) and so went untimed; ``dropped``, the
    results not counted (the first frame of a program, after a discard(), or
    no result).
    """

    warning: str | None = None

    def __init__(self, ctx: moderngl.Context, ring: int = RING, history: int = HISTORY, gl: Queries | None = None,
                 software: bool | None = None):
        if gl is None:
            lib = rawgl.library()
            if lib is None:
                raise RuntimeError(f"no GL library to call the timer queries through (tried {', '.join(rawgl.candidates())})")
            gl = Queries(lib)
        self.ctx = ctx
        self.gl = gl
        self.ring = ring
        self.history = history
        software = info(ctx).is_software if software is None else software
        self.kind = GPU_ON_SOFTWARE if software else GPU
        self.samples: dict[str, deque] = defaultdict(lambda: deque(maxlen=history))
        self.changes = 0  # samples added or cleared so far: how a chart tells new ones in a full history
        self.frames = _Frames()
        self._free: dict[str, list[int]] = {}
        self._all: list[int] = []
        self._pending: dict[str, deque] = defaultdict(deque)  # (query, counted) in submission order
        self.untimed = 0
        self.dropped = 0

    def frame_begin(self, programs: Iterable[Hashable] = ()) -> None:
        """Before a frame's passes, with the programs it draws with (the renderer calls it)."""
        self.frames.begin(programs)

    def held(self) -> int:
        """The GL queries made so far (a ring per pass; kept until close)."""
        return len(self._all)

    def _query(self, name: str) -> int | None:
        if name not in self._free:
            self._free[name] = self.gl.gen(self.ring)
            self._all += self._free[name]
        free = self._free[name]
        if not free:
            self.untimed += 1  # ring full: this frame's pass goes untimed
            return None
        return free.pop()

    @contextlib.contextmanager
    def section(self, name: str):
        q = self._query(name)
        if q is not None:
            # a frame that does not count is still queried: the query after a compile is the unreliable one
            self.gl.begin(q)
        try:
            yield
        finally:
            if q is not None:
                self.gl.end()
                self._pending[name].append((q, not self.frames.skipping))

    def collect(self, wait: bool = False) -> None:
        """Move finished results into ``samples``; never blocks unless ``wait``."""
        if not any(self._pending.values()):
            return
        # GL: a query polled for availability without a flush may never become available
        self.gl.flush()
        for name, pending in self._pending.items():
            while pending:
                q, counted = pending[0]
                if not wait and not self.gl.available(q):
                    break  # results arrive in order; a later one waits for the older
                ns = self.gl.result_ns(q)
                pending.popleft()
                self._free[name].append(q)
                if counted and ns != NO_RESULT:
                    self.samples[name].append(ns / 1e6)
                    self.changes += 1
                else:
                    self.dropped += 1

    def frame_end(self) -> None:
        """After a frame (the renderer calls it)."""
        self.frames.end()

    def clear(self) -> None:
        """Drop the samples taken so far (after warm-up frames); results in flight are waited for."""
        self.collect(wait=True)
        for s in self.samples.values():
            s.clear()
        self.changes += 1

    def discard(self) -> None:
        """clear(), and do not count the next frame (after a reload)."""
        self.clear()
        self.frames.skip_next()

    def release(self) -> None:
        self.collect(wait=True)
        self.gl.delete(self._all)
        self._all, self._free = [], {}


def timer_for(ctx: moderngl.Context, request: str | None = None, history: int = HISTORY):
    """The timer for this renderer and request (None: ``GLINTVIEW_TIMER``, else auto).

    An explicit ``gpu`` that cannot be met raises WorkFailed; ``auto`` on a GPU
    without the query calls falls back to the wall clock and says so in its
    ``kind`` (every figure's label) and ``warning``.
    """
    request = request or requested()
    if choose(info(ctx), request) == "wall":
        return WallTimer(ctx, history)
    try:
        return GpuTimer(ctx, history=history)
    except RuntimeError as e:
        if request == "gpu":
            raise WorkFailed(f"the GPU timer was requested (--timer gpu or {ENV}=gpu) but cannot run: {e}") from None
        timer = WallTimer(ctx, history, kind=f"{WALL}; the GPU timer was unavailable")
        timer.warning = f"GPU timer queries unavailable ({e}); timed by the wall clock instead"
        return timer
