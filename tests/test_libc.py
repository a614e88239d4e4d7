"""The C library opened once (glintview/libc.py): the soaks' measures make no garbage a collection must free."""

import ctypes
import gc

from glintview import libc
from glintview.soak import live


def _garbage_after(calls) -> int:
    """Objects in reference cycles left by ``calls`` (gc.collect's count of unreachable ones), after a first
    round of them (a first call's imports make a few types once)."""
    calls()
    gc.collect()
    was = gc.isenabled()
    gc.disable()
    try:
        calls()
        return gc.collect()
    finally:
        if was:
            gc.enable()


def test_the_reports_measures_leave_no_cycles(ctx):
    # A CDLL opened per call left about 30 objects in cycles each (10,540 after 340 reports' worth with the
    # collector off, 2.4 MB), and a c_char_p cast to c_void_p two more; none now. Young collections free
    # most such cycles in the viewer, but a measure should not need them. Every measure a report takes
    # (glintview/viewer/app.py _resources), the GL objects' scan in the session's context among them.
    def calls():
        for _ in range(20):
            live.rss_kb()
            live.gl_objects()
            live.malloc_kb()
            live.mappings_kb()
            live.python_heap()
            live.trim()

    assert _garbage_after(calls) == 0


def test_a_function_is_made_once_per_signature():
    a = libc.function("malloc_trim", ctypes.c_int, ctypes.c_size_t)
    assert a is libc.function("malloc_trim", ctypes.c_int, ctypes.c_size_t)
    # another signature gets a pointer of its own: setting its types does not change the first one's
    b = libc.function("malloc_trim", ctypes.c_long, ctypes.c_size_t)
    assert b is not a and a.restype is ctypes.c_int and b.restype is ctypes.c_long
    assert libc.function("no_such_call_in_any_libc", None) is None
