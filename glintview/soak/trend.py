"""Growth over a soak, by a straight line through the means of whole cycles of reports, with its error.

A long run's resident memory swings from one report to the next with what
is alive at that moment: the viewer soak's skies, images and render targets
come and go in blocks of megabytes that glibc maps on their own
(glintview/soak/live.py), and its reports, a few seconds apart, land in
different states (the A/B split on at every other one). Over a 20-minute run
that swing spanned 3% of the process (385 to 397 MB), while the goal is growth
under 1%: two reports compared measure the swing more than any trend.

What a leak does is grow the process with time. So each whole cycle of the
script's reports (every state the script visits, each equally often) is
averaged into one point, a least-squares line is fitted through those
points against time, and the growth is the line's rise over the span of
the reports, relative to where the line starts. The cycle means are close
to independent (the swing comes and goes within a cycle), so the line's
standard error is the textbook one from the residuals, with n - 2 degrees
of freedom; ``upper`` is the one-sided 95% bound on the growth, and a run
meets "growth under 1%" only when that bound is under it: a noisy or short
run cannot pass by luck.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from statistics import NormalDist

MIN_BLOCKS = 5  # cycle means needed for a line and its error (3 degrees of freedom)
CONFIDENCE = 0.95  # one-sided: the growth is under ``upper`` with this confidence


@dataclass(frozen=True)
class Trend:
    growth: float  # the line's rise over the span, relative to its value at the span's start
    se: float  # the standard error of ``growth``
    upper: float  # growth + t(CONFIDENCE, blocks - 2) * se
    blocks: int  # cycle means the line went through
    span_s: float  # from the first report used to the last
    start: float  # the line's value at the span's start (the values' unit)
    slope_per_min: float  # the line's slope, in the values' unit per minute
    points: tuple[tuple[float, float], ...] = ()  # (mean time, mean value) of each block: what the line went through


def t_quantile(p: float, df: int) -> float:
    """Student's t quantile by the Cornish-Fisher expansion about the normal one (Abramowitz and Stegun
    26.7.5, five terms): within 1e-3 of the tables from 3 degrees of freedom on (tests/test_soak_trend.py)."""
    if df < 1:
        raise ValueError(f"degrees of freedom must be at least 1, got {df}")
    z = NormalDist().inv_cdf(p)
    g = ((z ** 3 + z) / 4,
         (5 * z ** 5 + 16 * z ** 3 + 3 * z) / 96,
         (3 * z ** 7 + 19 * z ** 5 + 17 * z ** 3 - 15 * z) / 384,
         (79 * z ** 9 + 776 * z ** 7 + 1482 * z ** 5 - 1920 * z ** 3 - 945 * z) / 92160)
    return z + sum(gi / df ** (i + 1) for i, gi in enumerate(g))


def fit(times: list[float], values: list[float], per_block: int) -> Trend | None:
    """The line through the means of each whole block of ``per_block`` consecutive reports (a last,
    incomplete block left out) against their mean times; None with fewer than MIN_BLOCKS blocks."""
    n = len(times) // per_block
    if n < MIN_BLOCKS or len(values) != len(times):
        return None
    xs = [sum(times[i * per_block:(i + 1) * per_block]) / per_block for i in range(n)]
    ys = [sum(values[i * per_block:(i + 1) * per_block]) / per_block for i in range(n)]
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    if sxx <= 0:
        return None
    slope = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx
    residual = sum((y - my - slope * (x - mx)) ** 2 for x, y in zip(xs, ys))
    slope_se = math.sqrt(residual / (n - 2) / sxx)
    t0, t1 = times[0], times[n * per_block - 1]
    start = my + slope * (t0 - mx)
    if start <= 0:
        return None
    span = t1 - t0
    growth, se = slope * span / start, slope_se * span / start
    return Trend(growth, se, growth + t_quantile(CONFIDENCE, n - 2) * se, n, span, start, slope * 60.0,
                 tuple(zip(xs, ys)))
