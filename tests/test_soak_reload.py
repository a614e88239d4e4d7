"""The hot-reload soak (issue 14) at its make-test size: about 50 saves in one viewer process under Xvfb.

Valid and broken saves of a method file and of an included file in turn, a file deleted and restored
and an include cycle made and removed (twice); each save one rebuild with the save's outcome, each
failure named with file:line, the live GL objects the same after the last save as after the first
report. ``make soak`` makes 1000 saves (glintview/soak/reload.py, docs/reliability.md).
"""

import shutil

from glintview.soak import reload

from conftest import UNDER_XVFB

pytestmark = UNDER_XVFB


def test_fifty_saves_valid_and_broken(tmp_path):
    r = reload.run(50, folder=tmp_path, special_every=3)
    assert r.rc == 0, r.stderr
    assert r.saves >= 50 and r.events == r.saves
    assert r.mismatched == [] and r.unlocated == []
    assert len(r.resources) >= 2
    assert r.resources[0][2] == r.resources[-1][2], f"live GL objects changed: {r.resources}"
    assert r.ok
    assert len(r.details) == len(r.resources) and all("python" in d for d in r.details)
    assert r.rss_growth_warm is not None


def test_the_plan_alternates_and_includes_the_specials(tmp_path):
    from conftest import REPO

    shutil.copytree(REPO / "shaders", tmp_path / "shaders")
    actions, made = reload.plan(100, tmp_path / "shaders", special_every=3)
    whats = [s.what for s in made]
    assert "include cycle" in whats and "include restored after a delete" in whats
    assert any(a["do"] == "delete" for a in actions)
    assert sum(not s.valid for s in made) >= 40 and sum(s.valid for s in made) >= 50
    assert {s.file for s in made} >= {reload.SHADER, reload.INCLUDE}
