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


SMAPS = """\
55d0c0000000-55d0c2000000 rw-p 00000000 00:00 0                          [heap]
Size:              32768 kB
Rss:                1000 kB
7f0000000000-7f0000400000 rw-p 00000000 00:00 0 
Size:               4096 kB
Rss:                 300 kB
VmFlags: rd wr mr mw me ac sd
7f0000400000-7f0000410000 rw-p 00000000 00:00 0 
Rss:                  20 kB
7f0000500000-7f0000600000 r-xp 00000000 00:00 0 
Rss:                 700 kB
7f0000600000-7f0000800000 rw-p 00000000 00:00 0                          [anon:glintview arena]
Rss:                  40 kB
7f0001000000-7f0001100000 r-xp 00000000 08:01 1234                       /usr/lib/x86_64-linux-gnu/libLLVM-15.so.1
Rss:                5000 kB
7f0002000000-7f0002100000 rw-s 00000000 08:01 99                         /tmp/my folder/scratch file (deleted)
Rss:                   6 kB
7f0003000000-7f0003100000 rw-s 00000000 00:01 7                          /memfd:mesa (deleted)
Rss:                   7 kB
7f0004000000-7f0004100000 rw-s 00000000 00:05 8                          /SYSV00000000 (deleted)
Rss:                   8 kB
7f0005000000-7f0005100000 rw-p 00000000 08:01 42                         /home/user/a path with spaces.bin
Rss:                   9 kB
7ffd00000000-7ffd00800000 rw-p 00000000 00:00 0                          [stack]
Rss:                 136 kB
"""


def test_each_mapping_is_sorted_by_what_it_is(tmp_path):
    f = tmp_path / "smaps"
    f.write_text(SMAPS)
    # the heap; a 4 MiB anonymous map and a named 2 MiB one large; a 64 KiB one, executable code and the main
    # stack small; a library and a file with spaces in its path files; deleted files, memfd and System V shared
    assert live.mappings_kb(str(f)) == {"heap": 1000, "large": 340, "small": 20 + 700 + 136, "files": 5009,
                                        "shared": 6 + 7 + 8}


def test_the_heap_is_trimmed_when_due_and_after_a_rebuild():
    done = []
    t = live.Trimmer(30.0, now=100.0, trim=lambda: done.append(1))
    assert not t(110.0) and not t(129.9)  # not yet due
    assert t(130.0) and t.count == 1  # due 30 s after the last
    assert not t(150.0)
    assert t(151.0, force=True) and t.count == 2  # a rebuild: at once, and the period starts again
    assert not t(180.0) and t(181.0)
    assert len(done) == 3 == t.count
    # their cost, in the thread's time: each a few microseconds of list append here
    summary = t.summary()
    assert summary["count"] == 3 and 0 <= summary["max_ms"] <= summary["ms"] < 50
