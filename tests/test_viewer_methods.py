"""The running viewer discovers method files on the shader reload path (issue 10, item 5): a file
dropped in is listed with its switches, an edited ``// @param`` line changes its control, a
malformed one is a problem with file:line while the other methods keep working."""

import shutil

import pytest

from cliutil import REPO
from glintview import paths
from glintview.glsl.library import ShaderLibrary
from glintview.registry import catalog, keeping
from glintview.scene import load
from glintview.viewer.model import ViewerModel
from glintview.viewer.reload import Reloader

MINE = ('// @method A prototype: the smooth BRDF, scaled\n'
        '// @param gain float 1.0 range=0:4 "scale of the lobe"\n'
        '#include "lib/glint_api.glsl"\n#include "lib/beckmann.glsl"\nuniform float p_gain;\n'
        'GlintResult glint_ndf(GlintInput g) { return glint_result(p_gain * beckmann_D(g.wm, uRoughness)); }\n')


@pytest.fixture
def tree(tmp_path):
    root = tmp_path / "shaders"
    shutil.copytree(REPO / "shaders", root)
    return root


def test_new_edited_and_broken_method_files_reach_the_viewer(ctx, tree):
    library = ShaderLibrary(ctx, tree)
    got = []
    reloader = Reloader(library, interval=0.0, catalog=catalog(tree), on_catalog=got.append)
    try:
        assert reloader.poll() is False and got == []  # nothing changed
        (tree / "glints" / "mine.glsl").write_text(MINE)
        assert reloader.poll() is True
        assert "mine" in got[-1].methods and got[-1].registry["material.mine.gain"].hi == 4.0
        assert reloader.problems() == []
        # an edited declaration: a new range for the control
        (tree / "glints" / "mine.glsl").write_text(MINE.replace("range=0:4", "range=0:8"))
        assert reloader.poll() is True and got[-1].registry["material.mine.gain"].hi == 8.0
        # a malformed declaration: reported with file:line, the method left out, the others kept
        with pytest.warns(UserWarning, match="mine.glsl:2"):
            (tree / "glints" / "mine.glsl").write_text(MINE.replace("float 1.0", "flaot 1.0"))
            reloader.poll()
        (problem,) = reloader.problems()
        assert problem.first_location == "shaders/glints/mine.glsl:2" and "unknown kind 'flaot'" in problem.message
        assert "mine" not in got[-1].methods and "zk16" in got[-1].methods
        assert reloader.events[-1].program.startswith("glints/") and reloader.events[-1].error
        # fixed: the problem goes away
        (tree / "glints" / "mine.glsl").write_text(MINE)
        assert reloader.poll() is True and reloader.problems() == [] and "mine" in got[-1].methods
    finally:
        library.release()


def test_the_model_adopts_a_new_catalog(tree):
    old = catalog(tree)
    scene = load(paths.scenes_root() / "fullscreen.toml", old.registry)
    model = ViewerModel(scene, old.registry)
    model.set("material.density", 3e7)
    (tree / "glints" / "mine.glsl").write_text(MINE)
    new = catalog(tree)
    rev = model.revision
    assert model.adopt(new.registry) == []
    assert model.revision > rev and model.get("material.mine.gain") == 1.0  # a new switch: its default
    assert model.get("material.density") == 3e7  # the edit survives
    model.set("material.method", "mine")  # the new method can be picked
    model.set("material.mine.gain", 2.5)
    # the method in use breaks: its last good declaration keeps serving (as a broken shader edit does)
    (tree / "glints" / "mine.glsl").write_text(MINE.replace("float 1.0", "flaot 1.0"))
    with pytest.warns(UserWarning):
        broken = catalog(tree)
    kept = keeping(broken, new, {"mine"})
    assert "mine" in kept.methods and "mine" in kept.broken
    assert model.adopt(kept.registry) == [] and model.get("material.mine.gain") == 2.5
    # the file is removed: that side falls back to the default method, and says which was lost
    (tree / "glints" / "mine.glsl").unlink()
    after = catalog(tree)
    assert model.adopt(after.registry) == ["mine"]
    assert model.get("material.method") == after.registry["material.method"].default
    assert "material.mine.gain" not in model.values[0]
