"""Issue 13's done-when, in the running viewer (under Xvfb, a process of its own): a user's mesh file with
a density map painted on, under the sky with shadows, saved as EXR; the centre pixel's texel readout."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import OpenEXR
import pytest
from PIL import Image

XVFB = shutil.which("xvfb-run")

pytestmark = [
    pytest.mark.window,
    pytest.mark.skipif(XVFB is None, reason="xvfb-run is not installed (Debian packages xvfb and xauth)"),
]


def test_view_a_mesh_file_with_a_density_map_and_save_exr(tmp_path):
    import trimesh

    trimesh.creation.icosphere(subdivisions=3, radius=1.0).export(tmp_path / "ball.ply")
    Image.fromarray(np.full((4, 4), 255, np.uint8)).save(tmp_path / "all.png")
    actions = [
        {"do": "wait_frames", "n": 3},
        {"do": "set", "key": "material.density_map", "value": str(tmp_path / "all.png")},
        {"do": "wait_frames", "n": 3},
        {"do": "screenshot", "path": "shot.exr"},
        {"do": "screenshot", "path": "shot.png", "what": "scene"},
        {"do": "report", "path": "r.json"},
    ]
    (tmp_path / "s.json").write_text(json.dumps(actions))
    cmd = [XVFB, "-a", "-s", "-screen 0 1280x1024x24", sys.executable, "-m", "glintview", "--debug", "view",
           str(tmp_path / "ball.ply"), "--size", "480x300", "--panel-width", "240", "--render-scale", "0.5",
           "--script", str(tmp_path / "s.json")]
    res = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, f"stdout:\n{res.stdout}\nstderr:\n{res.stderr}"
    assert "box projection" in res.stderr  # the icosphere has no uvs: the viewer says what it made
    rep = json.loads((tmp_path / "r.json").read_text())
    assert rep["render_error"] is None
    assert rep["values"]["A"]["environment.map"] == "sky" and rep["values"]["A"]["light.shadows"] is True
    # the centre pixel sees the ball: its footprint, microdetails and the map's texels per pixel
    assert rep["footprint"] and rep["footprint"] > 0
    assert "uv wide" in rep["texels"] and "microdetails" in rep["texels"] and "density map" in rep["texels"]
    with OpenEXR.File(str(tmp_path / "shot.exr")) as f:
        px = np.asarray(next(iter(f.channels().values())).pixels)
    assert px.dtype == np.float32 and px.shape[-1] == 4
    body, sky = px[..., 3] > 0, px[..., 3] == 0
    assert body.mean() > 0.05 and sky.mean() > 0.05
    assert np.all(np.isfinite(px)) and px[body][:, :3].mean() > 0 and px[sky][:, :3].mean() > 0
    png = np.asarray(Image.open(tmp_path / "shot.png").convert("RGB"))
    assert png.shape[:2] == px.shape[:2]  # the scene image, at the internal size


def test_a_saved_map_changes_the_frame_key(session, tmp_path):
    """The viewer re-renders when a file its scene reads changes (Viewer._asset_stamps is part of the
    frame's key), as it does for a saved shader."""
    import os
    from types import SimpleNamespace

    from glintview.viewer.app import Viewer
    from glintview.viewer.model import ViewerModel

    png = tmp_path / "m.png"
    Image.fromarray(np.zeros((2, 2), np.uint8)).save(png)
    scene = session.load_scene("dress").with_values({"material.roughness_map": str(png)})
    v = SimpleNamespace(model=ViewerModel(scene, session.registry), registry=session.registry,
                        _assets=(), _assets_polled=float("-inf"), ASSET_POLL_S=Viewer.ASSET_POLL_S)
    first = Viewer._asset_stamps(v, 0.0)
    paths = {s[0] for s in first}
    assert str(png) in paths and scene.values["material.density_map"] in paths
    assert Viewer._asset_stamps(v, 0.1) == first  # within the poll interval: not stat-ed again
    Image.fromarray(np.full((3, 3), 9, np.uint8)).save(png)
    os.utime(png, ns=(10**18, 10**18))
    assert Viewer._asset_stamps(v, 0.1) == first
    assert Viewer._asset_stamps(v, 1.0) != first
