"""The ruler's neighbour correlation (glintview.ruler) on synthetic images with known answers."""

import numpy as np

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
