"""What a new user trips over on the command line (issue 10): degenerate cameras, broken method
files, inconsistent options and messages. Bad input exits 2 with one clear message, never a
traceback and never a file written; a notice that does not stop the work is a warning."""

import json
import os
import shutil
import subprocess
import sys
import warnings

import pytest

from cliutil import REPO, glintview
from glintview import paths
from glintview.errors import BadInput, Notice
from glintview.registry import catalog
from glintview.scene import parse

MESH = '[geometry]\ngenerator = "plane"\n'


def _bad(r, *needles):
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    assert "Traceback" not in r.stderr and r.stderr.count("glintview: error:") == 1, r.stderr
    for n in needles:
        assert n in r.stderr, (n, r.stderr)


# ---------------------------------------------------------------- item 4: degenerate cameras

@pytest.mark.parametrize("camera, keys", [
    ("position = [1.0, 2.0, 3.0]\ntarget = [1.0, 2.0, 3.0]", ["camera.a.position", "camera.a.target"]),
    ("position = [0.0, 0.0, 3.0]\ntarget = [0.0, 0.0, 0.0]", ["camera.a.up", "parallel"]),  # default up = +z
    ("position = [0.0, 0.0, 3.0]\nup = [0.0, 0.0, -2.0]", ["camera.a.up", "parallel"]),
    ("position = [0.0, -3.0, 1.0]\nup = [0.0, 0.0, 0.0]", ["camera.a.up", "nonzero"]),
    ("target = [0.0, 0.0, 0.0]", ["camera.a.position", "missing"]),
])
def test_degenerate_camera_is_bad_input_naming_the_keys(camera, keys):
    with pytest.raises(BadInput) as e:
        parse(__import__("tomllib").loads(f"{MESH}[camera.a]\n{camera}\n"), catalog(paths.shaders_root()).registry,
              "t.toml")
    assert str(e.value).startswith("t.toml: ") and all(k in str(e.value) for k in keys), str(e.value)


def test_a_camera_just_off_the_pole_is_fine():
    cat = catalog(paths.shaders_root())
    scene = parse(__import__("tomllib").loads(f"{MESH}[camera.a]\nposition = [0.0, 0.01, 3.0]\n"), cat.registry, "t")
    assert scene.camera("a").up == (0.0, 0.0, 1.0)


def test_degenerate_camera_exits_2_and_writes_nothing(tmp_path):
    (tmp_path / "eye.toml").write_text(f"{MESH}[camera.a]\nposition = [1.0, 1.0, 1.0]\ntarget = [1.0, 1.0, 1.0]\n")
    out = tmp_path / "x.png"
    _bad(glintview("render", tmp_path / "eye.toml", "-o", out), "eye.toml", "camera.a.position", "camera.a.target")
    assert not out.exists()


# ---------------------------------------------------------------- item 5: broken method files

BROKEN = '// @method Broken on purpose\n// @param gain floot 1.0 "a typo in the kind"\nGlintResult glint_ndf(GlintInput g);\n'


@pytest.fixture
def shaders(tmp_path):
    """A copy of the shader tree with one malformed method file, glints/broken.glsl (line 2)."""
    root = tmp_path / "shaders"
    shutil.copytree(REPO / "shaders", root)
    (root / "glints" / "broken.glsl").write_text(BROKEN)
    return root


def test_a_broken_method_file_is_reported_and_left_out(shaders):
    with pytest.warns(Notice, match=r"shaders/glints/broken\.glsl:2: @param gain: unknown kind 'floot'"):
        cat = catalog(shaders)
    assert "broken" not in cat.methods and {"zk16", "smooth", "naive"} <= set(cat.methods)
    assert "shaders/glints/broken.glsl:2" in cat.broken["broken"]
    assert "broken" not in cat.registry["material.method"].choices
    with pytest.raises(BadInput, match=r"--method broken: the method file is broken.*broken\.glsl:2"):
        cat.check_method("broken", "--method")


def _glintview_with_shaders(root, *args, cwd):
    """The command line with the shader tree at ``root`` (as a checkout whose shaders/ is that copy)."""
    code = ("import sys; from pathlib import Path; import glintview.paths as p; "
            f"p.shaders_root = lambda: Path({str(root)!r}); from glintview.cli import main; sys.exit(main(sys.argv[1:]))")
    return subprocess.run([sys.executable, "-c", code, *map(str, args)], capture_output=True, text=True, cwd=cwd,
                          timeout=120)


def test_a_broken_method_file_does_not_break_other_commands(shaders, tmp_path):
    r = _glintview_with_shaders(shaders, "render", "probe", "--size", "16x16", "-o", tmp_path / "a.png", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stderr.count("glintview: warning: shaders/glints/broken.glsl:2:") == 1, r.stderr
    assert "left out" in r.stderr and (tmp_path / "a.png").exists()
    r = _glintview_with_shaders(shaders, "render", "probe", "--method", "broken", "-o", tmp_path / "b.png", cwd=tmp_path)
    _bad(r, "--method broken", "shaders/glints/broken.glsl:2")
    assert not (tmp_path / "b.png").exists()


def test_check_reports_the_broken_method_file(shaders):
    r = glintview("check", "--shaders", shaders, "--no-glslang", timeout=300)
    assert r.returncode == 1, r.stdout + r.stderr
    assert "FAILED  shaders/glints/broken.glsl" in r.stdout and "broken.glsl:2" in r.stdout, r.stdout
    assert "programs compile" in r.stdout  # the other methods were checked


# ---------------------------------------------------------------- item 6: consistent options

def test_method_errors_blame_the_method_option(tmp_path):
    _bad(glintview("render", "probe", "--method", "nope", "-o", tmp_path / "a.png"), "--method nope", "zk16")
    assert "--set" not in glintview("render", "probe", "--method", "smoth", "-o", tmp_path / "a.png").stderr
    _bad(glintview("stats", "--method", "smoth"), "--method smoth", "did you mean smooth?")


def test_stats_takes_a_method():
    r = glintview("stats", "--method", "smooth", "--size", "16", "--repeats", "1", "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["method"] == "smooth" and all(abs(p["bias"]) < 1e-3 for p in doc["points"])


def test_bench_method_list_gives_back_the_scenes():
    from glintview.commands.bench import split_scenes

    methods = catalog(paths.shaders_root()).method_names
    assert split_scenes(["zk16", "snow"], methods) == (["zk16"], ["snow"])
    assert split_scenes(["zk16", "naive", "car", "x.toml"], methods) == (["zk16", "naive"], ["car", "x.toml"])
    assert split_scenes(["snow"], methods) == (None, ["snow"])
    assert split_scenes(["grazing", "snow"], ()) == (["grazing"], ["snow"])
    assert split_scenes(["nope"], methods) == (["nope"], [])
    assert split_scenes(None, methods) == (None, [])


def test_bench_method_then_scene_plans_that_scene(monkeypatch, capsys):
    from glintview import bench
    from glintview.cli import main
    from glintview.commands import bench as bench_cmd

    planned = {}

    def plan(catalog, scenes, methods, cameras, overrides, max_anisotropy):
        planned.update(scenes=list(scenes), methods=list(methods), cameras=cameras)
        raise BadInput("stop here: planned")

    monkeypatch.setattr(bench, "plan", plan)
    assert main(["bench", "--method", "zk16", "snow", "--camera", "grazing", "car"]) == 2
    assert planned == {"scenes": ["snow", "car"], "methods": ["zk16"], "cameras": ["grazing"]}
    monkeypatch.setattr(bench_cmd, "open_session", lambda *a, **k: pytest.fail("bad input must stop before GL"))
    assert main(["bench", "--method", "zk16", "snw"]) == 2
    assert "did you mean the scene snow?" in capsys.readouterr().err


def test_scene_name_typo_gets_a_suggestion(tmp_path):
    _bad(glintview("render", "snw", "-o", tmp_path / "a.png"), "snw: no such scene", "did you mean snow?")


def test_set_camera_key_hints_the_camera_option():
    reg = catalog(paths.shaders_root()).registry
    with pytest.raises(BadInput, match="--camera NAME"):
        reg.parse_assignment("camera.default=grazing")
    with pytest.raises(BadInput, match="scene file"):
        reg.parse_assignment("geometry.generator=plane")


def test_a_switch_of_another_method_warns_that_it_has_no_effect(tmp_path):
    cat = catalog(paths.shaders_root())
    with pytest.warns(Notice, match=r"material\.zk16\.swizzle: has no effect while the method is smooth"):
        cat.warn_inert(["material.zk16.swizzle", "material.density"], ["smooth"])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        cat.warn_inert(["material.zk16.swizzle"], ["zk16", "smooth"])  # zk16 runs: no notice
    r = glintview("render", "probe", "--size", "16x16", "--method", "smooth", "--set", "material.zk16.swizzle=false",
                  "-o", tmp_path / "a.png")
    assert r.returncode == 0, r.stderr
    assert r.stderr.count("glintview: warning: --set material.zk16.swizzle: has no effect") == 1, r.stderr


@pytest.mark.parametrize("line, needle", [
    ('// @param x vec2 1 "doc"', "unknown kind 'vec2'; expected one of float, int, bool, choice"),
    ('// @param x bool maybe "doc"', "is not a bool"),
])
def test_bad_param_kinds_say_what_is_valid(tmp_path, line, needle):
    from glintview import methods

    f = tmp_path / "m.glsl"
    f.write_text("// @method m\n" + line + "\n")
    with pytest.raises(BadInput) as e:
        methods.parse_method(f)
    assert f"{f}:2" in str(e.value) and needle in str(e.value)


def test_a_viewer_script_with_an_unknown_key_exits_2_before_a_window(tmp_path, capsys):
    from glintview.cli import main

    script = tmp_path / "s.json"
    script.write_text(json.dumps([{"do": "wait_frames", "n": 1}, {"do": "set", "key": "material.densty", "value": 1}]))
    assert main(["view", "fullscreen", "--script", str(script)]) == 2
    err = capsys.readouterr().err
    where = f"{script}: action 2 (set)"
    assert err.count(where) == 1 and "material.densty: unknown key; did you mean material.density?" in err, err


def test_a_bad_script_action_at_run_time_is_bad_input_said_once():
    from types import SimpleNamespace

    from glintview.viewer import script as script_mod
    from glintview.viewer.model import ViewerModel

    cat = catalog(paths.shaders_root())
    scene = __import__("glintview.scene", fromlist=["load"]).load(paths.scenes_root() / "fullscreen.toml", cat.registry)
    viewer = SimpleNamespace(registry=cat.registry, model=ViewerModel(scene, cat.registry))
    actions = script_mod.parse([{"do": "set", "key": "material.density", "value": -5}], "s.json")
    runner = script_mod.Runner(actions, viewer, "s.json")
    with pytest.raises(BadInput) as e:
        runner.step(0)
    assert str(e.value).count("s.json: action 1 (set)") == 1 and "material.density" in str(e.value), str(e.value)


# ---------------------------------------------------------------- item 7: messages

def test_start_headless_does_not_claim_there_is_no_display():
    from glintview.commands.start import viewer_hint

    assert "no display" not in viewer_hint(headless=True, display=True, has_viewer=True)
    assert "--headless" in viewer_hint(headless=True, display=True, has_viewer=True)
    assert "no display here" in viewer_hint(headless=False, display=False, has_viewer=True)


def test_start_headless_says_headless_as_asked(tmp_path):
    env = {**os.environ, "DISPLAY": ":99"}
    r = subprocess.run([sys.executable, "-m", "glintview", "start", "fullscreen", "--headless", "-o",
                        str(tmp_path / "s.png")], capture_output=True, text=True, cwd=REPO, env=env, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "headless as asked" in r.stdout and "no display here" not in r.stdout, r.stdout
