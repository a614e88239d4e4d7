"""zk16's per-cell random numbers: uniform, independent between neighbours, and
shared between levels exactly where the coherent swizzle intends.

tools/cell_hash.frag writes, for a 256x256 block of cells of one level, the
four uniforms zk16 draws from each cell. With M = 65,536 cells:
- uniformity: 64-bin chi-square per channel, p > 0.001 / 4 (Bonferroni);
- independence: the correlation of neighbours is N(0, 1/M) under
  independence, so |r| < 5 / sqrt(M) = 0.0195 fails a correct hash with
  probability below 1e-5 per pair, and catches any lattice structure;
- swizzle: cell (2i, 2j) of level L and cell (i, j) of level L + 1 must give
  identical numbers (the representative), while the other three children
  and all children with the swizzle off must not correlate with the parent.
"""

import numpy as np
from scipy import stats

from conftest import render_fullscreen

SIZE = (256, 256)
LIMIT = 5.0 / np.sqrt(SIZE[0] * SIZE[1])


def cells(ctx, session, origin, level, swizzle=True):
    return render_fullscreen(ctx, session.library, "tools/cell_hash.frag",
                             {"uOrigin": origin, "uLevel": level, "p_swizzle": int(swizzle)}, SIZE)


def corr(a, b):
    return float(np.corrcoef(a.ravel(), b.ravel())[0, 1])


def test_uniform(ctx, session):
    u = cells(ctx, session, (1000, 2000), -8)
    for c in range(4):
        observed = np.histogram(u[..., c], bins=64, range=(0, 1))[0]
        assert stats.chisquare(observed).pvalue > 0.001 / 4, f"channel {c} not uniform"
        assert 0.0 < u[..., c].min() and u[..., c].max() < 1.0  # open interval: inverse CDFs stay finite


def test_neighbours_independent(ctx, session):
    for origin in ((1000, 2000), (0, 0), (2**31 - 128, 2**32 - 128)):
        u = cells(ctx, session, origin, -10)
        for c in range(4):
            x = u[..., c]
            assert abs(corr(x[:, 1:], x[:, :-1])) < LIMIT, (origin, c, "along u")
            assert abs(corr(x[1:, :], x[:-1, :])) < LIMIT, (origin, c, "along v")
            assert abs(corr(x[1:, 1:], x[:-1, :-1])) < LIMIT, (origin, c, "diagonal")
        assert abs(corr(u[..., 0], u[..., 1])) < LIMIT  # channels independent too


def test_far_cells_do_not_repeat(ctx, session):
    # 2^31 cells from the origin at a fine level: float32 indexing would collapse here
    u = cells(ctx, session, (2**31 - 100, 2**31 - 100), -20)
    assert len(np.unique(u[..., 0])) > 0.99 * u[..., 0].size * (1 - u[..., 0].size / 2**24 / 2)


def test_swizzle_keeps_one_representative_per_parent(ctx, session):
    base = (4096, 8192)
    fine = cells(ctx, session, base, -9)  # cells base + (x, y) at level -9
    coarse = cells(ctx, session, (base[0] // 2, base[1] // 2), -8)[:128, :128]
    child_even = fine[0::2, 0::2][:128, :128]
    assert np.array_equal(child_even, coarse), "child (2i, 2j) must share the parent's random numbers"
    limit = 5.0 / np.sqrt(coarse[..., 0].size)
    for dy, dx in ((0, 1), (1, 0), (1, 1)):
        other = fine[dy::2, dx::2][:128, :128]
        assert abs(corr(other[..., 0], coarse[..., 0])) < limit, f"child offset {(dx, dy)} correlates with parent"


def test_without_swizzle_levels_are_independent(ctx, session):
    base = (4096, 8192)
    fine = cells(ctx, session, base, -9, swizzle=False)
    coarse = cells(ctx, session, (base[0] // 2, base[1] // 2), -8, swizzle=False)[:128, :128]
    limit = 5.0 / np.sqrt(coarse[..., 0].size)
    assert abs(corr(fine[0::2, 0::2][:128, :128, 0], coarse[..., 0])) < limit


def test_uniforms_never_reach_zero_or_one(ctx, session):
    # the inverse CDFs (binomial walk, normal quantile) need u strictly inside (0, 1);
    # a 24-bit (k + 0.5) / 2^24 rounds to exactly 1.0 for the top k (a firefly per ~1e7 draws)
    for base in (0, 2**32 - 256):
        u = render_fullscreen(ctx, session.library, "tools/u01.frag", {"uBase": base}, (256, 1))[0, :, 0]
        assert u.min() > 0.0 and u.max() < 1.0, (base, u.min(), u.max())
