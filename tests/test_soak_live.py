"""glintview/soak/live.py: the live GL objects a soak reports are all of them, however far their names
reach (Mesa never reuses a deleted name: a long run's names pass any fixed limit)."""

import ctypes

import pytest

from glintview import rawgl
from glintview.soak import live


def burn_names(kind_plural: str, n: int) -> None:
    """Make and delete ``n`` names, so the next one made is past them (Mesa)."""
    lib = rawgl.library()
    names = (ctypes.c_uint * n)()
    rawgl.function(lib, f"glGen{kind_plural}", None, ctypes.c_int, ctypes.POINTER(ctypes.c_uint))(n, names)
    rawgl.function(lib, f"glDelete{kind_plural}", None, ctypes.c_int, ctypes.POINTER(ctypes.c_uint))(n, names)


def test_objects_named_past_the_scan_floor_are_counted(ctx):
    before = live.gl_objects()
    burn_names("Textures", live.FLOOR + 500)
    burn_names("Buffers", live.FLOOR + 500)
    tex, buf = ctx.texture((4, 4), 3), ctx.buffer(reserve=16)
    try:
        if tex.glo <= live.FLOOR or buf.glo <= live.FLOOR:
            pytest.skip("this GL reuses deleted names: no name past the floor to count")
        after = live.gl_objects()
        assert after["Texture"] == before["Texture"] + 1
        assert after["Buffer"] == before["Buffer"] + 1
        assert after["total"] == before["total"] + 2
    finally:
        tex.release()
        buf.release()
    assert live.gl_objects() == before


def test_a_fresh_name_is_deleted_again(ctx):
    # programs and shaders exist as soon as they are made, so a fresh one left undeleted would be counted
    # here; a generated texture, buffer, framebuffer, vertex array, renderbuffer or query name is no object
    # until bound (glIs* is false), so for those kinds this checks only that a name is made
    before = live.gl_objects()
    for kind in live.KINDS:
        assert live._fresh_name(rawgl.library(), kind) > 0, kind
    assert live.gl_objects() == before


def test_resident_memory_by_mapping_adds_up_and_sees_a_large_block():
    import mmap

    before = live.mappings_kb()
    assert before is not None and all(v >= 0 for v in before.values())
    # the parts add up to the process's resident memory (read a moment apart: a few pages may differ)
    assert abs(sum(before.values()) - live.rss_kb()) < 1024
    # a private anonymous map of 16 MiB, every page touched (what glibc makes for a large block: an array
    # alone could land in a heap's free memory, as glibc raises its threshold after large frees), counts
    # among the large maps and not in the heap or the files
    block = mmap.mmap(-1, 16 << 20, flags=mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS)
    try:
        for offset in range(0, 16 << 20, mmap.PAGESIZE):
            block[offset] = 1
        after = live.mappings_kb()
        assert after["large"] - before["large"] >= 16 * 1024 - 64
        assert abs(after["heap"] - before["heap"]) < 1024 and abs(after["files"] - before["files"]) < 1024
    finally:
        block.close()
