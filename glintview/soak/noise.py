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
working: ``stall_rate``. The viewer soak multiplies that rate by the time
its frames measured to get the number of slow frames the machine makes on
its own. The probe's own slowest-over-median ratio is not a bound for a
frame's: the same stall lifts 0.25 ms of work by more times than a longer frame.

Limits of the judgement: the rate comes from the whole run (the viewer's
start-up and warm-up too) while the frames judged are those after the
warm-up, and stalls come in spells, so a spell in the warm-up raises the
allowance and one after it lowers it; and a rate from a few stalls is
uncertain (four seen: about +-50%), which the 1% tail does not include.
"""

from __future__ import annotations

import argparse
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


def stall_rate(probe: "Probe", longer_than_ms: float) -> float:
    """Stalls longer than ``longer_than_ms`` (the fixed work's time over its median) per second of the
    probe's measured time: the rate at which the machine takes that much from a thread that is working."""
    measured_s = float(probe.ms.sum()) / 1e3
    if measured_s <= 0:
        return 0.0
    return float(np.count_nonzero(probe.ms - probe.median > longer_than_ms)) / measured_s


def poisson_allowed(mean: float, p: float = 0.01) -> int:
    """The largest count k with P(X >= k) >= p for X ~ Poisson(mean): more than k events at that mean
    happen less often than ``p`` (0 where the mean is 0)."""
    import math

    if mean <= 0:
        return 0
    if mean > 500:  # exp(-mean) underflows past ~745: the normal approximation, exact enough there
        return int(math.ceil(mean + 2.3263478740408408 * math.sqrt(mean)))
    k, pmf, below = 0, math.exp(-mean), 0.0  # below: P(X < k)
    while 1.0 - below - pmf >= p:  # P(X >= k + 1) still at least p
        below += pmf
        k += 1
        pmf *= mean / k
    return k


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
