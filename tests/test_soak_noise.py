"""The machine's stall probe (glintview/soak/noise.py) and the viewer soak's judgement of slow frames by it."""

import math

import numpy as np
import pytest

from glintview.soak import noise, viewer


def _tail(mean: float, k: int) -> float:
    """P(X >= k) for X ~ Poisson(mean), summed directly."""
    return 1.0 - sum(math.exp(-mean) * mean**i / math.factorial(i) for i in range(k))


@pytest.mark.parametrize("mean", [0.001, 0.01, 0.3, 1.0, 2.5, 7.0, 20.0])
def test_the_allowance_is_the_poisson_tail_at_one_percent(mean):
    k = noise.poisson_allowed(mean)
    assert _tail(mean, k) >= 0.01 or k == 0  # k events still happen at least 1% of the time
    assert _tail(mean, k + 1) < 0.01  # k + 1 do not


def test_a_large_mean_takes_the_normal_quantile_and_ends():
    # exp(-mean) underflows past ~745: the sum would never end; the normal approximation's 99% point instead
    k = noise.poisson_allowed(800.0)
    assert 800 + 2.3 * 800**0.5 < k < 800 + 2.4 * 800**0.5


def test_no_stall_seen_allows_nothing():
    assert noise.poisson_allowed(0.0) == 0


def _probe(tmp_path, ms, period=0.002):
    start = np.arange(len(ms)) * period
    steal = np.zeros((len(ms), 2), dtype=np.int64)
    np.savez(tmp_path / "p.npz", start=start, ms=np.asarray(ms, dtype=np.float32), steal=steal, work_n=np.array(1))
    return noise.Probe(tmp_path / "p.npz")


def test_the_stall_rate_counts_excess_over_the_median_per_measured_second(tmp_path):
    ms = [0.25] * 3996 + [3.25, 5.25, 20.25, 0.25]  # three stalls of 3, 5 and 20 ms over the median
    p = _probe(tmp_path, ms)
    measured = sum(ms) / 1e3
    assert p.median == pytest.approx(0.25)
    assert noise.stall_rate(p, 4.0) == pytest.approx(2 / measured)
    assert noise.stall_rate(p, 10.0) == pytest.approx(1 / measured)
    assert noise.stall_rate(p, 30.0) == 0.0
    assert p.worst_ratio == pytest.approx(81.0)
    assert p.at(1000 * 0.002, 0.001)["probe_ratio"] == pytest.approx(1.0)  # a quiet stretch
    assert p.at(3998 * 0.002, 0.0005)["probe_ratio"] == pytest.approx(81.0)  # around the 20 ms stall


def _result(frame_ms, probe=None):
    r = viewer.Result(rounds=10, seconds=1.0, rc=0, warm_round=0, probe=probe)
    r.frame_ms = list(frame_ms)
    r.rows = [(0, 0, 1000, 10, 1, 1, 0), (10, 100, 1000, 10, 1, 1, 1)]
    return r


def test_a_frame_over_the_line_fails_without_the_machine_to_explain_it():
    r = _result([1.0] * 999 + [12.0])
    assert r.slow_frames == 1 and r.slow_allowed == 0 and not r.frames_ok and not r.ok


def test_as_many_slow_frames_as_the_machine_makes_pass_and_more_fail(tmp_path):
    # a probe that saw stalls over 9 ms at a rate that puts about one in the frames' measured time
    frames = [1.0] * 20000  # 20 s measured
    quiet = [0.25] * 40000
    stalls = [12.0] * 1  # one stall of 11.75 ms over the median in 10 s of the probe's measured time
    p = _probe(tmp_path, quiet + stalls)
    ok = _result(frames[:-2] + [12.0, 13.0], p)
    assert ok.machine_expected == pytest.approx(sum(ok.frame_ms) / 1e3 / (sum(quiet + stalls) / 1e3))
    assert ok.slow_allowed >= 2 and ok.frames_ok
    many = _result(frames[:-30] + [12.0] * 30, p)  # a hitch that recurs: far more than stalls explain
    assert many.slow_frames == 30 and not many.frames_ok


def test_the_probe_writes_what_it_measured(tmp_path):
    out = tmp_path / "n.npz"
    noise.run(0.3, out)
    p = noise.Probe(out)
    assert len(p.ms) > 20 and p.median > 0 and np.all(np.diff(p.start) > 0)
    assert p.steal.shape == (len(p.ms), len(noise.steal_ticks()))
    assert not list(tmp_path.glob("*.part*"))  # written under a temporary name and renamed
