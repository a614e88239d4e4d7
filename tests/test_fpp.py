"""fpp, the fixed point process, on the probe against the exact model (docs/accuracy.md), through the renderer.

The acceptance figures of the method: every figure of accuracy and
stability, at every point of ``glintview stats``' sweep and at the level
transitions, tilts, offsets and level biases where glint methods fail.
Density randomisation is off unless a test says otherwise (the exact
figures assume a fixed density).

Tolerances, from the sampling errors (written next to each):

* bias: the batch-means SE of the mean (glintview.ruler, ~0.002 here); 4.5
  SE per point (a correct method fails one point with probability 7e-6,
  one of the ~50 sweep points with 3.4e-4) and below 1%.
* contrast: 0.95 to 1.05. The SE of a std ratio over these 16k to 1M pixels
  is below 0.01 (tests/test_zk16.py: at most 0.02 with the pixels'
  correlation), so the bounds have 5 SE of room; the method's own excess
  (crossed cells' boundary strata, up to +3.6% at P_g = 0.57) is inside.
* zero-fraction error: within 0.01 (its SE, sqrt(p (1 - p) / pixels), is
  below 0.004 at 16k pixels).
* neighbour correlation (u, v, diagonal): each within 4.5 of its SE under
  independence, 1 / sqrt(pairs) (150 comparisons: family-wise 1e-3). zk16
  shows +0.3 to +0.4 here, 40 to 100 SE.
"""

import math

import numpy as np
import pytest

from conftest import save_failure_image
from extremes import assert_finite_everywhere, extreme_configs
from glintview import ruler, stability
from glintview.autoswitch import resolve
from glintview.probe import default_sweep, measure_point, ndf_ratio, repeat_shift, view_image

SIZE = 128


@pytest.fixture(scope="module")
def probe(session):
    return session.load_scene("probe", overrides={"material.density_randomization": 0.0, "material.method": "fpp"})


def _name(changes):
    return "fpp-" + "-".join(f"{k.split('.')[-1]}{v}" for k, v in changes.items()).replace(" ", "") if changes else "fpp-base"


def _check(session, probe, changes, problems, contrast=(0.95, 1.05)):
    pt = measure_point(session, probe, changes, SIZE)
    f, m = pt.figures, pt.model
    bad = []
    if not f.finite:
        bad.append("non-finite pixels")
    if not (abs(f.bias) < 4.5 * f.bias_se and abs(f.bias) < 0.01):
        bad.append(f"bias {f.bias:+.4f} (se {f.bias_se:.4f})")
    if not contrast[0] < f.contrast < contrast[1]:
        bad.append(f"contrast {f.contrast:.3f}")
    if not abs(f.zero_fraction_error) < 0.01:
        bad.append(f"zero-fraction error {f.zero_fraction_error:+.4f}")
    for lag, c in (("u", f.correlation_u), ("v", f.correlation_v), ("diagonal", f.correlation_diagonal)):
        if not abs(c) < 4.5 * f.correlation_se:
            bad.append(f"correlation {lag} {c:+.3f} (se {f.correlation_se:.3f})")
    if bad:
        path = save_failure_image(_name(changes), ndf_ratio(session, probe.with_values(dict(changes)), SIZE))
        problems.append(f"{changes} (N P_g {m.expected:.3g}): {', '.join(bad)}; image {path}")
    return pt


def test_every_point_of_the_stats_sweep(session, probe):
    problems = []
    for changes in default_sweep(probe.values):
        _check(session, probe, changes, problems)
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("changes", [
    {"probe.tilt": 85.0, "light.elevation": 15.0, "light.azimuth": -90.0},  # anisotropy 11.5
    {"probe.tilt": 70.0, "light.elevation": 30.0, "light.azimuth": -90.0, "probe.uv_offset": 1e7},
    {"probe.extent": 1.7, "probe.uv_offset": 1e7},
    {"material.density": 3e4, "probe.extent": 2.0},  # sparse: most pixels black
    {"material.density": 3e8},  # dense: N P_g = 360
    {"material.density": 8.33e9},  # far: N P_g = 1e4, coarser cells with shares
], ids=["tilt85", "tilt70-offset1e7", "offset1e7", "sparse", "dense", "far"])
def test_where_glint_methods_fail(session, probe, changes):
    problems = []
    _check(session, probe, changes, problems)
    assert not problems, "\n".join(problems)


def test_level_transitions_keep_the_contrast(session, probe):
    # Chart 3's two octaves: the density follows the extent so that N P_g stays
    # 3.6 and only the level of detail moves, through two transitions
    # (t = fract(lod) sweeps 0 to 1 twice). A blend of two levels would dip to
    # ~0.71 mid-way; the split shares keep the exact variance at every t.
    curve = stability.transition_curve(session, probe, SIZE, stability.transition_extents(1.0, 2.0, 8))
    for p in curve:
        assert 0.95 < p.contrast < 1.05, (p.extent, p.contrast, p.contrast_se)
        assert abs(p.bias) < 4.5 * p.bias_se, (p.extent, p.bias, p.bias_se)


def _level(scene_values, size):
    """fpp's continuous level at the probe, as the shader forms it (grid units: uv / sigma)."""
    density = scene_values["material.density"]
    lam = math.ceil(0.5 * math.log2(density))
    sigma = 2.0 ** (lam - 0.5 * math.log2(density))
    return math.log2(scene_values["probe.extent"] / size / sigma)


@pytest.mark.parametrize("where", ["whole", "mid", "tilt60"])
def test_flicker_is_the_exact_models(session, probe, where):
    # docs/accuracy.md section 4: the probe slides by 1/8 pixel a frame. The
    # ratio's block-jackknife SE is about 0.005 at 128 px and two regions;
    # 0.9 to 1.1 is 20 SE (zk16: 0.45 to 0.66, the naive method 1 / delta = 4.3).
    v = probe.values
    lod0 = math.floor(_level(v, SIZE))
    changes = {"whole": {"probe.extent": v["probe.extent"] * 2.0 ** (lod0 + 1 - _level(v, SIZE))},
               "mid": {"probe.extent": v["probe.extent"] * 2.0 ** (lod0 + 1.5 - _level(v, SIZE))},
               "tilt60": {"probe.tilt": 60.0, "light.elevation": 40.0, "light.azimuth": -90.0}}[where]
    scene = probe.with_values(changes)
    if where != "tilt60":
        frac = _level(scene.values, SIZE) % 1.0
        assert abs(frac - (0.0 if where == "whole" else 0.5)) < 1e-6
    f = stability.measure_flicker(session, scene, SIZE, repeats=2)
    assert 0.9 < f.ratio < 1.1, (where, f.ratio, f.se)


def test_light_sweep_spreads_its_events(session, probe):
    # 48 steps of 0.5 degrees: with a fixed quantile per cell and a jittered
    # half-vector grid, events spread over the sweep (burstiness near 1 plus
    # counting noise: mean ~3,000 events per step, so a step's count has a
    # relative SE of ~2%, and the largest of 48 is within ~1.1 of the mean).
    # The bound 1.5 is the issue's; the events must be there (a method whose
    # glints never change has no burstiness worth the name).
    b = stability.measure_burstiness(session, probe, SIZE)
    assert b.burstiness < 1.5, b
    assert b.mean_event_fraction > 0.05, b


@pytest.mark.parametrize("extent", [1.7, 3.0])
def test_a_level_bias_moves_the_cost_not_the_figures(session, probe, extent):
    # The same footprint evaluated at levels -2 .. +2 from its own: each set of
    # figures passes the bounds, and the contrasts agree with the unbiased
    # one within 4 SE of their difference (block jackknife).
    def contrast(bias):
        scene = probe.with_values({"probe.extent": extent, "material.fpp.level_bias": bias})
        m = ruler.model(scene.values, SIZE)
        o = scene.values["probe.uv_offset"]
        images = [ndf_ratio(session, scene.with_values({"probe.uv_offset": o + repeat_shift(scene.values) * r}), SIZE)
                  for r in range(4)]
        return stability.contrast_with_se(images, m.sigma), ruler.measure(images, m)

    c0, f0 = contrast(0.0)
    problems = []
    for bias in (-2.0, -1.0, 1.0, 2.0):
        c, f = contrast(bias)
        assert abs(f.bias) < 4.5 * f.bias_se, (bias, f.bias, f.bias_se)
        assert abs(c.contrast - c0.contrast) < 4 * math.hypot(c.se, c0.se), (bias, c.contrast, c0.contrast, c.se)
        if not f.correlation_max < 4.5 * f.correlation_se:
            problems.append((bias, f.correlation_u, f.correlation_v, f.correlation_diagonal, f.correlation_se))
    assert not problems, problems


def _counts(session, scene, size):
    """Reflecting microdetails counted per pixel: K = X N P_g."""
    m = ruler.model(scene.values, size)
    return ndf_ratio(session, scene, size).astype(np.float64) * m.expected


@pytest.mark.parametrize("changes", [
    {"probe.extent": 0.25},  # footprints much smaller than the grid's cells
    {"probe.extent": 3.0},  # footprints of a few cells
    {"probe.extent": 1.3, "probe.tilt": 50.0, "light.elevation": 50.0, "light.azimuth": -90.0},
    {"probe.extent": 1.3, "material.fpp.level_bias": 0.5},  # between two grids: two levels with shares
], ids=["small", "large", "tilted", "two-levels"])
def test_one_fixed_set_of_microdetails(session, probe, changes):
    # A pixel of a 64 px image covers exactly four pixels of the 128 px image
    # (orthographic probe). Counting one fixed point process on the material's
    # grid, its count is the sum of theirs, exactly: the pixels of both sizes
    # count the same microdetails. A method whose microdetails depended on the
    # pixel (its level of detail, its footprint) would fail this everywhere; a
    # point on a pixel edge can fall either way, so a few pixels may differ.
    scene = probe.with_values(changes)
    fine = _counts(session, scene, 128)
    coarse = _counts(session, scene, 64)
    assert np.allclose(fine, np.round(fine), atol=0.01)  # whole microdetails (float32 X times N P_g)
    summed = fine.reshape(64, 2, 64, 2).sum(axis=(1, 3))
    differ = np.abs(summed - coarse) > 0.5
    assert differ.mean() < 2e-3, (differ.sum(), np.abs(summed - coarse).max())
    assert fine.sum() > 100  # and there was something to count


def test_converges_to_the_smooth_brdf(session, probe):
    # N P_g > 1e4 per pixel: far away the material is its smooth BRDF; at 1e5
    # the far footprints' crossed cells hold ~800 and place 64 (the header's
    # admitted error): a contrast of 2.4 (measured) on a relative noise of
    # 0.3%, i.e. 0.8%; the bound guards it from growing
    pt = measure_point(session, probe, {"material.density": 1e10}, size=SIZE, repeats=1)
    assert pt.model.expected > 1e4
    assert abs(pt.figures.bias) < 0.01
    pt = measure_point(session, probe, {"material.density": 8.33e10}, size=SIZE, repeats=1)
    assert abs(pt.figures.bias) < 0.01 and pt.figures.contrast < 3.0, pt.figures


def test_density_randomisation_keeps_the_mean(session, probe):
    # a log-normal factor of mean 1 per cell: the mean is the smooth BRDF's
    # (the spread is a mixture's: the batch-means SE of 64 images, ~0.004 here)
    pt = measure_point(session, probe, {"material.density_randomization": 1.2, "probe.extent": 4.0}, size=SIZE,
                       repeats=64)
    assert abs(pt.figures.bias) < 4.5 * pt.figures.bias_se and abs(pt.figures.bias) < 0.02, pt.figures


def test_stratified_places_keep_the_variance_where_many_reflect(session, probe):
    # alpha_l / alpha_g = 0.9: P_g = 0.57. Independent places give a crossed
    # cell's part w the variance w n P (1 - w P) instead of w n P (1 - P):
    # measured contrast 1.2 to 1.4 (the extent is off the octaves, so every
    # footprint crosses cells); the stratified layout (auto here) stays within
    # the bounds. The SE of each contrast is below 0.005 at these counts.
    changes = {"material.micro_roughness": (0.27, 0.27), "probe.extent": 0.7}
    assert resolve("fpp", "layout", "auto", probe.with_values(changes).values) == "stratified"
    stratified = measure_point(session, probe, changes, SIZE).figures
    uniform = measure_point(session, probe, {**changes, "material.fpp.layout": "uniform"}, SIZE).figures
    assert 0.95 < stratified.contrast < 1.07, stratified.contrast
    assert uniform.contrast > stratified.contrast + 0.1, (uniform.contrast, stratified.contrast)


def test_layout_auto_follows_the_material(probe):
    v = dict(probe.values)
    assert resolve("fpp", "layout", "auto", {**v, "material.micro_roughness": (0.05, 0.05)}) == "uniform"
    assert resolve("fpp", "layout", "auto", {**v, "material.micro_roughness": (0.1, 0.1)}) == "stratified"
    assert resolve("fpp", "layout", "uniform", v) == "uniform"  # an explicit choice stays
    assert resolve("zk16", "coverage", "count", v) == "count"  # other switches are not touched
    # the density field's code only where the density varies (a define: llvmpipe runs untaken branches)
    assert resolve("fpp", "density_field", "auto", {**v, "material.density_randomization": 0.0}) == "none"
    assert resolve("fpp", "density_field", "auto", {**v, "material.density_randomization": 0.5}) == "bilinear"


def test_no_nan_or_inf_in_any_view(session, probe):
    assert_finite_everywhere(session, probe, extreme_configs(2023, max_offset=1e7, extra=[
        {"probe.uv_offset": 1e7, "probe.extent": 1e-3},
        {"material.fpp.level_bias": -4.0, "probe.extent": 50.0},
        {"material.fpp.level_bias": 4.0, "material.fpp.cell_count": 256.0},
        {"material.fpp.cell_count": 1.0, "material.micro_roughness": 0.29},
    ]), "fpp")


@pytest.mark.parametrize("alpha_g,alpha_l", [((0.42, 0.105), (0.1, 0.1)), ((0.2, 0.3), (0.15, 0.05))])
def test_the_grid_stretch_is_alpha_mu_of_the_biscale_model(session, probe, alpha_g, alpha_l):
    # as tests/test_zk16.py: head-on, the `anisotropy` view (the footprint's major / minor in grid units)
    # is the stretch's max(alpha_mu) / min(alpha_mu), alpha_mu^2 = alpha_g^2 - alpha_l^2: a known answer
    # (float32: 1e-5 relative). alpha_l is not proportional to alpha_g, so alpha_g^2 + alpha_l^2 would
    # give 2.98 and 1.22 for 12.74 and 2.24.
    scene = probe.with_values({"material.roughness": alpha_g, "material.micro_roughness": alpha_l,
                               "material.max_anisotropy": 64.0})
    a = view_image(session, scene, "anisotropy", 32)
    mu = np.sqrt(np.square(alpha_g) - np.square(alpha_l))
    assert np.allclose(a, mu.max() / mu.min(), rtol=1e-4), (float(a.min()), float(a.max()), mu.max() / mu.min())


@pytest.mark.parametrize("level_bias", [0.3, -0.6])
def test_unbiased_between_two_grids_with_few_microdetails_per_cell(session, probe, level_bias):
    # Between two grids each level counts its share (1 - t, t) of a cell's n microdetails, n' =
    # floor(share n + u): E[n'] = share n only with the random u. With cell_count 1 and alpha_l / alpha_g
    # = 2/3 a cell holds a handful of microdetails (n = 4), so a share rounded down would lose a
    # sizeable part of each level's (0.8 of 2.8); the bias must stay within 4.5 SE (batch means, about
    # 0.0009 here: a correct method fails with probability 7e-6) and below 1%.
    changes = {"material.fpp.cell_count": 1.0, "material.fpp.level_bias": level_bias,
               "material.micro_roughness": (0.2, 0.2)}
    p = measure_point(session, probe, changes)
    f = p.figures
    assert abs(f.bias) < 4.5 * f.bias_se and abs(f.bias) < 0.01, (f.bias, f.bias_se)
