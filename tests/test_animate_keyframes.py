"""Keyframe tracks (glintview/animate/keyframes.py): through every key, linear or Catmull-Rom."""

import numpy as np
import pytest

from glintview.animate.keyframes import Track, frames_for, sample_times

TIMES = (0.0, 1.0, 3.0, 3.5)
VALUES = [(0.0, 0.0, 0.0), (1.0, 2.0, 0.0), (4.0, -1.0, 2.0), (5.0, 0.0, 2.0)]


@pytest.mark.parametrize("interpolation", ["linear", "catmull-rom"])
def test_a_track_passes_through_its_keys(interpolation):
    t = Track(TIMES, VALUES, interpolation)
    for time, value in zip(TIMES, VALUES):
        assert np.allclose(t.at(time), value, atol=1e-12)
    assert np.allclose(t.at(-5.0), VALUES[0]) and np.allclose(t.at(99.0), VALUES[-1])  # clamped


def test_linear_is_straight_and_catmull_rom_is_smooth():
    lin = Track(TIMES, VALUES, "linear")
    assert np.allclose(lin.at(2.0), (2.5, 0.5, 1.0))
    cr = Track(TIMES, VALUES, "catmull-rom")
    # C1 at a key: the one-sided slopes at t = 1 agree (finite differences, step 1e-6)
    h = 1e-6
    left = (cr.at(1.0) - cr.at(1.0 - h)) / h
    right = (cr.at(1.0 + h) - cr.at(1.0)) / h
    assert np.allclose(left, right, atol=1e-4)
    # on a straight, evenly timed line the curve is the line
    line = Track((0.0, 1.0, 2.0), [(0.0,), (1.0,), (2.0,)], "catmull-rom")
    assert line.at(0.25)[0] == pytest.approx(0.25) and line.at(1.7)[0] == pytest.approx(1.7)


def test_bad_tracks_are_refused():
    with pytest.raises(ValueError):
        Track((0.0, 0.0), [(0,), (1,)])
    with pytest.raises(ValueError):
        Track((0.0,), [(0,)])
    with pytest.raises(ValueError):
        Track((0.0, 1.0), [(0,), (1,)], "cubic")


def test_sampling_puts_frames_on_both_ends():
    assert sample_times(1.0, 3.0, 5) == [1.0, 1.5, 2.0, 2.5, 3.0]
    assert frames_for((0.0, 3.5), 2.0) == 8  # a frame every half second, both ends included
