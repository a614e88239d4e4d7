"""The viewer records what it shows (glintview/viewer/record.py): the Recorder alone, and the running viewer
under Xvfb recording a few frames of a camera motion at the viewport's size."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from glintview.animate.burn import read_counter, counter
from glintview.viewer.record import Recorder

REPO = Path(__file__).resolve().parent.parent
XVFB = shutil.which("xvfb-run")


def test_the_recorder_stops_at_its_count_and_on_a_size_change(tmp_path):
    import imageio.v2 as imageio

    r = Recorder("s")
    r.start(str(tmp_path / "a.gif"), frames=3)
    for i in range(5):
        r.add(counter(np.full((24, 40, 3), 90, np.uint8), i))
    assert not r.active and r.last == tmp_path / "a.gif" and "3 frames" in r.message[0]
    assert [read_counter(f[..., :3]) for f in imageio.mimread(r.last)] == [0, 1, 2]
    r.start(str(tmp_path / "b"))  # a folder of frames, until stopped
    r.add(np.zeros((8, 8, 3), np.uint8), ("A: zk16", "B: naive"))
    r.add(np.zeros((9, 8, 3), np.uint8))
    assert not r.active and "changed size" in r.message[0] and sorted(p.name for p in r.last.iterdir()) == ["0000.png"]
    r.path_text = str(tmp_path / "nowhere" / "x.mp4")
    r.toggle()  # the panel's button with a path that cannot be written: a message, no exception
    assert not r.active and "does not exist" in r.message[0]


@pytest.mark.window
@pytest.mark.skipif(XVFB is None, reason="xvfb-run is not installed: no display for the viewer's window")
def test_the_viewer_records_a_camera_motion(tmp_path):
    import imageio.v2 as imageio

    actions = [{"do": "record", "path": "rec.mp4", "frames": 4, "frame": 2}, {"do": "report", "path": "state.json"}]
    (tmp_path / "s.json").write_text(json.dumps(actions))
    # the orbit moves while recording: every recorded frame differs from the one before
    motion = [{"do": "orbit", "dx": 20, "dy": 0, "frame": f} for f in range(2, 8)]
    (tmp_path / "s.json").write_text(json.dumps(actions[:1] + motion + actions[1:]))
    cmd = [XVFB, "-a", "-s", "-screen 0 1280x1024x24", sys.executable, "-m", "glintview", "--debug", "view",
           "fullscreen", "--size", "400x240", "--panel-width", "240", "--render-scale", "0.5",
           "--script", "s.json", "--frames", "3"]
    r = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    with imageio.get_reader(tmp_path / "rec.mp4") as v:
        frames = [f for f in v]
    assert len(frames) == 4
    assert all(f.shape == (240, 160, 3) for f in frames)  # the viewport at its full size, not the 0.5 scale
    assert all(np.abs(a.astype(int) - b).mean() > 0.5 for a, b in zip(frames, frames[1:]))


def test_a_recording_draws_each_sun_its_own_sky_while_the_light_is_dragged(tmp_path):
    # outside a recording a held slider lets the nearest sky stand in for a new sun's (0.15 s each to
    # make); a recording's frames are each the real picture (glintview/viewer/app.py)
    actions = [{"do": "record", "path": "rec.mp4", "frames": 14, "frame": 2},
               {"do": "drag", "key": "light.elevation", "position": 0.8},
               {"do": "wait_frames", "n": 2},
               {"do": "report", "path": "state.json"}]
    (tmp_path / "s.json").write_text(json.dumps(actions))
    cmd = [XVFB, "-a", "-s", "-screen 0 1280x1024x24", sys.executable, "-m", "glintview", "--debug", "view",
           "snow", "--size", "400x240", "--panel-width", "240", "--render-scale", "0.5", "--script", "s.json"]
    r = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    state = json.loads((tmp_path / "state.json").read_text())
    assert state["values"]["A"]["light.elevation"] != 25.0  # the drag moved the light
    # the scene's sky and one for each sun the drag drew on the way (a stand-in would have left 2)
    assert state["resources"]["held"]["environments"] > 2, state["resources"]["held"]
