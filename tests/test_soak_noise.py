"""The machine's stall probe (glintview/soak/noise.py) and the viewer soak's judgement of slow frames by it."""

import math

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


def test_known_allowances_worked_by_hand():
    # no stall seen, q = 39.1 / 145.1 = 0.2695: q**3 = 1.96% >= 1% > q**4 = 0.53%, so 3
    assert noise.frames_allowed(0, 39.1, 106.0) == 3
    # one stall, q = 40 / 170 = 0.2353: P(Bin(k + 1, q) >= k) = (k + 1) q**k (1 - q) + q**(k + 1) is 1.24% at
    # k = 4 and 0.35% at k = 5, so 4
    assert noise.frames_allowed(1, 40.0, 130.0) == 4


def test_no_probe_time_allows_nothing():
    assert noise.frames_allowed(0, 40.0, 0.0) == 0 and noise.frames_allowed(3, 0.0, 100.0) == 0


def _counts(rng, frames_s: float, probe_s: float, rate: np.ndarray, extra: int = 0):
    """Simulated runs at each run's stall rate ``rate`` (per second): the frames' counts over the line,
    Poisson at rate * frames_s plus ``extra`` (frames of the viewer's own), and the probe's, Poisson at
    rate * probe_s."""
    return rng.poisson(rate * frames_s) + extra, rng.poisson(rate * probe_s)


def _failed(kf, kp, allowed) -> float:
    """The share of runs whose frames exceed ``allowed(probe's count)``."""
    table = {m: allowed(int(m)) for m in np.unique(kp)}
    return float(np.mean([f > table[m] for f, m in zip(kf, kp)]))


def _poisson_at_the_measured_rate(m: int, frames_s: float, probe_s: float, p: float = 0.01) -> int:
    """The judgement before this one, kept here as the reference the test is measured against: the largest
    k with P(X >= k) >= p for X ~ Poisson(m / probe_s * frames_s), the probe's rate taken as known."""
    mean = m / probe_s * frames_s
    if mean <= 0:
        return 0
    k, pmf, below = 0, math.exp(-mean), 0.0
    while 1.0 - below - pmf >= p:
        below += pmf
        k += 1
        pmf *= mean / k
    return k


def test_one_rate_for_both_fails_at_most_one_run_in_a_hundred_and_the_rule_before_did_not():
    # The test's size, simulated at the exposures of `make soak` at 113405a after its warm-up (39.1 s of
    # frames; about 106 s of the probe's fixed work, 16 of its 20 minutes) with the machine's rate varying
    # from run to run over two decades (spells: a gamma mixture of shape 0.5 around means of 0.003 to 0.3
    # stalls a second, 0.1 to 12 frames expected). The test is exact and discrete, so a run fails at most 1%
    # of the time at any rate; over 20,000 runs the share's standard error at 1% is 0.07%, so a share over
    # 1.25% (3.5 standard errors) means the judgement is not the test it claims. Seed 31: the test fails
    # 0.2% of the runs (discreteness and the mixture make it strict); the rule before (a Poisson tail at the
    # rate the probe measured, taken as known) 5.0%, four in five of them where the probe saw no stall.
    rng = np.random.default_rng(31)
    means = rng.choice([0.003, 0.01, 0.03, 0.1, 0.3], size=20000)
    kf, kp = _counts(rng, 39.1, 106.0, rng.gamma(0.5, means / 0.5))
    now = _failed(kf, kp, lambda m: noise.frames_allowed(m, 39.1, 106.0))
    before = _failed(kf, kp, lambda m: _poisson_at_the_measured_rate(m, 39.1, 106.0))
    assert now < 0.0125 and now == pytest.approx(0.00215)
    assert before == pytest.approx(0.05045)  # the same draws: 1009 of 20,000
    unseen = _failed(kf[kp == 0], kp[kp == 0], lambda m: _poisson_at_the_measured_rate(m, 39.1, 106.0))
    assert unseen * np.mean(kp == 0) / before == pytest.approx(0.789, abs=0.001)


# (hitches, stalls a second, the least share of runs failed, the most): a hitch once a minute over the 15
# judged minutes fails at least 99% of 2000 runs at 0.03 and 0.1 stalls a second (binomial standard error
# 0.2% at 99%), and about 80% at 0.3 (the probe's count, about 32, then allows about 23 frames against the
# frames' 15 + 11.7; standard error 0.9%, so 75% to 85% is over 5 of them either way); on a quiet machine 4 fail every run and 3 pass
# every run: the judgement cannot tell three hitches in a run from the machine's stalls at these exposures
# (39.1 s of frames beside 106 s of the probe's work), which is its limit (docs/reliability.md, the findings).
@pytest.mark.parametrize("hitches, rate, least, most", [(15, 0.03, 0.99, 1.0), (15, 0.1, 0.99, 1.0),
                                                        (15, 0.3, 0.75, 0.85), (4, 0.0, 1.0, 1.0),
                                                        (3, 0.0, 0.0, 0.0)])
def test_the_judgements_power_against_hitches_of_the_viewers_own(hitches, rate, least, most):
    rng = np.random.default_rng(32)
    kf, kp = _counts(rng, 39.1, 106.0, np.full(2000, rate), extra=hitches)
    assert least <= _failed(kf, kp, lambda m: noise.frames_allowed(m, 39.1, 106.0)) <= most


def _probe(tmp_path, ms, period=0.002, t0=0.0):
    """A probe's file of the fixed work's times ``ms``, one sample every ``period`` s from ``t0`` on
    CLOCK_MONOTONIC."""
    start = t0 + np.arange(len(ms)) * period
    steal = np.zeros((len(ms), 2), dtype=np.int64)
    np.savez(tmp_path / "p.npz", start=start, ms=np.asarray(ms, dtype=np.float32), steal=steal, work_n=np.array(1))
    return noise.Probe(tmp_path / "p.npz")


def test_the_stalls_are_the_excess_over_the_median_counted_over_a_stretch(tmp_path):
    ms = [0.25] * 3996 + [3.25, 5.25, 20.25, 0.25]  # three stalls of 3, 5 and 20 ms over the median
    p = _probe(tmp_path, ms)
    measured = sum(ms) / 1e3
    assert p.median == pytest.approx(0.25)
    assert noise.stalls(p, 4.0) == (2, pytest.approx(measured))
    assert noise.stalls(p, 10.0)[0] == 1 and noise.stalls(p, 30.0)[0] == 0
    # the stretch: samples start every 2 ms, the stalls are samples 3996 to 3998 (7.992 to 7.996 s)
    assert noise.stalls(p, 2.0, since=7.993) == (2, pytest.approx((5.25 + 20.25 + 0.25) / 1e3))
    assert noise.stalls(p, 2.0, until=7.993) == (1, pytest.approx((3996 * 0.25 + 3.25) / 1e3))
    assert noise.covers(p, 0.5, 7.9) and not noise.covers(p, 0.5, 20.0) and not noise.covers(p, -5.0, 7.0)
    assert p.worst_ratio == pytest.approx(81.0)
    assert p.at(1000 * 0.002, 0.001)["probe_ratio"] == pytest.approx(1.0)  # a quiet stretch
    assert p.at(3998 * 0.002, 0.0005)["probe_ratio"] == pytest.approx(81.0)  # around the 20 ms stall


def _result(frame_ms, probe=None, mono0=0.0):
    """A run judged from its start to a last report at the probe's last sample (the whole probe's stretch)."""
    r = viewer.Result(rounds=10, seconds=1.0, rc=0, warm_round=0, probe=probe, mono0=mono0)
    r.frame_ms = list(frame_ms)
    end = float(probe.start[-1]) - mono0 if probe is not None else 1.0
    r.rows = [(0, 0, 1000, 10, 1, 1, 0.0), (10, 100, 1000, 10, 1, 1, end)]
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


def test_stalls_outside_the_judged_stretch_are_not_counted(tmp_path):
    # The run starts at 1000 s on CLOCK_MONOTONIC; the probe's first 40 ms are a spell of 20 stalls. The
    # frames are judged from the warm-up's last report (round 10, 2 s into the run) to the last report
    # (round 20, at 9 s): the spell is not in the stretch they come from, so it explains none of them, and
    # the probe's work is counted from 2 s to 9 s (samples 1000 to 4500, 3501 of 0.25 ms).
    ms = [20.25] * 20 + [0.25] * 4980
    p = _probe(tmp_path, ms, t0=1000.0)
    r = _result([1.0] * 999 + [12.0], p, mono0=1000.0)
    r.warm_round = 10
    r.rows = [(0, 0, 1000, 10, 1, 1, 0.0), (10, 100, 1000, 10, 1, 1, 2.0), (20, 200, 1000, 10, 1, 1, 9.0)]
    assert r.judged == (1002.0, 1009.0)
    assert r.machine_stalls == 0 and r.probe_s == pytest.approx(3501 * 0.25 / 1e3)
    r.warm_round = 0
    assert r.machine_stalls == 20
    r.warm_round = 50  # no report reaches it: judged from the run's start, as worst_frames takes the frames
    assert r.judged == (1000.0, 1009.0) and r.machine_stalls == 20


def test_a_probe_that_ended_early_explains_nothing(tmp_path):
    # a probe that died 2 s into a 60 s stretch measured half a second of work; beside it almost any count
    # of frames would pass (q near 1), so it is not used
    p = _probe(tmp_path, [0.25] * 1000)
    r = _result([1.0] * 999 + [12.0], p)
    r.rows[-1] = (10, 100, 1000, 10, 1, 1, 60.0)
    assert r.machine_expected is None and r.slow_allowed == 0 and not r.frames_ok and r.tail() == []


def test_the_tail_sets_the_frames_excess_against_the_probes_threshold_by_threshold(tmp_path):
    # 40 s of frames (median 1 ms) with 20 of the viewer's own hitches of 4.5 ms over the median and 9 of
    # 2.5 ms, beside 130 s of the probe's work with 30 stalls of 2.5 ms only (as many per second as 9 in the
    # frames' time): at 2 ms both run alike; at 3 ms, where counting a frame's own time instead of its
    # excess would also count the 3.5 ms frames, the frames' 20 against the probe's 0 are a chance of q**20
    p = _probe(tmp_path, [0.25] * 519970 + [2.75] * 30)
    r = _result([1.0] * 39971 + [3.5] * 9 + [5.5] * 20, p)
    rows = {x: (kf, kp, pv) for x, kf, kp, pv in r.tail((2.0, 3.0, 4.0))}
    assert rows[2.0][:2] == (29, 30) and rows[3.0][:2] == (20, 0) and rows[4.0][:2] == (20, 0)
    q = r.frames_s / (r.frames_s + r.probe_s)
    assert rows[3.0][2] == pytest.approx(q ** 20)
    assert rows[2.0][2] == pytest.approx(noise.binomial_tail(29, 59, q)) and rows[2.0][2] < 1e-3


def test_the_report_gives_the_probes_judgement_and_its_tail(tmp_path):
    from glintview.soak import __main__ as soak

    p = _probe(tmp_path, [0.25] * 519970 + [2.75] * 30)
    r = _result([1.0] * 39971 + [3.5] * 9 + [5.5] * 20, p)
    text = soak.viewer_details(r)
    # frames: 39,971 + 9 * 3.5 + 20 * 5.5 ms = 40.11 s, so 29 / 40.11 = 0.723 and 20 / 40.11 = 0.499 a second;
    # the probe: 519,970 * 0.25 + 30 * 2.75 ms = 130.07 s, so 30 / 130.07 = 0.231; q = 0.236, q**3 >= 1% > q**4
    assert "0 in the 130.1 s the probe measured then" in text and "more than 3 frames would happen" in text
    assert "| 2 | 29 | 0.723 | 30 | 0.231 |" in text and "| 3 | 20 | 0.499 | 0 | 0.000 |" in text
    assert "0 long enough in 130.1 s measured" in soak._machine(r)


def test_the_probe_that_explains_nothing_says_why(tmp_path):
    assert _result([1.0] * 100).probe_problem == "the machine's probe did not run"
    p = _probe(tmp_path, [0.25] * 1000)
    assert _result([], p).probe_problem == "no frames to judge after the warm-up"
    short = _result([1.0] * 100, p)
    short.rows[-1] = (10, 100, 1000, 10, 1, 1, 60.0)
    assert short.probe_problem == "the machine's probe did not sample the whole stretch judged"
    assert "did not sample the whole stretch judged: no stall explains a frame" in __import__(
        "glintview.soak.__main__", fromlist=["_machine"])._machine(short)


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
