"""When to render, and at what internal resolution.

On a software rasterizer (llvmpipe) a full-resolution frame of the glint
shader takes tens to hundreds of milliseconds, so while the user drags (a
slider, the camera, the divider) the viewer renders at a reduced internal
resolution chosen to fit a frame budget, and once input has been idle for
``idle_s`` it renders once more at full resolution ("refines"). An image
that has not changed is not rendered again unless ``continuous`` is on,
which it is by default on a hardware GPU (live timings every frame). No GL.
"""

from __future__ import annotations

import math

QUICK_S = 0.03  # after a quick (coarse) image, refine this soon


class Refiner:
    def __init__(self, software: bool, full_scale: float = 1.0, budget_ms: float = 40.0, idle_s: float = 0.3,
                 min_scale: float = 0.125, continuous: bool | None = None):
        self.software = software
        self.full_scale = full_scale
        self.budget_ms = budget_ms
        self.idle_s = idle_s
        self.min_scale = min(min_scale, full_scale)
        self.continuous = (not software) if continuous is None else continuous
        self.coarse = False  # the image shown is a reduced-resolution one that awaits refinement
        self.scale = full_scale  # of the image shown
        self._ms_per_pixel: float | None = None
        self._last_activity = -math.inf

    def decide(self, now: float, dirty: bool, interacting: bool, full_pixels: int, quick: bool = False) -> float | None:
        """The internal scale to render this frame at, or None for no render.

        ``interacting``: the user is dragging or scrolling this frame; input
        counts as busy for ``idle_s`` after the last such frame. ``quick``: a
        change with no hand on the controls (a shader reload): a fast coarse
        image now, refined a moment (``QUICK_S``) later.
        """
        if interacting:
            self._last_activity = now
        elif quick:
            self._last_activity = max(self._last_activity, now - self.idle_s + QUICK_S)
        busy = now - self._last_activity < self.idle_s
        if dirty or self.continuous:
            if self.software and busy:
                s = self.drag_scale(full_pixels)
                if s < self.full_scale:
                    self.coarse = True
                    return s
            self.coarse = False
            return self.full_scale
        if self.coarse and not busy:
            self.coarse = False
            return self.full_scale
        return None

    def drag_scale(self, full_pixels: int) -> float:
        """A scale whose predicted frame time fits the budget, in steps of 1/16."""
        if self._ms_per_pixel is None:
            return max(self.min_scale, self.full_scale * 0.5)
        full_ms = self._ms_per_pixel * full_pixels * self.full_scale ** 2
        if full_ms <= self.budget_ms:
            return self.full_scale
        s = self.full_scale * math.sqrt(self.budget_ms / full_ms)
        s = math.floor(s * 16.0) / 16.0
        return min(self.full_scale, max(self.min_scale, s))

    def note(self, scale: float, pixels: int, ms: float) -> None:
        """A render of ``pixels`` pixels took ``ms``: update the cost model (running mean)."""
        self.scale = scale
        if pixels <= 0 or ms <= 0:
            return
        sample = ms / pixels
        self._ms_per_pixel = sample if self._ms_per_pixel is None else 0.7 * self._ms_per_pixel + 0.3 * sample

    @property
    def pending(self) -> bool:
        """A coarse image is on screen and a refined one will follow."""
        return self.coarse

    def status(self) -> str:
        """What the panel says about resolution."""
        if not self.software:
            every = "every frame" if self.continuous else "on change"
            return f"hardware renderer: internal resolution {self.full_scale:.0%}, rendered {every}"
        if self.coarse:
            return f"software renderer: drawing at {self.scale:.0%} while you drag; refines when idle"
        return f"software renderer: refined (internal resolution {self.full_scale:.0%}); drags draw coarser"
