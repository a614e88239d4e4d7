"""Growth by a line through cycle means (glintview/soak/trend.py): the t quantile, the line, its error."""

import numpy as np
import pytest

from glintview.soak import trend


@pytest.mark.parametrize("df, table", [(3, 2.353), (4, 2.132), (5, 2.015), (10, 1.812), (18, 1.734), (30, 1.697),
                                       (120, 1.658)])
def test_the_t_quantile_is_the_tables(df, table):
    # Student's t at 0.95 from the printed tables (three decimals: half a unit of the last is 5e-4)
    assert trend.t_quantile(0.95, df) == pytest.approx(table, abs=1e-3)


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


def test_the_bound_holds_the_true_growth_95_times_in_100():
    # Coverage of the one-sided 95% bound, simulated: 8 cycle means (6 degrees of freedom) with Gaussian
    # noise about a line of known growth (0.5%). The bound is below the true growth in 5% of runs if the error
    # is right; over 4000 runs the share's sampling error is sqrt(0.05 * 0.95 / 4000) = 0.34%, so 3.6 to 6.4%
    # holds it with 4 sigma to spare. With seed 14 the share is 4.6%; the residual variance over n rather
    # than n - 2 gives 6.8%, and the normal quantile for the t one 7.2% (a bound with no error term: 50%).
    rng = np.random.default_rng(14)
    runs, blocks, per = 4000, 8, 3
    times = np.arange(blocks * per, dtype=float) * 20.0
    true_growth = 0.005
    slope = true_growth * 400_000.0 / (times[-1] - times[0])
    below = 0
    for _ in range(runs):
        means = 400_000.0 + slope * times + rng.normal(0.0, 2_000.0, blocks).repeat(per)
        t = trend.fit(list(times), list(means), per_block=per)
        below += t.upper < true_growth
    assert 0.036 < below / runs < 0.064, below / runs


def test_a_leak_of_2_percent_fails_and_a_noisy_short_run_cannot_pass_by_luck():
    rng = np.random.default_rng(3)
    times = [float(i) for i in range(12 * 20)]
    swing = [(6_000.0 if i % 2 else 0.0) + rng.normal(0.0, 3_000.0) for i in range(len(times))]
    leak = trend.fit(times, [300_000.0 + 6_000.0 * t / times[-1] + s for t, s in zip(times, swing)], 12)
    assert leak.growth == pytest.approx(0.02, abs=0.004) and leak.upper > 0.01
    # growth of 0.5% under noise ten times as large over 5 cycles: the bound stays over 1%
    noisy = [300_000.0 + 1_500.0 * t / 59 + rng.normal(0.0, 30_000.0) for t in range(60)]
    t = trend.fit([float(i) for i in range(60)], noisy, 12)
    assert t.blocks == 5 and t.upper > 0.01
