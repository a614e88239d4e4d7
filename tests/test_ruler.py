"""The ruler's neighbour correlation (glintview.ruler) on synthetic images with known answers."""

import math

import numpy as np

from glintview import ruler
from glintview.ruler import neighbour_correlation


def test_independent_pixels_have_no_correlation_within_its_error():
    # iid pixels: each lag's correlation has sd 1 / sqrt(pairs) = se; 4.5 se fails a correct ruler with p 7e-6
    rng = np.random.default_rng(11)
    images = [rng.exponential(1.0, size=(128, 128)) for _ in range(3)]
    cu, cv, cd, se = neighbour_correlation(images)
    assert abs(se - 1 / np.sqrt(3 * 127 * 127)) < 1e-12
    assert max(abs(cu), abs(cv), abs(cd)) < 4.5 * se, (cu, cv, cd, se)


def test_a_shared_neighbour_shows_in_its_lag_only():
    # x + its neighbour along u (columns): correlation 1/2 at lag u, 0 at lag v and diagonally
    rng = np.random.default_rng(12)
    x = rng.normal(size=(128, 128))
    cu, cv, cd, se = neighbour_correlation([x + np.roll(x, 1, axis=1)])
    assert abs(cu - 0.5) < 5 * se and abs(cv) < 5 * se and abs(cd) < 5 * se, (cu, cv, cd)
    cu, cv, cd, se = neighbour_correlation([x + np.roll(x, 1, axis=0)])
    assert abs(cv - 0.5) < 5 * se and abs(cu) < 5 * se, (cu, cv, cd)


def test_sigma_is_the_binomials_at_a_large_reflecting_probability():
    # Known answer: X = K / (N P_g) with K ~ Binomial(N, P_g) has Var X = N P_g (1 - P_g) / (N P_g)^2
    # = (1 - P_g) / (N P_g). At N = 4, P_g = 0.75 that is 1/12 (sigma 0.2887); the Poisson limit
    # 1 / (N P_g) would give 1/3 (0.5774). P(X = 0) = 0.25^4.
    from glintview.ruler import Model

    m = Model(area=1.0, anisotropy=1.0, N=4.0, P_g=0.75, half_vector=(0.0, 0.0, 1.0))
    assert abs(m.sigma - math.sqrt(1.0 / 12.0)) < 1e-12
    assert abs(m.p_zero - 0.25 ** 4) < 1e-15
    # the whole binomial law at N = 4 enumerated: its variance of X is the model's sigma^2
    from math import comb

    pmf = [comb(4, k) * 0.75 ** k * 0.25 ** (4 - k) for k in range(5)]
    xs = [k / 3.0 for k in range(5)]
    mean = sum(p * x for p, x in zip(pmf, xs))
    var = sum(p * (x - mean) ** 2 for p, x in zip(pmf, xs))
    assert abs(mean - 1.0) < 1e-12 and abs(var - m.sigma ** 2) < 1e-12


def test_exact_draws_at_a_large_reflecting_probability_measure_contrast_one():
    # iid exact draws, N = 20, P_g = 0.6 (N P_g = 12, sigma 0.183; the Poisson 0.289 would measure
    # contrast 0.63). The SE of a sample std over n iid draws is sigma sqrt((kappa - 1) / (4 n)), with
    # the binomial's kurtosis kappa = 3 + (1 - 6 p q) / (N p q): over 4 x 128 x 128 pixels about 0.0027;
    # 5 SE (0.014) fails a correct ruler with probability 6e-7 and is far inside the 0.37 a wrong sigma moves.
    rng = np.random.default_rng(14)
    n, p = 20, 0.6
    m = ruler.Model(area=1.0, anisotropy=1.0, N=float(n), P_g=p, half_vector=(0.0, 0.0, 1.0))
    images = [rng.binomial(n, p, size=(128, 128)) / (n * p) for _ in range(4)]
    f = ruler.measure(images, m)
    kappa = 3 + (1 - 6 * p * (1 - p)) / (n * p * (1 - p))
    assert abs(f.contrast - 1) < 5 * math.sqrt((kappa - 1) / (4 * f.pixels)), f.contrast
    assert abs(f.bias) < 4.5 * f.bias_se


def test_the_block_standard_error_is_that_of_the_block_means():
    # Known answer: an image constant on each 16x16 block has block means equal to those constants,
    # so the batch-means SE is exactly std(constants, ddof=1) / sqrt(blocks)
    rng = np.random.default_rng(3)
    c = rng.normal(size=(8, 6))
    x = np.kron(c, np.ones((ruler.BLOCK, ruler.BLOCK)))
    assert abs(ruler.block_standard_error(x) - np.std(c, ddof=1) / math.sqrt(c.size)) < 1e-12
    # a gradient along the columns inside every block: the block means are the blocks' centres
    y = x + np.tile(np.arange(ruler.BLOCK, dtype=float), (8 * ruler.BLOCK, 6))
    assert abs(ruler.block_standard_error(y) - np.std(c, ddof=1) / math.sqrt(c.size)) < 1e-12
