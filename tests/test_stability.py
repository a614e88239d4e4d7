"""The stability figures (glintview.stability) on synthetic numpy data with known answers.

No GL here: every figure function takes arrays, so its arithmetic is checked
against cases whose answer is known in closed form. Each tolerance is a
multiple of the figure's sampling error, derived next to it.
"""

import math

import numpy as np
import pytest

from glintview import stability as st

D = st.D_STEP


def test_overlap_delta_follows_the_footprint_shift():
    # d in u and d cos(tilt) in v: the shared area is (1 - d)(1 - d cos t)
    assert st.overlap_delta(D, 0.0) == pytest.approx(1 - (7 / 8) ** 2)
    assert st.overlap_delta(D, 60.0) == pytest.approx(1 - (7 / 8) * (1 - 1 / 16))
    assert st.overlap_delta(D, 90.0) == pytest.approx(D)
    assert st.uv_step(2.0, 128) == pytest.approx(2.0 / 128 / 8)


def test_iid_frames_flicker_at_one_over_delta():
    # Independent frames: E[(X_t - X_t+1)^2] = 2 var, so the ratio is 2 var / (2 delta var) = 1 / delta.
    # Sampling error: the n = 8 * 96 * 96 = 73,728 squared differences d^2 of Gaussian d have relative
    # sd sqrt(2); successive differences share a frame (corr(d_t^2, d_t+1^2) = 1/4), inflating the
    # variance of their mean by at most 1.5: relative SE sqrt(3 / n) = 0.0064. 4% is over 6 SE.
    rng = np.random.default_rng(6)
    frames = rng.normal(1.0, 0.5, size=(9, 96, 96))
    delta = st.overlap_delta(D, 0.0)
    f = st.flicker_ratio(frames, delta)
    assert f.ratio * delta == pytest.approx(1.0, rel=0.04)
    # the block jackknife agrees with that error to within a factor 2
    assert 0.5 < f.se / (f.ratio * math.sqrt(3 / (8 * 96 * 96))) < 2.0
    assert f.variance == pytest.approx(0.25, rel=0.02)  # SE of a variance: sqrt(2 / 82944) = 0.5%


def test_identical_frames_do_not_flicker_and_constant_frames_have_no_ratio():
    rng = np.random.default_rng(7)
    still = np.repeat(rng.exponential(1.0, size=(1, 32, 32)), 5, axis=0)
    assert st.flicker_ratio(still, 0.2).ratio == 0.0
    assert math.isnan(st.flicker_ratio(np.ones((5, 32, 32)), 0.2).ratio)  # the smooth BRDF: no variance
    with pytest.raises(ValueError):
        st.flicker_ratio(np.ones((1, 8, 8)), 0.2)


@pytest.mark.parametrize("rate,tilt", [(0.3, 0.0), (3.0, 0.0), (30.0, 0.0), (3.0, 60.0)])
def test_exact_model_microdetails_entering_the_footprint_flicker_at_one(rate, tilt):
    # Reflecting microdetails as a Poisson process fixed in texture space; the pixel grid slides by
    # d and d cos(tilt). The difference of two footprint counts is a count of the symmetric
    # difference, Poisson with mean 2 delta lam, so E[(X_t - X_t+1)^2] = 2 delta / lam = 2 delta
    # var(X): ratio 1 (docs/accuracy.md section 4). Sampling error: measured by the block jackknife
    # (0.006 to 0.01 at these sizes); 6% is 6 or more of it, and the test also demands 4 jackknife SE.
    rng = np.random.default_rng(int(rate * 10 + tilt))
    frames = st.simulate_exact_frames(rate, (96, 96), frames=9, tilt_deg=tilt, rng=rng)
    f = st.flicker_ratio(frames, st.overlap_delta(D, tilt))
    assert f.ratio == pytest.approx(1.0, abs=0.06)
    assert abs(f.ratio - 1.0) < 4 * f.se + 0.01
    assert f.variance == pytest.approx(1 / rate, rel=0.1)


def test_spatially_smooth_frames_flicker_below_one():
    # a method that interpolates between cells (here: a field smooth over 4 pixels, shifted 1/8 pixel
    # per frame) changes less than the exact law: ratio well below 1 (about 0.08 here)
    rng = np.random.default_rng(8)
    coarse = rng.normal(size=(40, 40))
    from numpy import interp

    def frame(shift):
        xs = (np.arange(128) + shift) / 4.0
        rows = np.array([interp(xs, np.arange(40), r) for r in coarse])
        return np.array([interp(xs, np.arange(40), c) for c in rows.T]).T

    frames = np.stack([frame(t * D) for t in range(9)])
    assert st.flicker_ratio(frames, st.overlap_delta(D, 0.0)).ratio < 0.3


def test_glint_events_count_changes_beyond_ten_percent():
    x = np.zeros((5, 2, 3))
    x[1:, 0, 0] = 1.0  # appears at step 0
    x[3:, 0, 1] = 2.0  # appears at step 2
    x[:, 1, 0] = 1.0
    x[2:, 1, 0] = 1.05  # +5%: no event
    x[:, 1, 1] = 1.0
    x[4, 1, 1] = 1.2  # +18% of the mean 1.1: an event at step 3
    # pixel (1, 2) stays 0 throughout: never an event
    assert list(st.glint_events(x)) == [1, 0, 1, 1]


def test_burstiness_is_one_when_spread_and_the_step_count_when_together():
    # 48 steps, 20,000 pixels, each switching once. Spread: events per step ~ Binomial(20000, 1/48),
    # mean 417, sd 20; the largest of 48 is about mean + 2.3 sd, burstiness about 1 + 2.3 * 20 / 417
    # = 1.11; bound 1.25 leaves over 5 sd. Together: every pixel at one step, burstiness = 48 exactly.
    rng = np.random.default_rng(9)
    steps, pixels = 48, 20000
    when = rng.integers(0, steps, pixels)
    t = np.arange(steps + 1)[:, None]
    spread = (t > when[None, :]).astype(float).reshape(steps + 1, 100, 200)
    b = st.burstiness(spread)
    assert 1.0 <= b.burstiness < 1.25
    assert b.mean_events == pytest.approx(pixels / steps)
    assert b.steps == steps and b.mean_event_fraction == pytest.approx(1 / steps)
    together = (t > 17).astype(float) * np.ones((1, pixels))
    b = st.burstiness(together.reshape(steps + 1, 100, 200))
    assert b.burstiness == pytest.approx(steps)
    assert b.events[17] == pixels
    still = st.burstiness(np.ones((steps + 1, 10, 10)))
    assert math.isnan(still.burstiness) and still.mean_events == 0.0


def test_transition_dip_finds_the_deepest_point():
    lods = np.linspace(-8, -6, 33)
    contrast = 1 - 0.3 * np.sin(np.pi * (lods - np.floor(lods))) ** 2
    contrast[5] = 1.2
    d = st.transition_dip(lods, contrast, np.full(33, 0.01))
    assert d.deepest == pytest.approx(0.7) and d.at_lod in (-7.5, -6.5)
    assert d.highest == pytest.approx(1.2) and d.at_lod_highest == lods[5]
    assert d.depth == pytest.approx(0.3) and d.se == 0.01


def test_contrast_and_its_standard_error_on_exact_draws():
    # iid Binomial(300, 0.01) / 3 in four images: contrast 1. The SE of a sample sd is about
    # sd sqrt((kurtosis - 1) / (4 n)); kurtosis of Binomial(300, 0.01) = 3 + 1/(n p (1-p)) = 3.34,
    # n = 65,536: SE = 0.003. The jackknife must agree within a factor 2 and the ratio within 5 SE.
    rng = np.random.default_rng(10)
    sigma = math.sqrt(0.99 / 3.0)
    images = [rng.binomial(300, 0.01, size=(128, 128)) / 3.0 for _ in range(4)]
    c = st.contrast_with_se(images, sigma)
    se = math.sqrt((2.34) / (4 * 65536))
    assert abs(c.contrast - 1.0) < 5 * se
    assert 0.5 < c.se / se < 2.0
    assert c.pixels == 65536


def test_tail_defects_flag_counts_the_exact_law_rules_out():
    # Exact Poisson counts never trip the bound (1e-15 per pixel); a runaway count of 96 where
    # 3.6 are expected does (Chernoff bound e^(96 - 3.6 - 96 ln(96 / 3.6)) = 1e-97).
    rng = np.random.default_rng(11)
    lam = 3.6
    images = [rng.poisson(lam, size=(128, 128)) / lam for _ in range(8)]
    assert st.tail_defects(images, lam) == 0
    images[3][5, 7] = 96 / lam
    assert st.tail_defects(images, lam) == 1
    sparse = [rng.poisson(0.01, size=(256, 256)) / 0.01]  # single glints at N P_g = 0.01 are fine
    assert st.tail_defects(sparse, 0.01) == 0
