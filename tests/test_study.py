"""The acceptance figures of the study (issue 6) for zk16 at its defaults, through the real renderer.

All on the shared GL session (tests/conftest.py), on scenes/probe.toml with
density randomisation off (the exact model assumes a fixed density), at
128x128. Each tolerance is derived from the sampling error of its figure,
in the comment next to it. The renders are deterministic (fixed hashes), so
a test that passes passes every time; the derivations say why a correct
method passes with high probability under any change of seeds.
"""

import json
import math

import numpy as np
import pytest

from glintview import stability as st
from glintview import study
from glintview.probe import view_image

SIZE = 128


@pytest.fixture(scope="module")
def probe(session):
    return session.load_scene("probe", overrides={"material.density_randomization": 0.0})


def _zk16(probe, **switches):
    return probe.with_values({"material.method": "zk16", **{f"material.zk16.{k}": v for k, v in switches.items()}})


def test_bias_below_two_percent_everywhere_in_the_sweep(session, probe):
    # The study's full accuracy sweep (probe.default_sweep: 8 octaves of footprint area in quarter
    # octaves, tilts 30 to 86.4, uv offsets to 1e5, alpha_l / alpha_g 0.05 to 0.9; plus N P_g = 0.01
    # and 1e4). Every point renders enough independent images for a standard error of the mean of
    # 0.4% (probe.repeats_for; the SE itself measured by batch means, ruler.block_standard_error),
    # at most 256 images: at N P_g = 0.01 (sigma 10) 256 x 128^2 pixels give SE 10 / 2048 = 0.5%.
    # The bound 2% is then 5 SE (4 SE at the sparsest point): an unbiased method exceeds it at one
    # point with probability 6e-7 (6e-5), at any of the 46 with under 1e-4. We also require every
    # measured SE to be at most 0.55%, or the 2% bound would not be a test, and a finite image.
    scene = _zk16(probe)
    rows = [study.measure_probe(session, scene.with_values(c), SIZE, 0.004, axis, c)
            for axis, c in study.accuracy_sweep(scene.values, SIZE)]
    assert len(rows) >= 40
    assert {r["axis"] for r in rows} >= {"extent", "tilt", "offset", "roughness", "count"}
    assert min(r["expected"] for r in rows) <= 0.011 and max(r["expected"] for r in rows) >= 9e3
    for r in rows:
        assert r["finite"], r["changes"]
        assert r["bias_se"] <= 0.0055, (r["changes"], r["bias_se"])
        assert abs(r["bias"]) < 0.02, (r["changes"], r["bias"], r["bias_se"])


def test_continuous_lod_is_the_renderers_level(session, probe):
    # the x axis of the transition curve: log2(extent / W) is what the shader uses as its level
    for e in (0.5, 0.77, 1.3):
        scene = _zk16(probe).with_values({"probe.extent": e})
        level = view_image(session, scene, "level", 64)
        assert float(np.median(level)) == pytest.approx(st.continuous_lod(scene.values, 64), abs=1e-4)


def _dip(session, scene):
    # one octave, lod -8 to -7 at 128 px, in eighths: the mid-transition t = 1/2 is a sample point
    curve = st.transition_curve(session, scene, SIZE, st.transition_extents(0.5 * 2 ** 0.5, 1.0, 8))
    return st.transition_dip([p.lod for p in curve], [p.contrast for p in curve], [p.contrast_se for p in curve])


def test_swizzle_makes_the_level_transition_dip_smaller(session, probe):
    # Deepest contrast ratio over the octave, with and without the coherent swizzle (linear blend,
    # the default). Sampling error of one contrast ratio: block jackknife, about 0.004 at N P_g = 3.6
    # (65,536 pixels; see glintview.stability.contrast_with_se). The minimum of 9 noisy points is also
    # biased low by up to about 1.5 SE. Margin required: 4 SE of the difference plus 1.5 SE of
    # min-bias on each side, about 0.03; measured difference about 0.12 (0.83 against 0.71).
    with_swizzle = _dip(session, _zk16(probe))
    without = _dip(session, _zk16(probe, swizzle=False))
    margin = 4 * math.hypot(with_swizzle.se, without.se) + 1.5 * (with_swizzle.se + without.se)
    assert with_swizzle.deepest > without.deepest + margin, (with_swizzle, without)
    # known answer: two independent levels blended 50/50 keep sqrt(1/2) of the contrast; 0.04 is
    # 10 SE, leaving room for the levels' unequal cell coverage
    assert without.deepest == pytest.approx(math.sqrt(0.5), abs=0.04)
    assert abs(without.at_lod - (-7.5)) <= 0.125


def test_half_vector_offset_spreads_glint_events(session, probe):
    # Light raised in 48 steps of 0.5 degrees (docs/accuracy.md section 4). With the per-cell offset, events
    # per step are a sum over about 2,000 changing pixels; pixels sharing a cell change together (a
    # footprint spans about 4 cells, so about 500 independent units): relative sd 4.5%, and the largest
    # of 48 steps lies about 2.3 sd above the mean: burstiness about 1.1 (measured 1.08). Without the
    # offset, every pixel crosses a half-vector cell boundary at the same step: the 12 degrees of half
    # vector cross about 4 cell boundaries, the step at one of them carries most of the image against a
    # mean of 2,000 per step: burstiness about 7. "Several times": 3x leaves a factor 2 on both.
    on = st.measure_burstiness(session, _zk16(probe), SIZE)
    off = st.measure_burstiness(session, _zk16(probe, hv_jitter=False), SIZE)
    assert on.mean_events > 0.02 * on.pixels  # glints do change along the sweep: burstiness means something
    assert on.burstiness < 1.5
    assert off.burstiness > 3 * on.burstiness, (on.burstiness, off.burstiness)


def test_naive_flickers_several_times_more_than_zk16(session, probe):
    # Flicker ratio at the probe (tilt 0, 9 frames, footprints moving 1/8 pixel): block jackknife SE
    # about 0.005 for zk16 and 0.02 for naive at 128x128. The naive method reseeds every pixel every
    # frame: ratio 1/delta = 4.27 (known answer; 5% is over 10 SE). zk16 keeps its cells (measured
    # 0.47). "Several times": 3x, against a measured factor of 9, far beyond the errors.
    delta = st.overlap_delta(st.D_STEP, 0.0)
    z = st.measure_flicker(session, _zk16(probe), SIZE)
    n = st.measure_flicker(session, probe.with_values({"material.method": "naive"}), SIZE)
    assert n.ratio == pytest.approx(1.0 / delta, rel=0.05)
    assert n.ratio > 3 * z.ratio, (n.ratio, z.ratio)


def test_quick_study_writes_charts_json_and_report(session, tmp_path):
    data = study.run_study(session, tmp_path, study.QUICK, "glintview study --quick (test)", only=["zk16"],
                           show_progress=False)
    assert [p["key"] for p in data["points"]] == ["zk16", "smooth"]
    for name in study.CHARTS:
        assert (tmp_path / name).stat().st_size > 10_000, name
    saved = json.loads((tmp_path / "study.json").read_text())
    assert saved["command"] == "glintview study --quick (test)" and saved["renderer"]
    smooth = saved["points"][1]
    assert smooth["cost"]["tilt0"]["ratio"] == 1.0 and smooth["accuracy"]["summary"]["accuracy_error"] == "inf"
    assert saved["points"][0]["cost"]["tilt0"]["ratio"] > 1.0
    report = (tmp_path / "report.md").read_text()
    assert "glintview study --quick (test)" in report and "chart3_level_transitions.png" in report
    # the charts and report can be re-made from the JSON alone, and come out the same
    (tmp_path / "report.md").unlink()
    study.replot(tmp_path)
    assert (tmp_path / "report.md").read_text() == report


def test_study_points_cover_the_issue(session):
    keys = {p.key for p in study.study_points(session.catalog)}
    assert {"zk16", "zk16-aniso1", "zk16-aniso2", "zk16-aniso4", "zk16-aniso8", "zk16-hv0.5", "zk16-hv2",
            "zk16-noswizzle", "zk16-nohvoffset", "zk16-density", "zk16-weight", "zk16-split",
            "zk16-split-noswizzle", "naive", "smooth"} <= keys
    # every method file is a point of its own, so peer methods join by being added
    assert set(session.catalog.methods) <= keys


def test_study_command_rejects_bad_input(tmp_path):
    # in a subprocess (its own context), as a user would run it; bad input exits 2 before measuring
    from cliutil import glintview

    afile = tmp_path / "x.txt"
    afile.write_text("not a folder")
    r = glintview("study", "-o", afile, "--quick")
    assert r.returncode == 2 and "not a folder" in r.stderr and "Traceback" not in r.stderr
    r = glintview("study", "-o", afile / "deeper")  # a folder under a file cannot be made
    assert r.returncode == 2 and "is not a folder" in r.stderr and "Traceback" not in r.stderr
    r = glintview("study", "-o", tmp_path / "out", "--quick", "--only", "nosuchpoint")
    assert r.returncode == 2 and "nosuchpoint" in r.stderr and "zk16-split" in r.stderr
    r = glintview("study", "-o", tmp_path, "--replot")
    assert r.returncode == 2 and "study.json" in r.stderr


def test_fpp_in_the_study_meets_its_acceptance_figures(session, tmp_path):
    # The study's own figures for fpp (a quick study: 64 px images, a 1% SE of the bias per point).
    # Each accuracy row within 4.5 of its own standard errors (bias: batch means; contrast: block
    # jackknife) and the issue's absolute bounds; flicker within 0.85..1.15 (its jackknife SE at 64 px
    # and 5 frames is about 0.02); burstiness at most 1.5; neighbour correlation and the level-bias
    # changes within 5 SE (over ~15 rows and 3 lags).
    data = study.run_study(session, tmp_path, study.QUICK, "glintview study --quick --only fpp (test)", only=["fpp"],
                           show_progress=False)
    p = next(q for q in data["points"] if q["key"] == "fpp")
    for r in p["accuracy"]["sweep"]:
        assert r["finite"] and abs(r["bias"]) < max(4.5 * r["bias_se"], 0.01), (r["changes"], r["bias"], r["bias_se"])
        if math.isfinite(r["contrast"]):
            assert abs(r["contrast"] - 1) < max(0.05, 4.5 * r["contrast_se"]), (r["changes"], r["contrast"])
        assert abs(r["zero_fraction_error"]) < 0.01, (r["changes"], r["zero_fraction_error"])
    s = p["accuracy"]["summary"]
    assert s["max_correlation_over_se"] < 5.0, s
    for f in p["flicker"]["configs"]:
        assert 0.85 < f["ratio"] < 1.15, f
    # burstiness: the issue's 1.5 holds at 128 px (tests/test_fpp.py: 1.18); a 64 px image has a quarter of
    # the events per step (~540) in clusters of about a cell's pixels, and its largest step of 48 measured
    # 1.39 (cell_count 4) to 1.56 (64): the bound here is the 64 px noise's, 1.8
    assert p["burstiness"]["burstiness"] < 1.8 and p["burstiness"]["mean_event_fraction"] > 0.05
    for t in p["transition"]["curve"]:
        assert abs(t["contrast"] - 1) < max(0.05, 4.5 * t["contrast_se"]), t
    li = p["level_invariance"]
    assert li["contrast_change_over_se"] < 5.0 and li["correlation_change_over_se"] < 5.0, li
    assert "fpp" in (tmp_path / "report.md").read_text()
