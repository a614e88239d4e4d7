"""The parameter fuzz (issue 14) at its make-test size: 300 random sets over every parameter of every method.

``make soak`` runs 10,000 (glintview/soak/fuzz.py, docs/reliability.md).
"""

import json
import shutil

import numpy as np

from glintview.soak import fuzz

SETS, SEED, SIZE = 300, 14, (16, 16)


def test_fuzz_300_sets_find_no_bad_pixel(session, tmp_path):
    out = tmp_path / "failures.jsonl"
    f = fuzz.run(session, SETS, SEED, SIZE, out)
    s = f.summary
    assert s.sets == SETS
    assert s.failed == 0, "fuzz failures (replay: python -m glintview.soak.fuzz --replay FILE):\n" + "\n".join(
        json.dumps(x) for x in f.failures[:5])
    assert out.read_text() == ""
    # the sets cover what the issue asks: every method, every view, probe and mesh scenes, both lights,
    # lights below the horizon, and a good share of values at or next to an endpoint
    assert set(s.by_method) == set(session.catalog.method_names)
    assert set(s.by_view) == set(session.registry["render.view"].choices)
    assert "probe" in s.by_scene and len(s.by_scene) >= 4
    assert {k.split()[0] for k in s.by_light} == {"directional", "point"}
    assert any("below" in k for k in s.by_light) and sum(v[0] for k, v in s.by_light.items() if "below" in k) > 50
    assert 0.2 < s.at_endpoint / s.values_drawn < 0.45
    assert s.params == len(list(session.registry))


def test_draws_stay_in_range_and_below_alpha_g(session):
    rng = np.random.default_rng(3)
    reg = session.registry
    cams = {"probe": [None]}
    for i in range(200):
        case = fuzz.draw_case(rng, i, reg, session.catalog.method_names, cams, SIZE)
        assert set(case.values) == {p.key for p in reg}  # every declared parameter
        for key, v in case.values.items():
            reg[key].parse(v, "fuzz")  # in range and of the declared type
        g, l = case.values["material.roughness"], case.values["material.micro_roughness"]
        assert all(b < a for a, b in zip(g, l))


TRAP = """// @method A planted bug: NaN/Inf at one end of its switch, negative at the other
// @param trap float 0.5 range=0:1 "where the bug is"
#include "lib/glint_api.glsl"
#include "lib/material.glsl"
#include "lib/beckmann.glsl"
uniform float p_trap;

GlintResult glint_ndf(GlintInput g) {
    float d = beckmann_D(g.wm, uRoughness);
    if (p_trap >= 1.0) d = log(p_trap - 1.0);  // -Inf
    if (p_trap <= 0.0) d = -1.0;
    return GlintResult(d, d, d, d, d, d);
}
"""


def test_fuzz_catches_a_planted_bug_and_replays_it(gl_session, tmp_path):
    from glintview.session import Session

    from conftest import REPO

    root = tmp_path / "shaders"
    shutil.copytree(REPO / "shaders", root)
    (root / "glints" / "trap.glsl").write_text(TRAP)
    out = tmp_path / "failures.jsonl"
    s = Session(ctx=gl_session, shaders_root=root)
    try:
        f = fuzz.run(s, 40, 5, SIZE, out, methods=["trap"])
        lines = [json.loads(x) for x in out.read_text().splitlines()]
        assert f.summary.failed == len(lines) > 0
        for rec in lines:
            assert rec["values"]["material.trap.trap"] in (0.0, 1.0), (rec["values"]["render.view"], rec["problems"])
            assert rec["problems"]
        traps = [r for r in lines if r["values"]["material.trap.trap"] == 1.0]
        assert traps and all("non-finite" in " ".join(r["problems"]) for r in traps)
        again = fuzz.replay(s, out)
        assert len(again) == len(lines) and all(problems for _, problems in again)
    finally:
        s.close()
