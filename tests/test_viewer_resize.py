"""The viewer's window resized to 1x1 and back (issue 14's limits), in a process of its own under Xvfb.

The resize is a real one: a small driver (below) runs the viewer as ``glintview view`` does and, at
chosen frames, asks glfw to resize the window (an X resize request on Xvfb), so the viewer sees the
events, sizes and framebuffer a user's window manager would give it. The viewer's script reports and
screenshots before, during and after.
"""

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

XVFB = shutil.which("xvfb-run")
SIZE = (640, 400)

pytestmark = [
    pytest.mark.window,
    pytest.mark.skipif(XVFB is None, reason="xvfb-run is not installed (Debian packages xvfb and xauth): no display"),
]

DRIVER = """
import json, sys
import glfw
from glintview.viewer import script

sizes = {int(k): v for k, v in json.loads(sys.argv[1]).items()}  # frame -> [w, h]
seen = []
step = script.Runner.step

def resizing_step(self, frame):
    if frame in sizes:
        glfw.set_window_size(self.viewer.window, *sizes[frame])
    if frame % 5 == 0:
        seen.append([frame, list(glfw.get_window_size(self.viewer.window)),
                     list(glfw.get_framebuffer_size(self.viewer.window))])
    step(self, frame)

script.Runner.step = resizing_step
from glintview.cli import main
try:
    rc = main(sys.argv[2:])
finally:
    with open("sizes.json", "w") as f:
        json.dump(seen, f)
sys.exit(rc)
"""


def test_the_viewer_survives_a_window_resized_to_1x1_and_back(tmp_path):
    (tmp_path / "driver.py").write_text(DRIVER)
    (tmp_path / "script.json").write_text(json.dumps([
        {"do": "set", "key": "material.density", "value": 3e6},
        {"do": "wait_idle", "timeout": 60},
        {"do": "wait_frames", "n": 2},
        {"do": "screenshot", "path": "before.png", "what": "window"},
        {"do": "screenshot", "path": "before-scene.png", "what": "scene"},
        {"do": "wait_frames", "n": 20},  # frame 10 and on: 1x1
        {"do": "report", "path": "tiny.json"},
        {"do": "set", "key": "material.density", "value": 5e7},  # changes while it is tiny
        {"do": "wait_frames", "n": 30},  # 7x3, then 1x1 again
        {"do": "set", "key": "material.density", "value": 3e6},
        {"do": "wait_frames", "n": 70},  # back to its size
        {"do": "wait_idle", "timeout": 60},
        {"do": "wait_frames", "n": 3},
        {"do": "screenshot", "path": "after.png", "what": "window"},
        {"do": "screenshot", "path": "after-scene.png", "what": "scene"},
        {"do": "report", "path": "after.json"},
    ]))
    sizes = {10: [1, 1], 60: [7, 3], 70: [1, 1], 90: list(SIZE)}
    cmd = [XVFB, "-a", "-s", "-screen 0 1280x1024x24", sys.executable, "driver.py", json.dumps(sizes), "--debug",
           "view", "probe", "--size", f"{SIZE[0]}x{SIZE[1]}", "--panel-width", "240", "--render-scale", "0.5",
           "--script", "script.json", "--timeout", "120"]
    res = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=180)
    assert res.returncode == 0, f"exit {res.returncode}\nstdout:\n{res.stdout}\nstderr:\n{res.stderr}"
    assert "Traceback" not in res.stderr, res.stderr
    seen = json.loads((tmp_path / "sizes.json").read_text())
    assert any(w == [1, 1] for _, w, _ in seen), f"the window never was 1x1: {seen}"
    assert seen[-1][1] == list(SIZE), seen[-1]
    tiny = json.loads((tmp_path / "tiny.json").read_text())
    assert tiny["render_error"] is None and tiny["problems"] == [] and tiny["gl_warning"] is None, tiny
    after = json.loads((tmp_path / "after.json").read_text())
    assert after["render_error"] is None and after["gl_warning"] is None and after["problems"] == [], after
    before, back = (np.asarray(Image.open(tmp_path / n).convert("RGB")) for n in ("before.png", "after.png"))
    assert back.shape == before.shape == (SIZE[1], SIZE[0], 3)
    # the same values at the same size: the very image of before the resizes, and the panel drawn again
    s0, s1 = (np.asarray(Image.open(tmp_path / n).convert("RGB")) for n in ("before-scene.png", "after-scene.png"))
    assert s0.shape == s1.shape and s0.shape[0] > 100
    assert np.array_equal(s0, s1), np.abs(s0.astype(int) - s1.astype(int)).max()
    panel = back[:, SIZE[0] - 240:].astype(np.int16)
    assert len(np.unique(panel.reshape(-1, 3), axis=0)) > 50, "the panel is blank after the window came back"
