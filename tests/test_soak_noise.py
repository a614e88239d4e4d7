"""The machine's stall probe (glintview/soak/noise.py) and the viewer soak's judgement of slow frames by it."""

import numpy as np
import pytest

from glintview.soak import noise, viewer


@pytest.mark.parametrize("k, n, q", [(0, 5, 0.3), (1, 1, 0.228), (3, 3, 0.228), (2, 10, 0.05), (7, 40, 0.23),
                                     (400, 1500, 0.25), (6000, 6000, 0.999), (3, 2, 0.5)])
def test_the_binomial_tail_is_scipys(k, n, q):
    stats = pytest.importorskip("scipy.stats")
    assert noise.binomial_tail(k, n, q) == pytest.approx(float(stats.binom.sf(k - 1, n, q)), rel=1e-9, abs=1e-300)


@pytest.mark.parametrize("stalls, frames_s, probe_s", [(0, 39.1, 132.2), (0, 20.0, 10.0), (1, 39.1, 132.2),
                                                       (5, 40.0, 130.0), (60, 40.0, 130.0), (400, 40.0, 130.0)])
def test_the_allowance_is_the_largest_count_whose_binomial_tail_reaches_one_percent(stalls, frames_s, probe_s):
    k = noise.frames_allowed(stalls, frames_s, probe_s)
    q = frames_s / (frames_s + probe_s)
    assert noise.binomial_tail(k, k + stalls, q) >= 0.01  # k frames beside those stalls: not rare
    assert noise.binomial_tail(k + 1, k + 1 + stalls, q) < 0.01  # k + 1: rarer than 1%
    if stalls == 0:  # all of k events the frames': q ** k
        assert q ** k >= 0.01 > q ** (k + 1)


def test_no_probe_time_allows_nothing():
    assert noise.frames_allowed(0, 40.0, 0.0) == 0 and noise.frames_allowed(3, 0.0, 100.0) == 0


def _judged(rng, runs: int, frames_s: float, probe_s: float, rate: np.ndarray, extra: float = 0.0) -> float:
    """The share of simulated runs the judgement fails: each run's stall rate ``rate`` (per second), the
    frames' count Poisson at rate * frames_s (plus ``extra``: frames of the viewer's own), the probe's at
    rate * probe_s."""
    kf = rng.poisson(rate * frames_s + extra)
    kp = rng.poisson(rate * probe_s)
    allowed = {m: noise.frames_allowed(int(m), frames_s, probe_s) for m in np.unique(kp)}
    return float(np.mean([f > allowed[m] for f, m in zip(kf, kp)]))


def test_one_rate_for_both_fails_at_most_one_run_in_a_hundred():
    # The test's size, simulated at the last soak's exposures (39.1 s of frames, 132.2 s of the probe's
    # fixed work) with the machine's rate varying from run to run over two decades (spells: a gamma mixture
    # of shape 0.5 around means of 0.003 to 0.3 stalls a second, 0.1 to 12 frames expected). The test is
    # exact and discrete, so a run fails at most 1% of the time at any rate; over 20,000 runs the share's
    # standard error at 1% is 0.07%, so a share over 1.25% (3.5 standard errors) means the judgement is not
    # the test it claims; it fails 0.17% of them (seed 31: discreteness and the mixture make it strict).
    # The judgement before (a Poisson tail at the rate the probe measured, taken as known) failed 3.8% of
    # the same runs, four in five of those where the probe had seen no stall.
    rng = np.random.default_rng(31)
    means = rng.choice([0.003, 0.01, 0.03, 0.1, 0.3], size=20000)
    rate = rng.gamma(0.5, means / 0.5)
    assert _judged(rng, 20000, 39.1, 132.2, rate) < 0.0125


def test_a_hitch_of_the_viewers_own_fails_the_run():
    # Power: a hitch that recurs once a minute over the 15 judged minutes (15 frames of the viewer's own)
    # beside the machine's stalls at 0.03 a second (1.2 frames expected): the judgement fails the run
    # unless the probe's count happens to be high; over 2000 runs (seed 32) at least 99% must fail
    # (binomial standard error 0.2% at 99%; 99.6% do).
    rng = np.random.default_rng(32)
    assert _judged(rng, 2000, 39.1, 132.2, np.full(2000, 0.03), extra=15.0) > 0.99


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


def test_a_probe_that_saw_no_stall_still_allows_what_its_own_error_explains(tmp_path):
    # 40 s of frames beside 130 s of the probe's quiet work: q = 40 / 170 and q**3 = 1.3% >= 1% > q**4, so
    # three frames over the line pass (no stall seen is no proof of none) and four fail.
    p = _probe(tmp_path, [0.25] * 520000)
    three = _result([1.0] * 39997 + [12.0] * 3, p)
    four = _result([1.0] * 39996 + [12.0] * 4, p)
    assert three.machine_stalls == 0 and three.machine_expected == 0.0
    assert three.slow_allowed == 3 and three.frames_ok and four.slow_allowed == 3 and not four.frames_ok


def test_stalls_in_the_warm_up_are_not_counted(tmp_path):
    # the probe's first second is a spell of 20 stalls; the frames are judged from the warm-up's last report
    # (round 10, at 2 s): the spell is not in the stretch they come from, so it explains none of them
    ms = [20.25] * 20 + [0.25] * 4980
    p = _probe(tmp_path, ms)
    r = _result([1.0] * 999 + [12.0], p)
    r.warm_round = 10
    r.rows = [(0, 0, 1000, 10, 1, 1, 0.0), (10, 100, 1000, 10, 1, 1, 2.0), (20, 200, 1000, 10, 1, 1, 9.0)]
    assert r.machine_stalls == 0 and r.probe_s == pytest.approx((4980 - 980) * 0.25 / 1e3)
    r.warm_round = 0
    assert r.machine_stalls == 20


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
