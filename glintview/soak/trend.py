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
the reports, relative to where the line starts. The line's standard error
is the textbook one from the residuals, with n - 2 degrees of freedom, if
the cycle means scatter independently about the line: the swing within a
cycle cancels in its mean, but a slow drift (a heap's high-water mark, say)
would make neighbouring means alike and that error too small. So the
residuals' lag-1 autocorrelation r is measured, and where it is positive
the error is widened by sqrt((1 + r) / (1 - r)), the factor an AR(1) drift
puts on it. ``upper`` is the one-sided 95% bound on the growth; a run
meets "growth under 1%" only when that bound is under 1%, so a run whose
true growth is 1% passes at most about 5% of the time, and a short or noisy
run, whose bound is wide, does not pass on a low estimate alone.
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
    autocorrelation: float = 0.0  # the residuals' lag-1 autocorrelation (the error widened where positive)
    points: tuple[tuple[float, float], ...] = ()  # (mean time, mean value) of each block: what the line went through


def describe(t: Trend, unit: str = "", scale: float = 1.0) -> str:
    """A fitted growth with its error, bound and the residuals' autocorrelation, and (with a unit) the slope:
    as the soak's report and the viewer soak's console print it."""
    slope = f"; {t.slope_per_min * scale:+.3f}{unit} a minute" if unit else ""
    return (f"{100 * t.growth:+.2f}% +- {100 * t.se:.2f}% over {t.span_s / 60:.1f} min through {t.blocks} cycle "
            f"means (one-sided 95% bound {100 * t.upper:+.2f}%; residuals' lag-1 autocorrelation "
            f"{t.autocorrelation:+.2f}{slope})")


def whole_blocks(labels: list, per_block: int) -> list:
    """The labels with exactly ``per_block`` reports, in order of first appearance."""
    counts: dict = {}
    for label in labels:
        counts[label] = counts.get(label, 0) + 1
    return [label for label, n in counts.items() if n == per_block]


def t_quantile(p: float, df: int) -> float:
    """Student's t quantile by the Cornish-Fisher expansion about the normal one (Abramowitz and Stegun
    26.7.5, five terms): at 0.95, 1.1e-3 under the exact value at 3 degrees of freedom, under 1e-5 from 8 on
    (tests/test_soak_trend.py, against scipy)."""
    if df < 1:
        raise ValueError(f"degrees of freedom must be at least 1, got {df}")
    z = NormalDist().inv_cdf(p)
    g = ((z ** 3 + z) / 4,
         (5 * z ** 5 + 16 * z ** 3 + 3 * z) / 96,
         (3 * z ** 7 + 19 * z ** 5 + 17 * z ** 3 - 15 * z) / 384,
         (79 * z ** 9 + 776 * z ** 7 + 1482 * z ** 5 - 1920 * z ** 3 - 945 * z) / 92160)
    return z + sum(gi / df ** (i + 1) for i, gi in enumerate(g))


MAX_AUTOCORRELATION = 0.9  # the widening's cap (a factor of 4.4): r from a few points is itself uncertain


def fit(times: list[float], values: list[float], per_block: int, labels: list | None = None) -> Trend | None:
    """The line through the means of each whole block of ``per_block`` reports against their mean times.
    ``labels``: each report's block (consecutive reports with one label; the caller's cycle number), a block
    with fewer or more reports left out; by default consecutive runs of ``per_block``. None with fewer than
    MIN_BLOCKS blocks, or no spread in time, or a line that starts at or below 0."""
    if len(values) != len(times):
        raise ValueError(f"{len(times)} times but {len(values)} values")
    if labels is None:
        labels = [i // per_block for i in range(len(times))]
    groups: dict = {}
    for t, v, label in zip(times, values, labels):
        groups.setdefault(label, []).append((t, v))
    blocks = [groups[label] for label in whole_blocks(labels, per_block)]
    n = len(blocks)
    if n < MIN_BLOCKS:
        return None
    xs = [sum(t for t, _ in g) / per_block for g in blocks]
    ys = [sum(v for _, v in g) / per_block for g in blocks]
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    if sxx <= 0:
        return None
    slope = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx
    e = [y - my - slope * (x - mx) for x, y in zip(xs, ys)]
    residual = sum(r * r for r in e)
    slope_se = math.sqrt(residual / (n - 2) / sxx)
    rho = sum(a * b for a, b in zip(e, e[1:])) / residual if residual > 0 else 0.0
    if rho > 0:
        rho = min(rho, MAX_AUTOCORRELATION)
        slope_se *= math.sqrt((1 + rho) / (1 - rho))
    t0, t1 = blocks[0][0][0], blocks[-1][-1][0]
    start = my + slope * (t0 - mx)
    if start <= 0:
        return None
    span = t1 - t0
    growth, se = slope * span / start, slope_se * span / start
    return Trend(growth, se, growth + t_quantile(CONFIDENCE, n - 2) * se, n, span, start, slope * 60.0, rho,
                 tuple(zip(xs, ys)))
