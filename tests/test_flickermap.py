"""The per-pixel flicker map (glintview/flickermap.py): known answers on synthetic frames, and on the probe
slide the naive method near its predicted 1/delta everywhere and the exact model (fpp) near 1.

Tolerances: the whole map's ratio as in tests/test_stability.py and tests/test_study.py (exact model
within 0.06 of 1; reseeding within 5% of 1/delta). Each 16 x 16 block pools n = 256 (F - 1) squared frame
differences d^2; its relative standard error is sqrt(1.5 r / n), r = var(d^2) / E[d^2]^2 and 1.5 allowing
for successive differences sharing a frame (as in tests/test_stability.py). Independent frames of a
count with mean lam (naive): E[d^4] = 2 mu4 + 6 sigma^4 with mu4 = sigma^4 (3 + 1/lam), so
r = 2 + 1/(2 lam). The exact model: d is the difference of the microdetails gained and lost, two
Poisson counts of mean m = delta lam each: r = 2 + 1/(2 m). Every block must lie within 5 such SE.
"""

import math

import numpy as np
import pytest

from glintview import ruler, stability as st
from glintview.flickermap import figure_png, flicker_map

D = st.D_STEP
SIZE = 128


def _block_se(r: float, frames: int, block: int = st.BLOCK) -> float:
    return math.sqrt(1.5 * r / (block * block * (frames - 1)))


def _check(m, target: float, r: float, frames: int, pooled_tol: float):
    assert m.pooled.ratio == pytest.approx(target, abs=pooled_tol)
    assert m.mean == pytest.approx(m.pooled.ratio, rel=1e-9)  # whole blocks: the map's mean is the ratio
    worst = float(np.max(np.abs(m.block / target - 1.0)))
    assert worst < 5 * _block_se(r, frames), (worst, _block_se(r, frames))


def test_exact_model_frames_map_to_one_everywhere():
    rate = 3.0
    frames = st.simulate_exact_frames(rate, (96, 96), frames=9, rng=np.random.default_rng(21))
    delta = st.overlap_delta(D, 0.0)
    m = flicker_map(frames, delta)
    assert m.pixel.shape == (96, 96) and m.block.shape == (6, 6) and m.block_size == 16
    _check(m, 1.0, 2 + 1 / (2 * delta * rate), 9, 0.06)


def test_independent_frames_map_to_one_over_delta():
    frames = np.random.default_rng(22).poisson(4.0, size=(9, 64, 64)) / 4.0
    delta = st.overlap_delta(D, 0.0)
    m = flicker_map(frames, delta)
    _check(m, 1 / delta, 2 + 1 / 8.0, 9, 0.05 / delta)


def test_the_figure_is_a_png_with_a_row_per_method():
    frames = np.random.default_rng(23).poisson(2.0, size=(4, 32, 32)) / 2.0
    m = flicker_map(frames, 0.25)
    png = figure_png([("a", m), ("b", m)], "title")
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000


@pytest.mark.parametrize("method", ["naive", "fpp"])
def test_probe_slide_maps(session, method):
    probe = session.load_scene("probe", overrides={"material.method": method})
    frames = st.flicker_frames(session, probe, SIZE)
    delta = st.overlap_delta(D, 0.0)
    lam = ruler.model(probe.values, SIZE).expected
    m = flicker_map(frames, delta)
    if method == "naive":  # reseeded every frame: 1/delta (4.27)
        _check(m, 1 / delta, 2 + 1 / (2 * lam), len(frames), 0.05 / delta)
    else:  # the exact model's fixed microdetails: 1
        _check(m, 1.0, 2 + 1 / (2 * delta * lam), len(frames), 0.06)
