"""The progress line of a sequence: frames done, time so far, time left.

On a terminal the line is rewritten in place (carriage return); otherwise
(a log, a pipe) a line is printed at every tenth of the sequence. The
viewer shows :meth:`FrameProgress.line` in its panel instead of printing.
"""

from __future__ import annotations

import sys
import time


def _duration(s: float) -> str:
    if s < 60:
        return f"{s:.0f} s" if s >= 10 else f"{s:.1f} s"
    m, s = divmod(int(round(s)), 60)
    return f"{m} min {s:02d} s" if m < 60 else f"{m // 60} h {m % 60:02d} min"


class FrameProgress:
    def __init__(self, total: int | None, stream=None, enabled: bool = True, label: str = "frame", clock=time.monotonic):
        self.total = total  # None: open-ended (the viewer records until stopped)
        self.done = 0
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self.tty = enabled and hasattr(self.stream, "isatty") and self.stream.isatty()
        self.label = label
        self.clock = clock
        self.t0 = clock()
        self._tenth = -1
        self._shown = False

    def elapsed(self) -> float:
        return self.clock() - self.t0

    def left(self) -> float | None:
        """Seconds left at the mean rate so far; None before the first frame or without a total."""
        if not self.total or self.done == 0:
            return None
        return self.elapsed() / self.done * (self.total - self.done)

    def line(self) -> str:
        el = self.elapsed()
        if self.total:
            left = self.left()
            rest = f", about {_duration(left)} left" if left is not None and self.done < self.total else ""
            return (f"{self.label} {self.done}/{self.total} ({100 * self.done / self.total:3.0f}%), "
                    f"{_duration(el)}{rest}")
        return f"{self.label} {self.done}, {_duration(el)}"

    def update(self, done: int) -> None:
        self.done = done
        if not self.enabled:
            return
        if self.tty:
            print("\r" + self.line() + "   ", end="", file=self.stream, flush=True)
            self._shown = True
            return
        tenth = int(10 * done / self.total) if self.total else done // 10
        if tenth != self._tenth:
            self._tenth = tenth
            print(self.line(), file=self.stream, flush=True)

    def close(self) -> None:
        if self.tty and self._shown:
            print(file=self.stream, flush=True)
            self._shown = False
