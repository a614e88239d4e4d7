"""The machine's own stalls, measured beside a soak: a fixed piece of work timed again and again, and steal.

A frame's CPU time (time.thread_time) is the viewer's work only if the
machine gave the thread the cycles it was charged for. These machines are
virtual (a Firecracker guest with 2 vCPUs shared with other sessions): now
and then the guest charges a running thread with 10 to 30 ms it did not get,
with no page fault, wait or preemption in it, and the vCPUs' steal counters
(the 8th column of each ``cpu`` line of /proc/stat) mostly do not move
(docs/reliability.md, the findings).

This probe runs in a process of its own for the length of a soak. Every
``period_s`` it reads each vCPU's steal and times one fixed piece of pure
Python work (calibrated to ``work_ms``) in its own thread time, as the
viewer's frames are timed. Its stalls (its fixed work's time over its
median) measure how often the machine takes how much from a thread that is
working. The probe's own slowest-over-median ratio is not a bound for a
frame's: the same stall lifts 0.25 ms of work by more times than a longer frame.

The judgement (``frames_allowed``) compares two counts over the same stretch
of the run: the viewer's frames over the line in the seconds its frames
measured, and the probe's stalls long enough to put a median frame over it
in the seconds the probe measured. If both come from one machine's stalls at
one rate, however that rate varies over the run (the stalls come in spells),
as long as both measure its moments alike (the probe works a fixed share of
each second; the viewer's frames are as steady, one script action a frame,
but thinner where it waits for a render), then given their sum the
viewer's count is binomial with the viewer's share of the measured time;
more frames than that reaches 1% of the time fail. This is the exact test for
two Poisson counts with the rate unknown: a rate estimated from a few
stalls, or from none, carries its own sampling error, which a Poisson tail
at the estimated rate (the judgement before) left out, so that a probe
that happened to see no stall allowed no frame at all.

Limits: the probe and the viewer's thread may run on different vCPUs, and
the test takes the machine to stall both alike over the stretch; and a
frame doing more work than the median needs a shorter stall to cross the
line than the probe's stalls are counted by, so the judgement errs strict.
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import sys
import time
from array import array
from pathlib import Path

import numpy as np

USER_HZ = os.sysconf("SC_CLK_TCK")  # /proc/stat's unit
WORK_MS = 0.25  # the fixed work, about a quarter of the viewer's median frame
PERIOD_S = 0.002  # one sample every 2 ms: the probe takes about an eighth of one core


def steal_ticks() -> list[int]:
    """Each vCPU's steal so far, in /proc/stat's ticks (1/USER_HZ s); empty where there is no /proc/stat."""
    try:
        with open("/proc/stat", encoding="ascii") as f:
            lines = f.read().splitlines()
    except OSError:
        return []
    out = []
    for line in lines:
        if line.startswith("cpu") and line[3:4].isdigit():
            cols = line.split()
            out.append(int(cols[8]) if len(cols) > 8 else 0)
    return out


def _work(n: int) -> int:
    s = 0
    for i in range(n):
        s += i * i
    return s


def calibrate(work_ms: float) -> int:
    """The loop length whose thread time is about ``work_ms`` (the fastest of a few tries)."""
    n = 1000
    while True:
        q = time.thread_time()
        _work(n)
        ms = (time.thread_time() - q) * 1e3
        if ms > 2.0:
            break
        n *= 2
    best = min(_timed(n) for _ in range(20))
    return max(100, int(n * work_ms / best))


def _timed(n: int) -> float:
    q = time.thread_time()
    _work(n)
    return (time.thread_time() - q) * 1e3


def run(seconds: float, out: Path, work_ms: float = WORK_MS, period_s: float = PERIOD_S) -> None:
    """Sample until ``seconds`` have passed or SIGTERM; write ``out`` (.npz): ``start`` (CLOCK_MONOTONIC s),
    ``ms`` (the fixed work's thread time), ``steal`` (ticks per vCPU at each sample), ``work_n``."""
    stop = [False]
    signal.signal(signal.SIGTERM, lambda *a: stop.__setitem__(0, True))  # first: a stop while calibrating
    n = calibrate(work_ms)
    starts, mss, steals = array("d"), array("f"), array("q")
    width = len(steal_ticks())
    end = time.monotonic() + seconds
    while not stop[0]:
        t = time.monotonic()
        if t >= end:
            break
        now = steal_ticks()
        steals.extend((now + [0] * width)[:width])
        q = time.thread_time()
        _work(n)
        mss.append((time.thread_time() - q) * 1e3)
        starts.append(t)
        rest = period_s - (time.monotonic() - t)
        if rest > 0:
            time.sleep(rest)
    st = np.frombuffer(steals, dtype=np.int64).reshape(len(starts), width)
    tmp = out.with_name(out.name + ".part.npz")
    np.savez(tmp, start=np.frombuffer(starts, dtype=np.float64), ms=np.frombuffer(mss, dtype=np.float32),
             steal=st, work_n=np.array(n))
    os.replace(tmp, out)


class Probe:
    """What the probe measured, to line frames up with."""

    def __init__(self, path: Path):
        with np.load(path) as z:
            self.start = z["start"]
            self.ms = z["ms"].astype(np.float64)
            self.steal = z["steal"]
        self.median = float(np.median(self.ms)) if len(self.ms) else float("nan")

    @property
    def worst_ratio(self) -> float | None:
        return float(self.ms.max() / self.median) if len(self.ms) and self.median > 0 else None

    def share_over(self, k: float = 10.0) -> float:
        return float(np.mean(self.ms > k * self.median)) if len(self.ms) else 0.0

    @property
    def steal_ms(self) -> int:
        """The vCPUs' steal over the probe's run, summed (ms, in /proc/stat's ticks)."""
        return int((self.steal[-1] - self.steal[0]).sum()) * 1000 // USER_HZ if len(self.steal) else 0

    def at(self, start: float, length_s: float, margin_s: float = 0.004) -> dict:
        """The probe around a span [start, start + length_s] (widened by ``margin_s``): its slowest fixed
        work over its median."""
        lo = int(np.searchsorted(self.start, start - margin_s, "left"))
        hi = int(np.searchsorted(self.start, start + length_s + margin_s, "right"))
        return {"probe_ratio": float(self.ms[lo:hi].max() / self.median) if hi > lo and self.median > 0 else 0.0}


    def busy_share(self, lo: float, hi: float, k: float = 4.0) -> float | None:
        """The share of the samples in [lo, hi] (CLOCK_MONOTONIC s) over ``k`` times the median: how
        congested the machine was then (None: no sample there)."""
        a = int(np.searchsorted(self.start, lo, "left"))
        b = int(np.searchsorted(self.start, hi, "right"))
        return float(np.mean(self.ms[a:b] > k * self.median)) if b > a else None


def stalls(probe: "Probe", longer_than_ms: float, since: float | None = None,
           until: float | None = None) -> tuple[int, float]:
    """The probe's stalls longer than ``longer_than_ms`` (its fixed work's time over its median) and the
    seconds it measured (its fixed work's thread time), over its samples from ``since`` to ``until``
    (CLOCK_MONOTONIC s): the stretch of the run the frames judged come from."""
    a = 0 if since is None else int(np.searchsorted(probe.start, since, "left"))
    b = len(probe.start) if until is None else int(np.searchsorted(probe.start, until, "right"))
    ms = probe.ms[a:b]
    return int(np.count_nonzero(ms - probe.median > longer_than_ms)), float(ms.sum()) / 1e3


def binomial_tail(k: int, n: int, q: float) -> float:
    """P(X >= k) for X ~ Binomial(n, q), summed exactly in log space (n up to many thousands)."""
    if k <= 0:
        return 1.0
    if k > n:
        return 0.0
    if q <= 0.0:
        return 0.0
    if q >= 1.0:
        return 1.0
    lq, lp = math.log(q), math.log1p(-q)
    base = math.lgamma(n + 1)
    terms = [base - math.lgamma(i + 1) - math.lgamma(n - i + 1) + i * lq + (n - i) * lp for i in range(k, n + 1)]
    top = max(terms)
    return min(1.0, math.exp(top) * sum(math.exp(t - top) for t in terms))


def frames_allowed(probe_stalls: int, frames_s: float, probe_s: float, p: float = 0.01) -> int:
    """The most frames over the line the machine's stalls explain: the largest k for which, with the probe's
    ``probe_stalls`` in ``probe_s`` measured seconds and k frames in ``frames_s``, a common rate gives the
    frames k or more of the k + probe_stalls events at least a fraction ``p`` of the time, the frames' share
    being q = frames_s / (frames_s + probe_s). (The tail P(Bin(k + m, q) >= k) falls as k grows: a draw
    that reaches k + 1 of k + m + 1 reaches k of the first k + m. So the frames pass exactly when their
    count is at most this.) With no stall seen, k is the largest with q**k >= p."""
    if probe_s <= 0 or frames_s <= 0:
        return 0
    q = frames_s / (frames_s + probe_s)

    def passes(k: int) -> bool:
        return binomial_tail(k, k + probe_stalls, q) >= p

    lo, hi = 0, 1  # passes(lo); find a failing hi by doubling, then bisect (the tail falls with k)
    while passes(hi):
        lo, hi = hi, 2 * hi
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (mid, hi) if passes(mid) else (lo, mid)
    return lo


def covers(probe: "Probe", since: float, until: float, gap_s: float = 1.0) -> bool:
    """Whether the probe sampled the whole stretch [since, until] (to within ``gap_s`` at either end): a
    probe that ended early (or started late) measured too little of it to judge by, and its few seconds
    would let almost any count of frames pass."""
    return len(probe.start) > 0 and probe.start[0] <= since + gap_s and probe.start[-1] >= until - gap_s


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m glintview.soak.noise", description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--work-ms", type=float, default=WORK_MS)
    ap.add_argument("-o", "--output", type=Path, default=Path("out/soak-noise.npz"))
    ap.add_argument("--quiet", action="store_true", help="no summary (a soak reads the file)")
    args = ap.parse_args(argv)
    args.output.parent.mkdir(parents=True, exist_ok=True)
    run(args.seconds, args.output, work_ms=args.work_ms)
    if args.quiet:
        return 0
    p = Probe(args.output)
    if not len(p.ms):
        print("no samples (stopped at once)")
        return 1
    print(f"{len(p.ms)} samples: fixed work median {p.median:.3f} ms, slowest {p.worst_ratio:.1f}x the median, "
          f"{100 * p.share_over():.3f}% over 10x; steal {p.steal_ms} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
