"""The binomial sampler of shaders/lib/binomial.glsl against the exact law.

One draw per pixel of a 256x256 image (65,536 draws per case) from the
shader tools/binomial.frag. Small counts: a chi-square goodness-of-fit test
against the exact probability mass function, bins with an expected count
below 5 pooled; each case must give p > 0.01 / (number of cases)
(Bonferroni), so a correct sampler fails the whole test with probability
below 1%, while with 65,536 draws a law off by a few percent in any bin of
mass above 1e-3 (the missing sqrt(2) of the original, an off-by-one walk,
a wrong rounding of n) fails it almost surely. Large counts use the normal
branch: mean and variance within 5 standard errors of their sampling error.
"""

import math

import numpy as np
import pytest
from scipy import stats

from conftest import render_fullscreen

SIZE = (256, 256)
M = SIZE[0] * SIZE[1]

# (n, p): n p from 0.01 to 20, integer and fractional n (the sampler rounds n to
# floor(n + r): the law is the mixture of Binomial(floor n) and Binomial(ceil n)
# with weights 1 - frac(n) and frac(n), whose mean is exactly n p), n < 1,
# tiny p with huge n (where (1 - p)^n needs log1p), and p > 1/2 (the complement walk).
SMALL = [
    (2.0, 0.005), (10.0, 0.01), (50.0, 0.02), (7.3, 0.4), (100.0, 0.05), (0.4, 0.3),
    (1e6, 1e-5), (1e12, 2e-11), (40.0, 0.5), (60.0, 0.8), (25.5, 0.9), (200.0, 0.1),
]
LARGE = [(1e5, 0.01), (1e9, 1e-6), (400.0, 0.6)]


def mixture_pmf(n: float, p: float, kmax: int) -> np.ndarray:
    lo = math.floor(n)
    f = n - lo
    k = np.arange(kmax + 1)
    if n * p > 1e3 or n > 1e7:  # effectively Poisson for huge n and tiny p
        return stats.poisson.pmf(k, n * p)
    return (1 - f) * stats.binom.pmf(k, lo, p) + f * stats.binom.pmf(k, lo + 1, p)


def draws(ctx, session, n, p, seed=1):
    img = render_fullscreen(ctx, session.library, "tools/binomial.frag",
                            {"uN": n, "uP": p, "uSeed": seed, "uQuantile": 0.0}, SIZE)  # 0: random quantiles
    return img[..., 0].ravel().astype(np.float64)


def chi_square_p(samples: np.ndarray, pmf: np.ndarray) -> float:
    k = samples.astype(int)
    kmax = len(pmf) - 1
    observed = np.bincount(np.minimum(k, kmax), minlength=kmax + 1).astype(float)
    expected = pmf * len(samples)
    expected[-1] += len(samples) * max(0.0, 1.0 - pmf.sum())  # the tail beyond kmax
    # pool bins with expected < 5 into their neighbours, from both ends inward
    obs_b, exp_b, o_acc, e_acc = [], [], 0.0, 0.0
    for o, e in zip(observed, expected):
        o_acc += o
        e_acc += e
        if e_acc >= 5:
            obs_b.append(o_acc)
            exp_b.append(e_acc)
            o_acc = e_acc = 0.0
    if e_acc > 0:
        obs_b[-1] += o_acc
        exp_b[-1] += e_acc
    obs_b, exp_b = np.array(obs_b), np.array(exp_b)
    if len(obs_b) < 2:
        return 1.0 if np.allclose(obs_b, exp_b) else 0.0
    chi2 = float(np.sum((obs_b - exp_b) ** 2 / exp_b))
    return float(stats.chi2.sf(chi2, len(obs_b) - 1))


def test_small_counts_follow_the_exact_law(ctx, session):
    alpha = 0.01 / len(SMALL)
    results = {}
    for n, p in SMALL:
        s = draws(ctx, session, n, p)
        assert np.all(s == np.round(s)) and s.min() >= 0, f"non-integer or negative counts for n={n}, p={p}"
        kmax = int(n * p + 12 * math.sqrt(n * p + 1) + 12)
        results[(n, p)] = chi_square_p(s, mixture_pmf(n, p, kmax))
    failed = {case: pv for case, pv in results.items() if pv <= alpha}
    assert not failed, f"chi-square p-values below {alpha:.2g}: {failed} (all: {results})"


def test_large_counts_have_exact_mean_and_variance(ctx, session):
    for n, p in LARGE:
        s = draws(ctx, session, n, p, seed=7)
        mean, var = n * p, n * p * (1 - p)
        se_mean = math.sqrt(var / M)
        se_var = var * math.sqrt(2.0 / (M - 1))  # sampling error of a normal sample's variance
        assert abs(s.mean() - mean) < 5 * se_mean, (n, p, s.mean(), mean)
        assert abs(s.var(ddof=1) - var) < 5 * se_var, (n, p, s.var(ddof=1), var)


def test_zero_probability_needs_no_precision_loss(ctx, session):
    # (1 - p)^n for p = 1e-9, n = 2e9: exp(-2) = 0.1353; float32's 1 - p is exactly 1,
    # so a naive pow(1 - p, n) would give P(0) = 1
    s = draws(ctx, session, 2e9, 1e-9, seed=3)
    se = math.sqrt(math.exp(-2) * (1 - math.exp(-2)) / M)
    assert abs(np.mean(s == 0) - math.exp(-2)) < 5 * se


def test_counts_are_monotone_in_p_and_n_for_fixed_random_numbers(ctx, session):
    # a slowly moving light or a growing coverage must only add glints
    prev = draws(ctx, session, 30.0, 0.02, seed=11)
    for p in (0.021, 0.03, 0.1, 0.3, 0.49, 0.51, 0.7):
        cur = draws(ctx, session, 30.0, p, seed=11)
        assert np.all(cur >= prev), f"count fell when p grew to {p}"
        prev = cur
    prev = draws(ctx, session, 3.0, 0.2, seed=11)
    for n in (3.5, 4.0, 9.0, 30.0):
        cur = draws(ctx, session, n, 0.2, seed=11)
        assert np.all(cur >= prev), f"count fell when n grew to {n}"
        prev = cur


def test_n_below_one_is_well_defined(ctx, session):
    s = draws(ctx, session, 0.25, 0.5, seed=5)
    assert set(np.unique(s)) <= {0.0, 1.0}
    # P(K = 1) = 0.25 * 0.5
    assert abs(np.mean(s) - 0.125) < 5 * math.sqrt(0.125 * 0.875 / M)


def test_no_fireflies_from_the_top_of_the_uniform_range(ctx, session):
    # The float32 CDF of the walk saturates near 1 - 1e-7, while u01 reaches
    # 1 - 2^-24. The largest uniform must give about the exact law's upper
    # quantile there (Binomial(183, 0.02): 16), not run the walk to its cap.
    top = 1.0 - 2.0 ** -24
    for n, p in ((183.0, 0.02), (1e6, 2e-5), (60.0, 0.3)):
        img = render_fullscreen(ctx, session.library, "tools/binomial.frag",
                                {"uN": n, "uP": p, "uSeed": 1, "uQuantile": top}, (16, 16))
        k = img[..., 0].max()
        exact = stats.binom.ppf(top, int(n), p)
        assert k <= exact + 2, (n, p, k, exact)


def test_few_counts_step_down_where_the_walk_meets_the_normal_branch(ctx, session):
    # As n p (1 - p) crosses 24 (n = 1000, p from 0.0245 to 0.0248) the sampler changes
    # branch. With fixed random numbers a plain normal deviate stepped 44% of the counts
    # down; the skew-corrected, rounded deviate 0.017% (11 of 65,536 draws, all in the
    # far tails, where the quantile approximations part). 1% separates the two by far.
    below = draws(ctx, session, 1000.0, 0.0245, seed=21)
    above = draws(ctx, session, 1000.0, 0.0248, seed=21)
    assert 1000 * 0.0245 * (1 - 0.0245) < 24 < 1000 * 0.0248 * (1 - 0.0248)
    assert np.mean(above < below) < 0.01, np.mean(above < below)
