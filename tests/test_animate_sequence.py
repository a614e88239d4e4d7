"""Sequences end to end (glintview/animate/sequence.py, encode.py, burn.py): every frame there, of the
requested size, in order, read back from the written file; outputs appear whole or not at all."""

from pathlib import Path

import numpy as np
import pytest

from glintview.animate import burn, encode, motion, panels
from glintview.animate.progress import FrameProgress
from glintview.animate.sequence import render_sequence


def _read(path: Path) -> list[np.ndarray]:
    import imageio.v2 as imageio

    if path.is_dir():
        return [imageio.imread(p) for p in sorted(path.iterdir())]
    if path.suffix == ".gif":
        return [f[..., :3] for f in imageio.mimread(path)]
    with imageio.get_reader(path) as r:
        return [f for f in r]


def _render(session, out: Path, size, frames=5, compare=(), layout="side", frame_format="png"):
    probe = session.load_scene("probe")
    m = motion.slide(probe, 0.125, size[0], frames)
    shown = panels.panels(session.catalog, probe, list(compare), layout)
    writer = encode.open_writer(encode.check_output(str(out), frame_format), 12.0, frame_format, frames)
    return render_sequence(session, shown, m, size, writer, layout=layout, counter=frame_format == "png",
                           progress=FrameProgress(frames, enabled=False))


@pytest.mark.parametrize("name,size", [("a.mp4", (64, 48)), ("a.webm", (48, 32)), ("a.gif", (63, 47)),
                                       ("frames", (40, 30)), ("odd.mp4", (63, 47))])
def test_n_frames_of_the_requested_size_in_order(session, tmp_path, name, size):
    out = tmp_path / name
    r = _render(session, out, size, frames=5)
    assert r.path == out and r.frames == 5 and not r.interrupted
    frames = _read(out)
    assert len(frames) == 5
    w, h = size
    expect = (h + h % 2, w + w % 2) if out.suffix in (".mp4", ".webm") else (h, w)  # yuv420p: even sizes
    assert all(f.shape[:2] == expect for f in frames)
    assert r.padded == (expect != (h, w))
    assert [burn.read_counter(f[:h, :w]) for f in frames] == list(range(5))
    assert [p.name for p in tmp_path.iterdir()] == [name]  # no temporary file left beside it


def test_compare_side_by_side_and_split(session, tmp_path):
    r = _render(session, tmp_path / "c.gif", (32, 32), frames=2, compare=["naive", "material.method=zk16,material.zk16.swizzle=false"])
    assert r.size == (3 * 32 + 2 * panels.GAP, 32)
    r = _render(session, tmp_path / "s.gif", (32, 32), frames=2, compare=["naive"], layout="split")
    assert r.size == (32, 32)


def test_exr_frames_hold_the_linear_image(session, tmp_path):
    pytest.importorskip("OpenEXR")
    import OpenEXR

    out = tmp_path / "hdr"
    r = _render(session, out, (16, 12), frames=3, frame_format="exr")
    names = sorted(p.name for p in out.iterdir())
    assert names == ["0000.exr", "0001.exr", "0002.exr"] and r.frames == 3
    with OpenEXR.File(str(out / "0001.exr")) as f:
        rgb = f.channels()["RGB"].pixels
    assert rgb.shape == (12, 16, 3) and rgb.dtype == np.float32 and float(rgb.max()) > 0.0


def test_a_frames_folder_is_replaced_whole(session, tmp_path):
    out = tmp_path / "frames"
    _render(session, out, (16, 16), frames=4)
    _render(session, out, (16, 16), frames=2)
    assert sorted(p.name for p in out.iterdir()) == ["0000.png", "0001.png"]
    (out / "notes.txt").write_text("mine")
    from glintview.errors import BadInput

    with pytest.raises(BadInput, match="notes.txt"):
        encode.check_output(str(out))


def test_a_failure_leaves_nothing(session, tmp_path):
    probe = session.load_scene("probe")
    bad = motion.Motion("ramp", 3, "boom", lambda i: (_ for _ in ()).throw(RuntimeError("boom")) if i == 1
                        else motion.Step({}))
    writer = encode.open_writer(tmp_path / "x.mp4", 12.0)
    with pytest.raises(RuntimeError):
        render_sequence(session, panels.panels(session.catalog, probe, []), bad, (16, 16), writer)
    assert list(tmp_path.iterdir()) == []


def test_the_counter_survives_its_own_round_trip():
    img = np.full((40, 64, 3), 128, np.uint8)
    for n in (0, 1, 77, 4095):
        assert burn.read_counter(burn.counter(img, n)) == n


def test_progress_says_frames_done_and_time_left():
    t = [0.0]
    p = FrameProgress(10, enabled=False, clock=lambda: t[0])
    t[0] = 4.0
    p.update(4)
    assert p.line() == "frame 4/10 ( 40%), 4.0 s, about 6.0 s left"
    p.update(10)
    assert "left" not in p.line()


def test_ctrl_c_inside_the_encoder_still_leaves_a_playable_video(session, tmp_path):
    # SIGINT delivered while the encoder writes a frame (where a KeyboardInterrupt made imageio-ffmpeg kill
    # ffmpeg: a video without its index): the loop stops before the next frame and the file is whole
    import os
    import signal

    probe = session.load_scene("probe")
    m = motion.slide(probe, 0.125, 64, 50)
    out = tmp_path / "cut.mp4"
    writer = encode.open_writer(out, 12.0)
    real_add = writer._add

    def add_and_interrupt(rgb, hdr):
        real_add(rgb, hdr)
        if writer.frames == 2:  # the third frame: the signal arrives inside the write
            os.kill(os.getpid(), signal.SIGINT)

    writer._add = add_and_interrupt
    # Python's own Ctrl-C handler, as at a terminal (a background job's tests start with SIGINT ignored)
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        r = render_sequence(session, panels.panels(session.catalog, probe, []), m, (64, 48), writer, counter=True)
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # the handler given back
    finally:
        signal.signal(signal.SIGINT, before)
    assert r.interrupted and r.frames == 3 and r.path == out
    frames = _read(out)  # readable: the index is there
    assert [burn.read_counter(f) for f in frames] == [0, 1, 2]
    assert [q.name for q in tmp_path.iterdir()] == ["cut.mp4"]
