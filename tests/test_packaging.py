"""A built wheel carries the shader and scene trees, and finds them without a checkout."""

import subprocess
import sys
import zipfile

import pytest

from cliutil import REPO


@pytest.mark.slow
def test_wheel_contains_shaders_and_scenes(tmp_path):
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                        "-w", str(tmp_path), str(REPO)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    wheel = next(tmp_path.glob("glintview-*.whl"))
    names = set(zipfile.ZipFile(wheel).namelist())
    for rel in ("shaders/shade.frag", "shaders/glints/zk16.glsl", "shaders/lib/binomial.glsl", "scenes/probe.toml"):
        assert f"glintview/_data/{rel}" in names, rel
    assert "glintview/_data/shaders/README.md" in names
    # installed from the wheel (no checkout beside it), paths resolve to the package data
    target = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(target)
    code = "from glintview import paths; print(paths.shaders_root()); print(paths.scenes_root())"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path,
                         env={"PYTHONPATH": str(target), "PATH": "/usr/bin:/bin"}, timeout=60)
    assert out.returncode == 0, out.stderr
    shaders, scenes = out.stdout.split()
    assert shaders == str(target / "glintview" / "_data" / "shaders")
    assert scenes == str(target / "glintview" / "_data" / "scenes")
