"""``glintview animate`` as a user runs it (glintview/commands/animate.py): bad input is exit 2 naming the
file, key or option, with nothing written; Ctrl-C leaves a playable file of the frames rendered so far."""

import signal
import subprocess
import sys
import time

import pytest

from cliutil import REPO, glintview

BROKEN_TABLE = """
[geometry]
generator = "plane"
[camera.a]
position = [0.0, -10.0, 5.0]
[animation]
motion = "light"
light = [ { time = 0.0, elevation = 10.0, azimuth = 0.0 }, { time = 2.0, elevation = 20.0, azimut = 0.0 } ]
"""


def test_a_broken_animation_table_is_bad_input(tmp_path):
    scene = tmp_path / "broken.toml"
    scene.write_text(BROKEN_TABLE)
    r = glintview("animate", scene, "-o", tmp_path / "x.mp4", "--frames", "2")
    assert r.returncode == 2, r.stderr
    assert "broken.toml" in r.stderr and "animation.light[2].azimut" in r.stderr and "Traceback" not in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["broken.toml"]


@pytest.mark.parametrize("args,needle", [
    (["-o", "{tmp}/x.avi"], ".mp4"),
    (["-o", "{tmp}/nowhere/x.mp4"], "does not exist"),
    (["-o", "{tmp}/x.mp4", "--ramp", "material.densty=1:2"], "did you mean material.density"),
    (["-o", "{tmp}/x.mp4", "--ramp", "render.view=beauty:level"], "a ramp moves a number parameter"),
    (["-o", "{tmp}/x.mp4", "--light-path", "10"], "ELEVATION:AZIMUTH"),
    (["-o", "{tmp}/x.mp4", "--dolly", "isotropic:nope"], "nope"),
    (["-o", "{tmp}/x.mp4", "--compare", "nave"], "--compare"),
    (["-o", "{tmp}/x.mp4", "--path"], "--path"),
    (["-o", "{tmp}/x.mp4", "--orbit", "--flicker-map", "{tmp}/m.png"], "--flicker-map"),
    (["-o", "{tmp}/x.mp4", "--layout", "split", "--compare", "naive", "--compare", "fpp"], "--layout split"),
])
def test_bad_options_are_bad_input(tmp_path, args, needle):
    r = glintview("animate", "snow", *[a.format(tmp=tmp_path) for a in args], "--size", "16x16", "--frames", "2")
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert needle in r.stderr and "Traceback" not in r.stderr
    assert list(tmp_path.iterdir()) == []


def test_slide_with_a_flicker_map(tmp_path):
    r = glintview("animate", "probe", "-o", tmp_path / "p.gif", "--slide", "--frames", "3", "--size", "32x32",
                  "--compare", "naive", "--flicker-map", tmp_path / "map.png", "--quiet")
    assert r.returncode == 0, r.stderr
    assert "flicker ratio " in r.stdout and "naive " in r.stdout and (tmp_path / "map.png").stat().st_size > 10_000


def _sigint_as_at_a_terminal():
    # a shell that runs the tests as a background job (``make test &``, nohup) starts them with SIGINT
    # ignored, and a child inherits that: the Ctrl-C below would do nothing (as it should, there)
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_leaves_a_playable_file(tmp_path):
    import imageio.v2 as imageio

    from glintview.animate.burn import read_counter

    out = tmp_path / "cut.mp4"
    p = subprocess.Popen([sys.executable, "-m", "glintview", "animate", "probe", "-o", str(out), "--size", "32x32",
                          "--frames", "4000", "--counter"], cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, preexec_fn=_sigint_as_at_a_terminal)
    try:
        first = p.stderr.readline()  # the progress line of the first frame (not a terminal: a line per tenth)
        assert first.startswith("frame 1/4000"), first
        time.sleep(0.5)
        p.send_signal(signal.SIGINT)
        stdout, stderr = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 130, stderr
    assert "interrupted" in stderr and "wrote" in stdout
    with imageio.get_reader(out) as r:
        frames = [f for f in r]
    assert 1 <= len(frames) < 4000
    assert [read_counter(f) for f in frames] == list(range(len(frames)))  # every frame so far, in order
    assert [q.name for q in tmp_path.iterdir()] == ["cut.mp4"]
