"""The flicker ratio as a picture: per pixel and pooled over blocks (docs/accuracy.md section 4).

For frames of the probe's X = D~ / D_g whose footprints move so that
successive ones share all but the fraction ``delta`` of their area, the
exact model expects ``E[(X_t - X_t+1)^2] = 2 delta Var(X)``. The map is
each pixel's mean squared frame-to-frame change over that expectation,
``Var(X)`` being the method's own variance over all pixels and frames (as
in :func:`glintview.stability.flicker_ratio`, so the mean of the map over
whole blocks is the flicker ratio). Exact model: 1 everywhere; a method that
reseeds per pixel: about 1 / delta; below 1: the sparkle moves less than it
should. One pixel's value rests on F - 1 differences and is noisy; the
block map pools ``block`` x ``block`` pixels (the ruler's jackknife blocks).

:func:`write_flicker_map` draws maps as a colour-mapped PNG with a colour
bar (matplotlib), one row per method: the per-pixel map and the block map.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from glintview import stability
from glintview.output import atomic_write_bytes

RANGE = (1.0 / 8.0, 8.0)  # the colour scale (log): 1 in the middle


@dataclass(frozen=True)
class FlickerMap:
    pixel: np.ndarray  # (H, W): mean squared change over 2 delta var(X)
    block: np.ndarray  # (H // b, W // b): the same pooled over b x b pixels
    block_size: int
    delta: float
    pooled: stability.Flicker  # the flicker ratio of the whole sequence, with its jackknife SE

    @property
    def mean(self) -> float:
        return float(np.mean(self.block)) if self.block.size else math.nan


def flicker_map(frames, delta: float, block: int = stability.BLOCK) -> FlickerMap:
    x = np.asarray(frames, dtype=np.float64)
    pooled = stability.flicker_ratio(x, delta, block)  # checks the shape and delta
    x = np.where(np.isfinite(x), x, 0.0)
    expected = 2.0 * delta * pooled.variance
    msd = np.mean(np.diff(x, axis=0) ** 2, axis=0)
    pixel = msd / expected if expected > 1e-300 else np.full(msd.shape, math.nan)
    h, w = pixel.shape
    b = block if h >= block and w >= block else min(h, w)
    bh, bw = h // b, w // b
    blocks = pixel[: bh * b, : bw * b].reshape(bh, b, bw, b).mean(axis=(1, 3))
    return FlickerMap(pixel=pixel, block=blocks, block_size=b, delta=delta, pooled=pooled)


def figure_png(maps: Sequence[tuple[str, FlickerMap]], title: str = "") -> bytes:
    """The maps as a PNG: a row per (name, map), per pixel and per block, one log colour scale and bar."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    norm = LogNorm(*RANGE)
    cmap = plt.get_cmap("RdBu_r").with_extremes(bad="#555555")
    rows = len(maps)
    fig, axes = plt.subplots(rows, 2, figsize=(7.4, 3.1 * rows + (0.5 if title else 0.2)), squeeze=False,
                             layout="constrained")
    im = None
    for r, (name, m) in enumerate(maps):
        f = m.pooled
        se = f" ± {f.se:.2f}" if math.isfinite(f.se) else ""
        for c, (data, what) in enumerate(((m.pixel, "per pixel"), (m.block, f"pooled over {m.block_size}x{m.block_size} px"))):
            ax = axes[r][c]
            im = ax.imshow(np.clip(data, *RANGE), cmap=cmap, norm=norm, interpolation="nearest")
            ax.set_xticks([])
            ax.set_yticks([])
            ax.set_title(f"{name}: {what}" if c == 0 else f"{what}; ratio {f.ratio:.2f}{se}", fontsize=9)
    ticks = [1 / 8, 1 / 4, 1 / 2, 1, 2, 4, 8]
    bar = fig.colorbar(im, ax=axes, ticks=ticks, shrink=0.9)
    bar.ax.minorticks_off()
    bar.set_ticks(ticks, labels=["1/8", "1/4", "1/2", "1", "2", "4", "8"])
    delta = maps[0][1].delta
    bar.set_label(f"flicker ratio: exact model 1, per-pixel reseeding 1/delta = {1 / delta:.2f}", fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return buf.getvalue()


def write_flicker_map(path, maps: Sequence[tuple[str, FlickerMap]], title: str = "") -> Path:
    return atomic_write_bytes(path, figure_png(maps, title))
