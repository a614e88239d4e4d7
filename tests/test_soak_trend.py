"""Growth by a line through cycle means (glintview/soak/trend.py): the t quantile, the line, its error."""

import numpy as np
import pytest

from glintview.soak import trend


@pytest.mark.parametrize("df, tolerance", [(3, 1.2e-3), (4, 5e-4), (5, 2e-4), (8, 1e-5), (18, 1e-5), (120, 1e-5)])
def test_the_t_quantile_is_students(df, tolerance):
    # the expansion's error at 0.95 shrinks as df^-5: 1.02e-3 at 3 degrees of freedom, under 1e-5 from 8 on
    stats = pytest.importorskip("scipy.stats")
    assert trend.t_quantile(0.95, df) == pytest.approx(stats.t.ppf(0.95, df), abs=tolerance)


def test_the_line_and_its_error_are_the_textbook_ones():
    # residuals that alternate in sign (lag-1 autocorrelation below 0: no widening): slope and its standard
    # error exactly scipy's linregress through the block means
    stats = pytest.importorskip("scipy.stats")
    xs = [10.0, 20.0, 30.0, 40.0, 50.0, 60.0]
    ys = [100.0, 103.0, 101.0, 105.0, 103.0, 107.0]
    t = trend.fit(xs, ys, per_block=1)
    ref = stats.linregress(xs, ys)
    assert t.autocorrelation < 0
    assert t.slope_per_min == pytest.approx(60.0 * ref.slope, rel=1e-12)
    start = ref.intercept + ref.slope * xs[0]
    assert t.start == pytest.approx(start, rel=1e-12)
    assert t.se == pytest.approx(ref.stderr * (xs[-1] - xs[0]) / start, rel=1e-12)
    # the bound with the exact quantile, to the expansion's error at 4 degrees of freedom (5e-4, above)
    assert t.upper == pytest.approx(t.growth + stats.t.ppf(0.95, 4) * t.se, abs=5e-4 * t.se)


def test_residuals_alike_in_turn_widen_the_error():
    # offsets in pairs of one sign (+, +, -, -, ...) about a line: neighbouring residuals alike more often
    # than not (r > 0, computed here from the residuals), and the error is the plain one times
    # sqrt((1 + r) / (1 - r))
    xs = [float(i) for i in range(8)]
    e = [1.0, 1.0, -1.0, -1.0, 1.0, 1.0, -1.0, -1.0]
    t = trend.fit(xs, [100.0 + 0.5 * x + ei for x, ei in zip(xs, e)], per_block=1)
    import math

    mx = sum(xs) / 8
    slope = 0.5 + sum((x - mx) * ei for x, ei in zip(xs, e)) / sum((x - mx) ** 2 for x in xs)
    res = [100.0 + 0.5 * x + ei - (t.start + slope * x) for x, ei in zip(xs, e)]
    r = sum(a * b for a, b in zip(res, res[1:])) / sum(a * a for a in res)
    plain = math.sqrt(sum(a * a for a in res) / 6 / sum((x - mx) ** 2 for x in xs)) * 7 / t.start
    assert r > 0 and t.autocorrelation == pytest.approx(r, rel=1e-9)
    assert t.se == pytest.approx(plain * math.sqrt((1 + r) / (1 - r)), rel=1e-9)


def test_a_straight_line_is_recovered_exactly():
    times = [10.0 * i for i in range(60)]
    values = [1000.0 + 0.5 * t for t in times]  # 0.5 a second: 30 a minute
    t = trend.fit(times, values, per_block=6)
    assert t.blocks == 10 and t.span_s == 590.0
    assert t.slope_per_min == pytest.approx(30.0)
    assert t.start == pytest.approx(1000.0)
    assert t.growth == pytest.approx(0.5 * 590.0 / 1000.0)
    assert t.se == pytest.approx(0.0, abs=1e-12) and t.upper == pytest.approx(t.growth)
    assert t.points[0] == pytest.approx((25.0, 1012.5))


def test_a_swing_within_each_cycle_is_not_growth_and_an_incomplete_cycle_is_left_out():
    # two states in turn (the A/B split at every other report), 2% apart; a 13th report of a cycle left over
    times = [float(i) for i in range(12 * 8 + 5)]
    values = [300_000.0 + (6_000.0 if i % 2 else 0.0) for i in range(len(times))]
    t = trend.fit(times, values, per_block=12)
    assert t.blocks == 8 and t.span_s == 95.0
    assert t.growth == pytest.approx(0.0, abs=1e-12) and t.upper == pytest.approx(0.0, abs=1e-12)


def test_too_few_cycles_give_no_line():
    assert trend.fit([float(i) for i in range(12 * 4 + 11)], [1.0] * 59, per_block=12) is None


def _misses(rho_true: float, blocks: int, runs: int, seed: int = 14) -> float:
    """The share of simulated runs whose bound is below their true growth (0.5%): cycle means about a line,
    with AR(1) noise of lag-1 correlation ``rho_true`` between neighbouring cycles."""
    rng = np.random.default_rng(seed)
    per = 3
    times = np.arange(blocks * per, dtype=float) * 20.0
    slope = 0.005 * 400_000.0 / (times[-1] - times[0])
    below = 0
    for _ in range(runs):
        e = np.empty(blocks)
        e[0] = rng.normal()
        for i in range(1, blocks):
            e[i] = rho_true * e[i - 1] + np.sqrt(1 - rho_true ** 2) * rng.normal()
        t = trend.fit(list(times), list(400_000.0 + slope * times + (2_000.0 * e).repeat(per)), per_block=per)
        below += t.upper < 0.005
    return below / runs


def test_the_bound_holds_the_true_growth_at_least_95_times_in_100():
    # Independent cycle means (8, 6 degrees of freedom): the plain bound misses 5% of runs. The widening
    # (applied where the residuals' r comes out positive by chance) makes it a little conservative: 4.3% with
    # seed 14 over 4000 runs, whose sampling error is sqrt(0.05 * 0.95 / 4000) = 0.34%. Held between 3.0% and
    # 6.4% (5% + 4 sigma): a bound twice as wide misses under 1%, one with no error term 50%. (Formula
    # mistakes are caught exactly above; in this simulation the normal quantile gave 6.8%, n degrees of freedom
    # 6.4%.)
    assert 0.030 < _misses(0.0, blocks=8, runs=4000) < 0.064


def test_the_widening_takes_back_part_of_what_a_drift_between_cycles_costs(monkeypatch):
    # AR(1) noise of 0.5 between cycles, 20 cycles, 1500 runs (sampling error about 1%): the widened bound
    # missed 10.9% and the plain one 17.5% (2000 runs, seed 14). The widening is a partial remedy, r from 20
    # points being biased low: docs/reliability.md prints r for every run.
    widened = _misses(0.5, blocks=20, runs=1500)
    monkeypatch.setattr(trend, "MAX_AUTOCORRELATION", 0.0)  # no widening
    plain = _misses(0.5, blocks=20, runs=1500)
    assert widened < 0.14 < plain, (widened, plain)


def test_a_leak_of_2_percent_fails_and_a_noisy_short_run_has_a_wide_bound():
    rng = np.random.default_rng(3)
    times = [float(i) for i in range(12 * 20)]
    swing = [(6_000.0 if i % 2 else 0.0) + rng.normal(0.0, 3_000.0) for i in range(len(times))]
    leak = trend.fit(times, [300_000.0 + 6_000.0 * t / times[-1] + s for t, s in zip(times, swing)], 12)
    # the growth's sampling error here: 3,000 / sqrt(12) per cycle mean over 20 cycles, about 0.05% of 300 MB
    assert leak.growth == pytest.approx(0.02, abs=0.004) and leak.upper > 0.01
    # under noise of 10% of the process over 5 cycles the bound is several percent above the estimate: the
    # estimate alone, low by chance, cannot meet the goal (the width is t(3) * se, se about 10% * sqrt(12 /
    # 12) / sqrt(10): some 7%, whatever the draw)
    noisy = [300_000.0 + 1_500.0 * t / 59 + rng.normal(0.0, 30_000.0) for t in range(60)]
    t = trend.fit([float(i) for i in range(60)], noisy, 12)
    assert t.blocks == 5 and t.upper - t.growth > 0.01


def test_blocks_go_by_label_and_an_incomplete_one_is_left_out():
    # reports labelled by their cycle: a cycle with one report missing (11 of 12) is not a block
    times = [float(i) for i in range(12 * 7)]
    labels = [i // 12 for i in range(len(times))]
    del times[30], labels[30]  # cycle 2 loses one report
    t = trend.fit(times, [1000.0 + t for t in times], per_block=12, labels=labels)
    assert t.blocks == 6 and [round(x, 1) for x, _ in t.points][:3] == [5.5, 17.5, 41.5]
