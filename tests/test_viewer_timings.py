"""The panel's timings chart: what it shows, and how often it rebuilds that from the timers' samples.

No window is needed: ``Chart.update`` is the data half of the chart (the imgui half only draws what it
built), so these tests drive it with timers' sample deques and a clock of their own.
"""

from collections import deque
from types import SimpleNamespace

import numpy as np
import pytest

from glintview.viewer.timings import HISTORY, Chart, middle


def timer(**passes):
    """A timer's samples, and its count of changes (glintview.timing), which ``add`` moves as a timer does."""
    return SimpleNamespace(samples={name: deque(values, maxlen=1000) for name, values in passes.items()}, changes=0)


def add(t, name, value):
    t.samples[name].append(value)
    t.changes += 1


def test_series_are_the_last_history_samples_with_their_medians():
    a = timer(depth=np.arange(1000.0), shade=[2.0, 4.0, 9.0])
    chart = Chart()
    assert chart.update({"A": a}, now=0.0)
    (l1, side1, p1, xs1, ys1), (l2, _, p2, xs2, ys2) = chart._series
    assert (l1, side1, p1, l2, p2) == ("depth", "A", "depth", "shade", "shade")
    np.testing.assert_array_equal(ys1, np.arange(1000.0 - HISTORY, 1000.0))  # the newest HISTORY, in order
    np.testing.assert_array_equal(xs1, np.arange(HISTORY))
    np.testing.assert_array_equal(ys2, [2.0, 4.0, 9.0])
    median_depth = np.median(np.arange(1000.0 - HISTORY, 1000.0))
    assert chart._lines == [f"depth {median_depth:.2f}  shade 4.00  = {median_depth + 4.0:.2f} ms (median)"]


def test_two_sides_are_labelled_by_side():
    chart = Chart()
    chart.update({"A": timer(shade=[1.0]), "B": timer(shade=[3.0])}, now=0.0)
    assert [s[0] for s in chart._series] == ["shade A", "shade B"]
    assert chart._lines == ["A: shade 1.00  = 1.00 ms (median)", "B: shade 3.00  = 3.00 ms (median)"]


def test_new_samples_rebuild_at_most_once_per_refresh():
    a = timer(shade=[1.0])
    chart = Chart(refresh_s=0.25)
    assert chart.update({"A": a}, now=10.0)
    # a sample on every frame at 100 frames a second: the series wait for the refresh
    for i in range(1, 25):
        add(a, "shade", 5.0)
        assert not chart.update({"A": a}, now=10.0 + i * 0.01)
    assert chart._series[0][4].tolist() == [1.0]
    assert chart.update({"A": a}, now=10.25)
    assert chart._series[0][4].tolist() == [1.0] + [5.0] * 24
    assert chart.rebuilds == 2


def test_a_sample_into_a_full_history_is_shown():
    # the history's length no longer moves once full: the timer's count of changes does
    a = timer(shade=[1.0] * 1000)
    chart = Chart(refresh_s=0.25)
    chart.update({"A": a}, now=0.0)
    add(a, "shade", 7.0)
    assert len(a.samples["shade"]) == 1000 and chart.update({"A": a}, now=1.0)
    assert chart._series[0][4][-1] == 7.0


def test_samples_that_arrived_during_the_wait_are_shown_without_another_render():
    a = timer(shade=[1.0])
    chart = Chart(refresh_s=0.25)
    chart.update({"A": a}, now=0.0)
    add(a, "shade", 2.0)
    assert not chart.update({"A": a}, now=0.1)
    # no sample since: the refresh still picks up the one that waited
    assert chart.update({"A": a}, now=0.3)
    assert chart._series[0][4].tolist() == [1.0, 2.0]


def test_nothing_new_never_rebuilds():
    chart = Chart(refresh_s=0.25)
    chart.update({"A": timer(shade=[1.0])}, now=0.0)
    assert not any(chart.update({"A": timer(shade=[9.0])}, now=t) for t in (1.0, 100.0))
    assert chart.rebuilds == 1


@pytest.mark.parametrize("shown", [("A", "B"), ("B",)])
def test_a_change_of_the_sides_shown_rebuilds_at_once(shown):
    a, b = timer(shade=[1.0]), timer(shade=[2.0])
    chart = Chart(refresh_s=0.25)
    chart.update({"A": a}, now=0.0)
    # the A/B split turned on (or a side alone): the chart must not show the old sides for a refresh
    timers = {s: {"A": a, "B": b}[s] for s in shown}
    assert chart.update(timers, now=0.01)
    assert [s[1] for s in chart._series] == list(shown)


@pytest.mark.parametrize("n", [1, 2, 3, 4, 299, 300])
def test_middle_is_the_median(n):
    xs = np.random.default_rng(n).exponential(size=n)  # the shape of frame times: a long right tail
    assert middle(xs) == pytest.approx(float(np.median(xs)), rel=0, abs=1e-15)
    assert middle(np.full(n, 2.5)) == 2.5
