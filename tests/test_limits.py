"""A render larger than the GL can hold fails with a clear error (exit 1), and the renderer stays usable."""

import pytest

from conftest import Lent
from glintview import cli
from glintview.commands import render as render_cmd
from glintview.errors import WorkFailed
from glintview.renderer import target_bytes


def test_targets_beyond_the_free_memory_are_refused_before_allocating(session):
    r = session.renderer
    scene = session.load_scene("dress")
    old = r.memory_free
    r.memory_free = lambda ctx: target_bytes((64, 64)) - 1  # one byte short of a 64 x 64 frame
    try:
        with pytest.raises(WorkFailed, match=r"64x64 image needs .* GiB .* free: render it smaller \(--size\)"):
            r.render(scene, size=(64, 64))
        assert r.size is None and r.hdr is None  # nothing half-made is kept
        r.render(scene, size=(32, 32))  # a smaller frame still fits: the renderer is usable
        assert r.read_ldr().shape == (32, 32, 3)
    finally:
        r.memory_free = old


def test_a_side_beyond_the_largest_texture_is_refused(session):
    r = session.renderer
    largest = int(session.ctx.info["GL_MAX_TEXTURE_SIZE"])
    with pytest.raises(WorkFailed, match=f"largest texture \\({largest} a side\\)"):
        r.resize((largest + 1, 8))
    r.resize((16, 16))  # and usable afterwards


def test_the_command_exits_1_with_the_message_and_writes_nothing(session, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(render_cmd, "Session", lambda: Lent(session))
    old = session.renderer.memory_free
    session.renderer.memory_free = lambda ctx: 1024
    try:
        code = cli.main(["render", "dress", "-o", str(tmp_path / "x.png"), "--size", "256x256"])
    finally:
        session.renderer.memory_free = old
    err = capsys.readouterr().err
    assert code == 1 and "render it smaller" in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []
