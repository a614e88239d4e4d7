"""The timers without a GPU: the GPU timer's query ring on a fake GL whose results the test releases
(late, out of order, a full ring), which frames count (the first one of each program), timer selection
from renderer strings, and what happens when the GL library or one of its calls is missing.

No GL context here: the GPU path is run on llvmpipe through real GL in tests/test_gpu_path.py.
"""

import ctypes
import ctypes.util
from types import SimpleNamespace

import pytest

from glintview import context, rawgl, timing
from glintview.context import ContextInfo
from glintview.errors import BadInput, WorkFailed


class FakeQueries:
    """timing.Queries over a pretend GPU: a query's result exists once the test finishes it.

    ``result_ns`` of an unfinished query finishes it at ``wait_ns`` (GL's
    GL_QUERY_RESULT waits for the GPU), and notes that it had to wait.
    """

    def __init__(self, wait_ns=5_000_000):
        self.next_id = 1
        self.open = None
        self.results = {}  # query -> ns, or None while the GPU has not finished it
        self.begun = []  # queries in the order they were begun
        self.waited = []
        self.flushes = 0
        self.deleted = []
        self.wait_ns = wait_ns

    def gen(self, n):
        ids = list(range(self.next_id, self.next_id + n))
        self.next_id += n
        return ids

    def delete(self, ids):
        self.deleted += ids

    def begin(self, q):
        assert self.open is None, "queries of one target nest"
        self.open = q
        self.results[q] = None
        self.begun.append(q)

    def end(self):
        assert self.open is not None
        self.open = None

    def available(self, q):
        assert self.flushes, "availability polled before any flush: it may never arrive"
        return self.results[q] is not None

    def result_ns(self, q):
        if self.results[q] is None:
            self.waited.append(q)
            self.results[q] = self.wait_ns
        return self.results[q]

    def flush(self):
        self.flushes += 1

    def finish(self, q, ms):
        self.results[q] = int(ms * 1e6)


def no_flush_context():
    """Like moderngl 5.13's Context, which has finish() but no flush() (issue 9's crash)."""
    return SimpleNamespace(finish=lambda: None)


def gpu_timer(ring=64, history=1000):
    gl = FakeQueries()
    return timing.GpuTimer(no_flush_context(), ring=ring, history=history, gl=gl, software=False), gl


def frame(timer, programs=("p",), passes=("shade",)):
    timer.frame_begin(programs)
    for p in passes:
        with timer.section(p):
            pass
    timer.frame_end()


def test_results_arriving_late_and_out_of_order_are_read_in_order():
    t, gl = gpu_timer()
    for _ in range(4):
        frame(t)
    t.collect()
    assert not t.samples["shade"], "nothing finished yet: nothing to read, and no waiting"
    assert gl.waited == []
    q1, q2, q3, q4 = gl.begun
    gl.finish(q3, 3.0)  # later queries finish first
    gl.finish(q2, 2.0)
    t.collect()
    assert list(t.samples["shade"]) == [], "the oldest is still out: later ones wait behind it"
    gl.finish(q1, 1.0)
    t.collect()
    # q1 is the first frame of program p (it compiles): dropped; then q2 and q3 in order; q4 still out
    assert list(t.samples["shade"]) == [2.0, 3.0]
    assert t.dropped == 1 and gl.waited == []
    gl.finish(q4, 4.0)
    t.collect()
    assert list(t.samples["shade"]) == [2.0, 3.0, 4.0]


def test_a_full_ring_leaves_passes_untimed_and_counts_them():
    t, gl = gpu_timer(ring=4)
    for _ in range(6):
        frame(t, passes=("depth", "shade"))
    assert t.untimed == 4  # frames 5 and 6, two passes each, found their rings full
    assert len(gl.begun) == 8
    t.collect(wait=True)
    assert len(t.samples["shade"]) == 3 and len(t.samples["depth"]) == 3  # 4 timed, the first dropped
    frame(t, passes=("depth", "shade"))  # the ring has its queries back
    assert t.untimed == 4 and len(gl.begun) == 10


def test_fewer_frames_than_the_ring_are_all_waited_for_and_released():
    t, gl = gpu_timer(ring=64)
    for _ in range(3):
        frame(t, passes=("depth", "shade", "tonemap"))
    t.collect(wait=True)
    assert {p: len(t.samples[p]) for p in ("depth", "shade", "tonemap")} == {"depth": 2, "shade": 2, "tonemap": 2}
    assert len(gl.waited) == 9 and t.untimed == 0
    t.release()
    assert sorted(gl.deleted) == list(range(1, 3 * 64 + 1)), "every query of every ring deleted"


def test_the_first_frame_of_each_program_is_dropped_once():
    """A bench row per program: rows 2 and 3 must drop their first frame as row 1 does (not once per timer)."""
    t, gl = gpu_timer()
    rows = [("depth", "shade-zk16"), ("depth", "shade-smooth"), ("depth", "shade-zk16")]
    for programs in rows:
        for _ in range(3):
            frame(t, programs=programs)
    t.collect(wait=True)
    # row 1 and row 2 each lose their first frame; row 3 reuses a program every frame of it has seen
    assert len(t.samples["shade"]) == 9 - 2 and t.dropped == 2


def test_a_discard_drops_the_next_frame_and_a_no_result_is_not_a_time():
    t, gl = gpu_timer()
    frame(t)
    frame(t)
    t.discard()  # waits for both, drops the samples so far, and the next frame
    assert not t.samples["shade"]
    frame(t)
    frame(t)
    q = gl.begun[-1]
    gl.results[q] = timing.NO_RESULT  # llvmpipe's answer to the first query after a compile
    t.collect(wait=True)
    assert not t.samples["shade"] and t.dropped == 3


def test_the_wall_timer_drops_the_first_frame_of_each_program_too():
    ctx = no_flush_context()
    t = timing.WallTimer(ctx)
    for programs in (("a",), ("a",), ("b",), ("b",), ("a",)):
        frame(t, programs=programs)
    assert len(t.samples["shade"]) == 3 and t.dropped == 2


def test_changes_count_on_past_a_full_history_and_at_a_clear():
    # the viewer's chart tells new samples by this count: a full history's length no longer changes
    t, gl = gpu_timer(history=3)
    w = timing.WallTimer(no_flush_context(), history=3)
    for _ in range(6):  # the first frame of the program is dropped: 5 samples each
        frame(t)
        t.collect(wait=True)
        frame(w)
    assert len(t.samples["shade"]) == len(w.samples["shade"]) == 3 and t.changes == w.changes == 5
    t.clear()
    w.clear()
    assert t.changes == w.changes == 6  # a clear is a change too: the chart shows the empty history


def test_the_history_holds_as_many_frames_as_asked_for():
    t, gl = gpu_timer(history=2000)
    for _ in range(1501):
        frame(t)
        t.collect(wait=True)
    assert len(t.samples["shade"]) == 1500


@pytest.mark.parametrize("renderer,want", [
    ("NVIDIA H100 80GB HBM3/PCIe/SSE2", "gpu"),
    ("AMD Radeon RX 7900 XTX (radeonsi, navi31, LLVM 15.0.7, DRM 3.54, 6.5.0)", "gpu"),
    ("Mesa Intel(R) UHD Graphics 630 (CFL GT2)", "gpu"),
    ("llvmpipe (LLVM 15.0.6, 256 bits)", "wall"),
    ("zink Vulkan 1.3(llvmpipe (LLVM 15.0.6, 256 bits) (MESA_LLVMPIPE))", "wall"),
    ("zink Vulkan 1.3(NVIDIA GeForce RTX 3080 (NVIDIA_PROPRIETARY))", "gpu"),
    ("softpipe", "wall"),
    ("Software Rasterizer", "wall"),
    ("D3D12 (Microsoft Basic Render Driver)", "wall"),
])
def test_auto_picks_the_timer_from_the_renderer_string(renderer, want):
    gl = ContextInfo(renderer=renderer, version="4.5", vendor="?")
    assert timing.choose(gl, "auto") == want
    assert timing.choose(gl, "wall") == "wall" and timing.choose(gl, "gpu") == "gpu"  # a request wins


def fake_ctx(renderer):
    return SimpleNamespace(info={"GL_RENDERER": renderer, "GL_VERSION": "4.5", "GL_VENDOR": "?"},
                           finish=lambda: None)


def test_a_gpu_request_without_a_gl_library_is_an_error(monkeypatch):
    monkeypatch.setattr(rawgl, "library", lambda: None)
    with pytest.raises(WorkFailed, match="GPU timer was requested.*no GL library"):
        timing.timer_for(fake_ctx("NVIDIA H100 80GB HBM3/PCIe/SSE2"), "gpu")


def test_auto_on_a_gpu_without_a_gl_library_falls_back_and_says_so(monkeypatch):
    monkeypatch.setattr(rawgl, "library", lambda: None)
    t = timing.timer_for(fake_ctx("NVIDIA H100 80GB HBM3/PCIe/SSE2"), "auto")
    assert isinstance(t, timing.WallTimer)
    assert "unavailable" in t.kind and "no GL library" in t.warning


def test_a_gl_library_without_the_query_calls_is_named():
    libc = ctypes.CDLL(ctypes.util.find_library("c"))  # a real library lacking every GL symbol
    with pytest.raises(RuntimeError, match="lacks a timer-query call.*glGenQueries"):
        timing.Queries(libc)


def test_glintview_timer_is_checked(monkeypatch):
    monkeypatch.setenv(timing.ENV, "GPU")
    assert timing.requested() == "gpu"
    monkeypatch.setenv(timing.ENV, "fast")
    with pytest.raises(BadInput, match="GLINTVIEW_TIMER=fast: expected one of auto, wall, gpu"):
        timing.requested()
    monkeypatch.delenv(timing.ENV)
    assert timing.requested() == "auto"


def test_without_libgl_the_egl_context_loads_libopengl():
    """An image with libEGL and libOpenGL but no libgl1 (glcontext would ask for libGL.so and fail)."""
    def load(name):
        if "OpenGL" not in name and "EGL" not in name:
            raise OSError(f"{name}: cannot open shared object file")

    assert context.gl_library(find=lambda n: None, load=load) == "libOpenGL.so.0"
    assert context.gl_library(find={"GL": "libGL.so.1"}.get, load=lambda n: None) == "libGL.so.1"
    assert context.gl_library(find=lambda n: None, load=lambda n: (_ for _ in ()).throw(OSError(n))) is None
    assert context.egl_library(find=lambda n: None, load=load) == "libEGL.so.1"


def test_device_index_from_the_environment_is_checked(monkeypatch):
    monkeypatch.setenv(context.DEVICE_ENV, "1")
    assert context.device_request() == (1, "GLCONTEXT_DEVICE_INDEX=1")
    assert context.device_request(0) == (0, "--device 0")  # the option wins
    monkeypatch.setenv(context.DEVICE_ENV, "gpu0")
    with pytest.raises(BadInput, match="GLCONTEXT_DEVICE_INDEX=gpu0: expected an EGL device index"):
        context.device_request()


class FakeClock:
    """time.perf_counter for glintview.timing: returns the times given, in seconds, in turn."""

    def __init__(self, *seconds):
        self.seconds = list(seconds)

    def perf_counter(self):
        return self.seconds.pop(0)


def test_the_wall_timer_records_milliseconds(monkeypatch):
    # a known answer, no real time: the clock reads 10.0 s then 10.25 s around the pass, so the sample
    # is 250 ms (seconds would record 0.25, microseconds 250000)
    t = timing.WallTimer(no_flush_context())
    frame(t, programs=("a",))  # the program's first frame is not counted
    monkeypatch.setattr(timing, "time", FakeClock(10.0, 10.25))
    frame(t, programs=("a",))
    assert list(t.samples["shade"]) == [pytest.approx(250.0, rel=1e-12)]


def test_a_wall_timer_holds_no_gl_query():
    # the viewer's report adds up every timer's held() queries (what its live GL objects are made of)
    assert timing.WallTimer(no_flush_context()).held() == 0


def test_the_gpu_timer_records_milliseconds():
    # GL_TIME_ELAPSED is in nanoseconds: 2,500,000 ns is 2.5 ms
    t, gl = gpu_timer()
    frame(t)  # the first frame of the program is not counted
    frame(t)
    gl.results[gl.begun[0]] = 1
    gl.results[gl.begun[1]] = 2_500_000
    t.collect(wait=True)
    assert list(t.samples["shade"]) == [pytest.approx(2.5, rel=1e-12)]
