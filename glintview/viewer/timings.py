"""Live timings: per-pass line charts (implot) over the last few hundred renders, frame rate, CPU.

The samples are the renderer's own timer's (``glintview.timing``: wall
clock bracketed by ``ctx.finish()`` on a software rasterizer, GPU queries
otherwise), labelled with the timer's ``kind`` as the harness labels them.
:class:`FrameClock` measures the viewer's loop: frames per second and the
CPU time of Python and the UI outside GL work.
"""

from __future__ import annotations

import itertools
import statistics
import time
from collections import deque

import numpy as np

HISTORY = 300  # renders shown in the chart
PASS_COLOURS = {"depth": (0.35, 0.7, 1.0), "shade": (1.0, 0.55, 0.15), "tonemap": (0.55, 0.9, 0.45)}


def recent(samples, n: int = HISTORY) -> np.ndarray:
    """The last ``n`` entries of a deque as float64."""
    start = max(0, len(samples) - n)
    return np.fromiter(itertools.islice(samples, start, None), dtype=np.float64)


def middle(xs: np.ndarray) -> float:
    """The median of a non-empty array, by np.partition: a fifth of np.median's time on a few hundred values
    (1.8 against 10 us here), which the chart pays for six series at each refresh."""
    k = len(xs) // 2
    if len(xs) % 2:
        return float(np.partition(xs, k)[k])
    lo, hi = np.partition(xs, (k - 1, k))[k - 1:k + 1]
    return float(0.5 * (lo + hi))


def median(samples, n: int = HISTORY) -> float | None:
    xs = recent(samples, n)
    return middle(xs) if len(xs) else None


class FrameClock:
    """Frame rate of the loop and per-frame CPU figures (ms), over a window of recent frames."""

    def __init__(self, window: int = 120):
        self.intervals: deque[float] = deque(maxlen=window)
        self.cpu_ms: deque[float] = deque(maxlen=1000)  # Python + UI outside GL work, per frame
        self.gl_submit_ms: deque[float] = deque(maxlen=1000)  # the imgui draw-list submission (PyOpenGL calls)
        self._last: float | None = None
        self.renders: deque[float] = deque(maxlen=window)  # times of scene renders

    def tick(self, now: float | None = None) -> None:
        now = time.perf_counter() if now is None else now
        if self._last is not None:
            self.intervals.append(now - self._last)
        self._last = now

    def pause(self) -> None:
        """The loop slept for want of anything to do: that gap is not a frame interval."""
        self._last = None

    def rendered(self, now: float | None = None) -> None:
        self.renders.append(time.perf_counter() if now is None else now)

    @property
    def fps(self) -> float:
        if not self.intervals:
            return 0.0
        return len(self.intervals) / max(sum(self.intervals), 1e-9)

    @property
    def renders_per_s(self) -> float:
        if len(self.renders) < 2:
            return 0.0
        span = time.perf_counter() - self.renders[0]
        return (len(self.renders) - 1) / max(span, 1e-9) if span < 2.0 else 0.0

    def summary(self) -> dict:
        def stats(d):
            xs = list(d)
            if not xs:
                return None
            xs_sorted = sorted(xs)
            return {"median": statistics.median(xs), "p90": xs_sorted[int(0.9 * (len(xs) - 1))], "max": xs_sorted[-1],
                    "n": len(xs)}

        return {"fps": self.fps, "cpu_ms": stats(self.cpu_ms), "imgui_gl_submit_ms": stats(self.gl_submit_ms)}


class Chart:
    """The timings section, in three steps the panel times apart (``Panel.parts``: a slow frame's record
    says which): ``update`` (the series), ``draw_text`` (frame rate, CPU) and ``draw_plot`` (implot, and the
    medians under it).

    Its series and medians are rebuilt from the timers' samples when new samples arrived, at most once per
    ``refresh_s`` (or at once when the sides shown change): while a slider drags, a render lands on about
    every other frame, and a rebuild on each (six deques copied to arrays, six medians) made the chart the
    panel's costliest part, 0.343 ms a frame on average against 0.128 ms rebuilt at most four times a
    second (``python -m glintview.soak.viewer --rounds 300`` on llvmpipe; docs/reliability.md). Four
    refreshes a second read as live; between them the chart draws the arrays it already has.
    """

    def __init__(self, refresh_s: float = 0.25):
        self.refresh_s = refresh_s
        self._version = None  # the samples' version the series were built from
        self._sides: tuple = ()
        self._built_at = -float("inf")
        self._series: list[tuple[str, str, str, np.ndarray, np.ndarray]] = []  # label, side, pass, xs, ys
        self._lines: list[str] = []
        self._xs = np.arange(HISTORY, dtype=np.float64)  # the series' x: its first n for n samples
        self._cpu: float | None = None
        self._cpu_at = -float("inf")
        self.rebuilds = 0

    def update(self, timers: dict, now: float) -> bool:
        """Rebuild the series if the timers' samples changed (``changes``: a GPU query's result lands frames
        after its render) and the last rebuild is ``refresh_s`` old, or if the sides shown changed; True if
        it rebuilt."""
        sides = tuple(timers)
        version = sum(t.changes for t in timers.values())  # each only grows: any change moves the sum
        if version == self._version and sides == self._sides:
            return False
        if sides == self._sides and now - self._built_at < self.refresh_s:
            return False  # new samples, shown at the next refresh
        self._version, self._sides, self._built_at = version, sides, now
        self._rebuild(timers)
        self.rebuilds += 1
        return True

    def _rebuild(self, timers: dict) -> None:
        self._series, self._lines = [], []
        for side, timer in timers.items():
            meds = []
            for name in ("depth", "shade", "tonemap"):
                samples = timer.samples.get(name)
                if not samples:
                    continue
                ys = recent(samples)
                label = f"{name} {side}" if len(timers) > 1 else name
                self._series.append((label, side, name, self._xs[:len(ys)], ys))
                meds.append((name, middle(ys)))
            if meds:
                prefix = f"{side}: " if len(timers) > 1 else ""
                total = sum(m for _, m in meds)
                self._lines.append(prefix + "  ".join(f"{n} {m:.2f}" for n, m in meds) + f"  = {total:.2f} ms (median)")

    def draw_text(self, kind: str, renderer_name: str, clock: FrameClock, now: float) -> None:
        """The renderer, its timer's kind, the frame rate and the median CPU time per frame."""
        from imgui_bundle import imgui

        if now - self._cpu_at > self.refresh_s:
            self._cpu_at = now
            self._cpu = median(clock.cpu_ms, 120)
        imgui.push_text_wrap_pos(0.0)
        imgui.text_unformatted(renderer_name)
        imgui.text_disabled(f"timer: {kind}")
        imgui.pop_text_wrap_pos()
        imgui.text(f"UI {clock.fps:.1f} fps   renders {clock.renders_per_s:.1f}/s")
        if self._cpu is not None:
            imgui.same_line()
            imgui.text(f"  CPU {self._cpu:.2f} ms")
            if imgui.is_item_hovered():
                imgui.set_tooltip("median CPU time per frame of Python and the UI outside GL work\n"
                                  "(events, reload poll, panel, camera; not rendering, not the imgui draw calls)")

    def draw_plot(self, width: float) -> None:
        """The chart of the series ``update`` last built (one line per pass and side), and their medians."""
        from imgui_bundle import imgui, implot

        if not self._series:
            imgui.text_disabled("no renders timed yet")
            return
        if implot.begin_plot("##passes", imgui.ImVec2(width, 170.0), implot.Flags_.no_mouse_text):
            implot.setup_axes("render", "ms", implot.AxisFlags_.auto_fit, implot.AxisFlags_.auto_fit)
            implot.setup_legend(implot.Location_.north_west, 0)
            for label, side, name, xs, ys in self._series:
                spec = implot.Spec()
                r, g, b = PASS_COLOURS.get(name, (0.8, 0.8, 0.8))
                fade = 1.0 if side == "A" else 0.55
                spec.line_color = imgui.ImVec4(r * fade, g * fade, b * fade, 1.0)
                spec.line_weight = 1.5
                implot.plot_line(label, xs, ys, spec)
            implot.end_plot()
        imgui.push_text_wrap_pos(0.0)
        for line in self._lines:
            imgui.text_unformatted(line)
        imgui.pop_text_wrap_pos()
