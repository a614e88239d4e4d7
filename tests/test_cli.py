"""The command line: outputs, exit statuses, and messages without tracebacks."""

import shutil

import numpy as np
from PIL import Image

from cliutil import REPO, glintview


def test_help_lists_the_commands():
    r = glintview("--help")
    assert r.returncode == 0
    for command in ("render", "check", "stats"):
        assert command in r.stdout


def test_render_writes_png_and_npy_of_the_requested_size(tmp_path):
    png, npy = tmp_path / "x.png", tmp_path / "x.npy"
    r = glintview("render", "scenes/probe.toml", "--set", "material.method=zk16", "--size", "96x64", "-o", png)
    assert r.returncode == 0, r.stderr
    img = np.asarray(Image.open(png))
    assert img.shape == (64, 96, 3) and img.max() > 0
    r = glintview("render", "probe", "--size", "48x32", "--view", "ndf-ratio", "-o", npy)
    assert r.returncode == 0, r.stderr
    x = np.load(npy)
    assert x.shape == (32, 48) and x.dtype == np.float32 and abs(float(x.mean()) - 1) < 0.2
    r = glintview("render", "probe", "--size", "48x32", "-o", tmp_path / "rgb.npy")
    assert np.load(tmp_path / "rgb.npy").shape == (32, 48, 3)


def _bad(r, *needles):
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert "Traceback" not in r.stderr
    assert r.stderr.startswith("glintview: error:") or "usage:" in r.stderr
    for n in needles:
        assert n in r.stderr, (n, r.stderr)


def test_bad_input_exits_2_and_names_the_problem(tmp_path):
    _bad(glintview("render", "probe", "--set", "material.density=-3", "-o", tmp_path / "a.png"), "material.density")
    _bad(glintview("render", "probe", "--set", "material.densty=3", "-o", tmp_path / "a.png"), "material.densty", "unknown key")
    _bad(glintview("render", "probe", "--set", "material.method=nope", "-o", tmp_path / "a.png"), "material.method", "zk16")
    _bad(glintview("render", "probe", "--size", "12", "-o", tmp_path / "a.png"), "--size")
    _bad(glintview("render", "probe", "-o", tmp_path / "a.jpg"), "a.jpg", ".png")
    _bad(glintview("render", "nosuchscene", "-o", tmp_path / "a.png"), "nosuchscene")
    _bad(glintview("render", "fullscreen", "--camera", "top", "-o", tmp_path / "a.png"), "top", "isotropic")
    _bad(glintview("render", "probe", "-o", tmp_path / "missing" / "a.png"), "does not exist")
    _bad(glintview("render", "probe", "--set", "material.micro_roughness=0.5", "-o", tmp_path / "a.png"),
         "alpha_l must stay below alpha_g")
    _bad(glintview("nosuchcommand"))


def test_existing_output_survives_a_failed_render(tmp_path):
    out = tmp_path / "keep.png"
    out.write_bytes(b"precious")
    r = glintview("render", "probe", "--set", "material.density=0", "-o", out)
    assert r.returncode == 2
    assert out.read_bytes() == b"precious"


def test_check_passes_on_the_repository():
    r = glintview("check")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "FAILED" not in r.stdout


def test_check_fails_with_file_and_line_on_a_broken_copy(tmp_path):
    shaders = tmp_path / "shaders"
    shutil.copytree(REPO / "shaders", shaders)
    lib = shaders / "lib" / "binomial.glsl"
    lines = lib.read_text().splitlines()
    target = next(i for i, line in enumerate(lines) if "float q = p / (1.0 - p);" in line)
    lines[target] = "    float q = p / (1.0 - p) +;  // broken on purpose"
    lib.write_text("\n".join(lines) + "\n")
    r = glintview("check", "--shaders", shaders)
    assert r.returncode == 1
    assert f"shaders/lib/binomial.glsl:{target + 1}:" in r.stdout, r.stdout
    assert "Traceback" not in r.stdout + r.stderr


def test_instruction_counts_find_the_per_cell_loop():
    import pytest

    from glintview import instructions

    if not instructions.available():
        pytest.skip("glslang-tools / spirv-tools not installed")
    r = glintview("instructions", "--method", "zk16", "--method", "smooth")
    assert r.returncode == 0, r.stderr
    rows = {line.split()[0]: line.split()[1:] for line in r.stdout.splitlines()[1:3]}
    zk16_total, zk16_cell = int(rows["zk16"][0]), int(rows["zk16"][1])
    assert 0 < zk16_cell < zk16_total and int(rows["smooth"][1]) == 0
