"""The running viewer, each test in a process of its own under Xvfb (docs/platform.md).

Scripted mode drives it: ``--frames/--screenshot`` and ``--script`` actions
(glintview/viewer/script.py), with small windows and a reduced internal
resolution so that each run stays within seconds on llvmpipe.
"""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

REPO = Path(__file__).resolve().parent.parent
XVFB = shutil.which("xvfb-run")
SIZE = (640, 400)
PANEL = 280

pytestmark = [
    pytest.mark.window,
    pytest.mark.skipif(XVFB is None, reason="xvfb-run is not installed (Debian packages xvfb and xauth): no display for the viewer's window"),
]


def viewer(tmp_path, *args, timeout=90):
    # -f: xvfb-run's X authority file in the test's folder, not in a temporary folder of its own. Its removal
    # of that folder failed in 2 of 3 clean-clone CI runs on 2026-12-16 (exit 5, "problem while cleaning up
    # temporary directory", the viewer's own exit status lost), each time on the same test, never when run
    # alone; the cause is not known. With -f there is no such folder to remove.
    cmd = [XVFB, "-a", "-f", str(tmp_path / ".Xauthority"), "-s", "-screen 0 1280x1024x24", sys.executable, "-m", "glintview", "--debug", "view",
           "--size", f"{SIZE[0]}x{SIZE[1]}", "--panel-width", str(PANEL), "--render-scale", "0.5", *map(str, args)]
    return subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=timeout)


def script(tmp_path, actions, name="script.json"):
    path = tmp_path / name
    path.write_text(json.dumps(actions))
    return path


def image(path):
    return np.asarray(Image.open(path).convert("RGB")).astype(np.int16)


def ok(res):
    assert res.returncode == 0, f"exit {res.returncode}\nstdout:\n{res.stdout}\nstderr:\n{res.stderr}"


def test_scripted_screenshot_shows_panel_and_scene(tmp_path):
    shot = tmp_path / "shot.png"
    res = viewer(tmp_path, "fullscreen", "--frames", "3", "--screenshot", shot)
    ok(res)
    img = image(shot)
    assert img.shape == (SIZE[1], SIZE[0], 3)
    scene, panel = img[:, : SIZE[0] - PANEL], img[:, SIZE[0] - PANEL:]
    # the scene: glints, i.e. many pixels well above the background and a spread of values
    assert (scene.max(axis=2) > 120).mean() > 0.005 and scene.std() > 10, "the scene region is blank"
    # the panel: text and widgets, i.e. many colours and edges
    colours = len(np.unique(panel.reshape(-1, 3), axis=0))
    assert colours > 50 and panel.std() > 15, "the panel region is blank"
    assert np.abs(np.diff(panel.mean(axis=2), axis=1)).mean() > 2.0  # text has edges


def test_moving_a_slider_changes_the_uniform_and_the_image(tmp_path):
    s = script(tmp_path, [
        {"do": "wait_frames", "n": 2},
        {"do": "report", "path": "before.json"},
        {"do": "screenshot", "path": "before.png", "what": "scene"},
        # real mouse events on the panel's density slider
        {"do": "drag", "key": "material.density", "position": 0.85},
        {"do": "wait_idle"},
        {"do": "report", "path": "dragged.json"},
        {"do": "screenshot", "path": "dragged.png", "what": "scene"},
        # an unlinked pair: the v axis alone (anisotropic roughness)
        {"do": "drag", "key": "material.roughness", "axis": "v", "position": 0.9},
        {"do": "wait_idle"},
        {"do": "report", "path": "aniso.json"},
        # the function every slider calls, beyond the roughness: held below it, with a hint
        {"do": "slider", "key": "material.micro_roughness", "position": 0.99},
        {"do": "wait_frames", "n": 2},
        {"do": "report", "path": "micro.json"},
        {"do": "screenshot", "path": "micro.png", "what": "window"},
    ])
    ok(viewer(tmp_path, "fullscreen", "--script", s))
    before, dragged, micro = (json.loads((tmp_path / n).read_text()) for n in ("before.json", "dragged.json", "micro.json"))
    d0, d1 = before["values"]["A"]["material.density"], dragged["values"]["A"]["material.density"]
    assert d1 > 100 * d0, (d0, d1)
    assert before["uniforms"]["A"]["uDensity"] == pytest.approx(d0, rel=1e-6)
    assert dragged["uniforms"]["A"]["uDensity"] == pytest.approx(d1, rel=1e-6)  # the uniform the shader reads
    assert before["image"]["sha1"] != dragged["image"]["sha1"]
    assert np.abs(image(tmp_path / "before.png") - image(tmp_path / "dragged.png")).mean() > 1.0
    aniso = json.loads((tmp_path / "aniso.json").read_text())
    gu, gv = aniso["values"]["A"]["material.roughness"]
    assert gu == before["values"]["A"]["material.roughness"][0] and gv > gu + 0.2
    assert aniso["uniforms"]["A"]["uRoughness"] == pytest.approx([gu, gv], rel=1e-6)
    # micro roughness: kept below roughness, the hint shown, nothing crashed
    g, l = micro["values"]["A"]["material.roughness"], micro["values"]["A"]["material.micro_roughness"]
    assert all(b < a for a, b in zip(g, l))
    assert "below roughness" in micro["hints"]["material.micro_roughness"]
    assert micro["uniforms"]["A"]["uMicroRoughness"] == pytest.approx(l, rel=1e-6)
    assert micro["problems"] == [] and micro["render_error"] is None


def test_hot_reload_valid_broken_fixed(tmp_path):
    shaders = tmp_path / "shaders"
    shutil.copytree(REPO / "shaders", shaders)
    beckmann = (shaders / "lib" / "beckmann.glsl").read_text()
    anchor = "vec3 fresnel_schlick(vec3 f0, float cos_theta) {"
    assert anchor in beckmann, "the test edits fresnel_schlick in lib/beckmann.glsl: update the anchor"
    api = (shaders / "lib" / "glint_api.glsl").read_text()
    s = script(tmp_path, [
        {"do": "wait_frames", "n": 2},
        {"do": "screenshot", "path": "s0.png", "what": "scene"},
        {"do": "edit", "file": "lib/beckmann.glsl", "replace": [anchor, anchor + "\n    f0 *= 0.25;"]},  # valid, included
        {"do": "wait_reload"},
        {"do": "screenshot", "path": "s1.png", "what": "scene"},
        {"do": "edit", "file": "lib/glint_api.glsl", "text": "this is not glsl;\n" + api},  # broken, line 1
        {"do": "wait_reload"},
        {"do": "wait_frames", "n": 2},
        {"do": "screenshot", "path": "s2.png", "what": "scene"},
        {"do": "screenshot", "path": "w2.png", "what": "window"},
        {"do": "report", "path": "broken.json"},
        {"do": "edit", "file": "lib/glint_api.glsl", "text": api},  # fixed
        {"do": "wait_reload"},
        {"do": "screenshot", "path": "s3.png", "what": "scene"},
        {"do": "report", "path": "fixed.json"},
    ])
    ok(viewer(tmp_path, "fullscreen", "--shaders", shaders, "--script", s))
    s0, s1, s2, s3 = (image(tmp_path / f"s{i}.png") for i in range(4))
    assert np.abs(s0 - s1).mean() > 1.0, "a valid edit did not change the image"
    assert s1.mean() < s0.mean()  # F0 quartered: darker
    assert np.array_equal(s1, s2), "a broken edit changed the image on screen"
    assert np.array_equal(s1, s3), "the fix did not bring back the edited image"
    broken = json.loads((tmp_path / "broken.json").read_text())
    assert broken["problems"], "the broken edit was not reported"
    where = [tuple(x) for p in broken["problems"] for x in p["locations"]]
    assert ("shaders/lib/glint_api.glsl", 1) in where, broken["problems"]
    assert "shaders/lib/glint_api.glsl:1:" in broken["problems"][0]["message"]
    fixed = json.loads((tmp_path / "fixed.json").read_text())
    assert fixed["problems"] == []
    good = [r for r in fixed["reloads"] if r["ok"]]
    assert len(good) == 2 and all(r["latency_s"] is not None and r["latency_s"] < 10 for r in good)
    # the panel shows the error: red text in the panel region of the window screenshot
    panel = image(tmp_path / "w2.png")[:, SIZE[0] - PANEL:]
    red = (panel[..., 0] > 200) & (panel[..., 1] < 140) & (panel[..., 2] < 140)
    assert red.sum() > 50


def test_a_shader_broken_at_start_shows_the_error_then_recovers(tmp_path):
    shaders = tmp_path / "shaders"
    shutil.copytree(REPO / "shaders", shaders)
    api = (shaders / "lib" / "glint_api.glsl").read_text()
    (shaders / "lib" / "glint_api.glsl").write_text("this is not glsl;\n" + api)
    s = script(tmp_path, [
        {"do": "wait_frames", "n": 3},
        {"do": "report", "path": "broken.json"},
        {"do": "edit", "file": "lib/glint_api.glsl", "text": api},
        {"do": "wait_reload"},
        {"do": "report", "path": "fixed.json"},
    ])
    ok(viewer(tmp_path, "fullscreen", "--shaders", shaders, "--script", s, "--screenshot", "window.png"))
    broken, fixed = (json.loads((tmp_path / n).read_text()) for n in ("broken.json", "fixed.json"))
    assert broken["image"] is None and ["shaders/lib/glint_api.glsl", 1] in broken["problems"][0]["locations"]
    assert fixed["problems"] == [] and fixed["image"]["mean"] > 1.0
    assert [r["ok"] for r in fixed["reloads"]] == [False, True] and fixed["reloads"][-1]["latency_s"] is not None


def test_compare_split_and_presets_in_the_viewer(tmp_path):
    s = script(tmp_path, [
        {"do": "compare", "on": True, "divider": 0.5, "edit": "B"},
        {"do": "set", "key": "material.method", "value": "smooth", "side": "B"},
        {"do": "set", "key": "material.density", "value": "3e7", "side": "A"},
        {"do": "orbit", "dx": 30, "dy": -10},
        {"do": "wait_frames", "n": 2},
        {"do": "screenshot", "path": "split.png", "what": "scene"},
        {"do": "drag_view", "dx": -90, "dy": 0, "at": [0.5, 0.5], "frames": 4},  # grab the divider
        {"do": "report", "path": "divider.json"},
        {"do": "compare", "edit": "A"},
        {"do": "save_preset", "path": "look.toml"},
        {"do": "report", "path": "saved.json"},
        {"do": "set", "key": "material.density", "value": 5.0},
        {"do": "load_preset", "path": "look.toml"},
        {"do": "wait_frames", "n": 1},
        {"do": "report", "path": "loaded.json"},
    ])
    ok(viewer(tmp_path, "fullscreen", "--script", s))
    split = image(tmp_path / "split.png")
    w = split.shape[1]
    left, right = split[:, : w // 2 - 2], split[:, w // 2 + 2:]
    def roughness_of_image(x):  # mean difference between horizontal neighbours
        return np.abs(np.diff(x.mean(axis=2), axis=1)).mean()

    assert roughness_of_image(left) > 4 * roughness_of_image(right)  # A zk16: glints; B smooth: a smooth highlight
    assert right.mean() > 5  # and B is lit
    divider = json.loads((tmp_path / "divider.json").read_text())
    assert divider["divider"] == pytest.approx(0.25, abs=0.02)  # dragged a quarter of the viewport to the left
    assert divider["camera"]["position"] == json.loads((tmp_path / "saved.json").read_text())["camera"]["position"]
    saved, loaded = (json.loads((tmp_path / n).read_text()) for n in ("saved.json", "loaded.json"))
    assert saved["values"]["A"]["material.density"] == 3e7
    assert loaded["values"]["A"] == saved["values"]["A"]
    assert loaded["camera"]["preset"] == "viewer"
    assert loaded["camera"]["position"] == pytest.approx(saved["camera"]["position"])


def test_bad_input_exits_2_before_a_window(tmp_path):
    from glintview.cli import main

    for args, message in [
        (["view", "nosuchscene", "--frames", "1"], "no such scene"),
        (["view", "fullscreen", "--set", "material.density=-3", "--frames", "1"], "material.density"),
        (["view", "fullscreen", "--set", "material.micro_roughness=0.9", "--frames", "1"], "alpha_l must stay below"),
        (["view", "fullscreen", "--size", "12x", "--frames", "1"], "WIDTHxHEIGHT"),
        (["view", "fullscreen", "--screenshot", str(tmp_path / "x.jpg")], ".png"),
        (["view", "fullscreen", "--script", str(tmp_path / "missing.json")], "no such script"),
        (["view", "fullscreen", "--shaders", str(tmp_path), "--frames", "1"], "not a shader tree"),
    ]:
        assert main(args) == 2, args


def test_start_uses_view_defaults():
    from glintview.commands import view

    args = view.defaults("fullscreen")
    assert args.scene == "fullscreen" and args.set == [] and args.frames is None
    assert view.options(args).scene == "fullscreen"
    assert view.options(view.defaults()).scene == view.default_scene()


def test_a_method_file_dropped_in_while_running_is_listed(tmp_path):
    shaders = tmp_path / "shaders"
    shutil.copytree(REPO / "shaders", shaders)
    mine = ('// @method A prototype: the smooth BRDF, scaled\n// @param gain float 1.0 range=0:4 "scale"\n'
            '#include "lib/glint_api.glsl"\n#include "lib/beckmann.glsl"\nuniform float p_gain;\n'
            'GlintResult glint_ndf(GlintInput g) { return glint_result(p_gain * beckmann_D(g.wm, uRoughness)); }\n')
    s = script(tmp_path, [
        {"do": "wait_frames", "n": 2},
        {"do": "edit", "file": "glints/mine.glsl", "text": mine},  # a new file: a new method
        {"do": "wait_reload"},
        {"do": "set", "key": "material.method", "value": "mine"},
        {"do": "set", "key": "material.mine.gain", "value": 0.5},
        {"do": "wait_idle"},
        {"do": "report", "path": "mine.json"},
        {"do": "edit", "file": "glints/bad.glsl", "text": '// @param x floot 1 "typo"\n'},  # broken: left out
        {"do": "wait_reload"},
        {"do": "wait_frames", "n": 2},
        {"do": "report", "path": "bad.json"},
    ])
    res = viewer(tmp_path, "fullscreen", "--shaders", shaders, "--script", s)
    assert res.returncode == 1 and "shaders/glints/bad.glsl:1" in res.stderr, res.stderr  # ends on a broken file
    mine_r, bad_r = (json.loads((tmp_path / n).read_text()) for n in ("mine.json", "bad.json"))
    assert "mine" in mine_r["methods"] and mine_r["problems"] == [] and mine_r["render_error"] is None
    assert mine_r["values"]["A"]["material.method"] == "mine" and mine_r["uniforms"]["A"]["p_gain"] == 0.5
    assert mine_r["image"]["mean"] > 1.0
    assert "bad" not in bad_r["methods"] and "mine" in bad_r["methods"]
    assert [tuple(x) for p in bad_r["problems"] for x in p["locations"]] == [("shaders/glints/bad.glsl", 1)]
    assert bad_r["image"]["sha1"] == mine_r["image"]["sha1"]  # the picture is unchanged


def test_a_light_dragged_under_the_sky_makes_one_sky_and_ends_on_its_own(tmp_path):
    # each sun direction is a sky of its own (0.15 to 0.2 s to make): while the light's slider is dragged
    # the last sky stands in (glintview/renderer.py environment), and the drag's end draws the right one
    s = script(tmp_path, [
        {"do": "wait_frames", "n": 2},
        {"do": "drag", "key": "light.elevation", "position": 0.8},  # three motion events, as a hand makes
        {"do": "wait_idle"},
        {"do": "report", "path": "dragged.json"},
    ])
    # at --render-scale 0.125 (the refiner's least) a drag renders at full scale: no refinement after it
    # draws the picture again, so the drag's end must (glintview/viewer/app.py: stood_in)
    ok(viewer(tmp_path, "snow", "--script", s, "--render-scale", "0.125"))
    dragged = json.loads((tmp_path / "dragged.json").read_text())
    elevation = dragged["values"]["A"]["light.elevation"]
    assert elevation != 25.0  # the scene's value: the drag moved the light
    # the scene's sky and the drag's last: none for the sun's places on the way (one each before)
    assert dragged["resources"]["held"]["environments"] == 2, dragged["resources"]["held"]
    # the same light set in another viewer: the same picture, so the drag ended with its own sky
    s = script(tmp_path, [
        {"do": "wait_frames", "n": 2},
        {"do": "set", "key": "light.elevation", "value": elevation},
        {"do": "wait_idle"},
        {"do": "report", "path": "set.json"},
    ], name="set.json.script")
    ok(viewer(tmp_path, "snow", "--script", s, "--render-scale", "0.125"))
    typed = json.loads((tmp_path / "set.json").read_text())
    assert typed["values"]["A"]["light.elevation"] == elevation
    assert typed["image"]["sha1"] == dragged["image"]["sha1"]
