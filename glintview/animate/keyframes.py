"""Keyframe tracks: values at key times, interpolated linearly or by Catmull-Rom between them.

Catmull-Rom here is the non-uniform (Barry-Goldman) form with the key times
as knots, so unevenly spaced keys keep their timing, and the curve passes
through every key exactly. At the ends a phantom key is reflected through
the last one (P_-1 = 2 P_0 - P_1 at t_-1 = 2 t_0 - t_1). No GL here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

INTERPOLATIONS = ("linear", "catmull-rom")


@dataclass(frozen=True)
class Track:
    times: tuple[float, ...]  # strictly increasing
    values: np.ndarray  # (K, D) float64
    interpolation: str = "catmull-rom"

    def __post_init__(self):
        if self.interpolation not in INTERPOLATIONS:
            raise ValueError(f"interpolation {self.interpolation!r}: expected one of {INTERPOLATIONS}")
        if len(self.times) < 2 or any(b <= a for a, b in zip(self.times, self.times[1:])):
            raise ValueError("a track needs two or more keys at strictly increasing times")
        object.__setattr__(self, "values", np.asarray(self.values, dtype=np.float64).reshape(len(self.times), -1))

    @property
    def span(self) -> tuple[float, float]:
        return self.times[0], self.times[-1]

    def at(self, t: float) -> np.ndarray:
        """The value at time ``t`` (clamped to the keys' span)."""
        ts, p = self.times, self.values
        t = min(max(float(t), ts[0]), ts[-1])
        i = int(np.searchsorted(ts, t, side="right")) - 1
        i = min(max(i, 0), len(ts) - 2)
        t1, t2 = ts[i], ts[i + 1]
        p1, p2 = p[i], p[i + 1]
        if self.interpolation == "linear":
            u = (t - t1) / (t2 - t1)
            return (1.0 - u) * p1 + u * p2
        if i > 0:
            t0, p0 = ts[i - 1], p[i - 1]
        else:
            t0, p0 = 2.0 * t1 - t2, 2.0 * p1 - p2
        if i + 2 < len(ts):
            t3, p3 = ts[i + 2], p[i + 2]
        else:
            t3, p3 = 2.0 * t2 - t1, 2.0 * p2 - p1

        def lerp(a, b, ta, tb):
            return ((tb - t) * a + (t - ta) * b) / (tb - ta)

        a1, a2, a3 = lerp(p0, p1, t0, t1), lerp(p1, p2, t1, t2), lerp(p2, p3, t2, t3)
        b1, b2 = lerp(a1, a2, t0, t2), lerp(a2, a3, t1, t3)
        return lerp(b1, b2, t1, t2)


def sample_times(start: float, end: float, frames: int) -> list[float]:
    """``frames`` times spread evenly from ``start`` to ``end``, both included."""
    if frames < 2:
        return [start]
    return [start + (end - start) * i / (frames - 1) for i in range(frames)]


def frames_for(span: tuple[float, float], fps: float) -> int:
    """Frames that show a span of key time at ``fps`` with a frame on both ends: span x fps + 1."""
    return max(2, int(round((span[1] - span[0]) * fps)) + 1)
