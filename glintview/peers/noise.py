"""Deliot & Belcour 2023's slope-space noise texture (paper section 4.3; the authors' noise map).

A ``size`` x ``size`` grid of independent pairs (u, g): u uniform in (0, 1)
(the gate of a cell's first reflecting microfacet), g standard normal (the
count beyond it). A texel holds the pairs of its own slope cell and of the
cells one step further in y, in x and in both, in that order (the code's
"00, 01, 10, 11"), so that one fetch gives the four corners the shader
interpolates bilinearly across the slope cell, wrapping at the edges.

Each corner is packed into one uint32, u in the high 16 bits as
``u = (q + 0.5) / 65536`` and g in the low 16 bits as ``g = (q - 32768) / 4096``
(16-bit fixed point over [-8, 8)). The published map packs two half floats
per channel of a float texture; the fixed point needs no half-float
unpacking (GLSL 4.20) and keeps 16 bits per value. The pairs come from
numpy's generator (the published map: other numbers, the same law).
"""

from __future__ import annotations

from statistics import NormalDist

import numpy as np

VERSION = 1
G_SCALE = 4096.0  # fixed-point steps per unit of the normal deviate


def pairs(size: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """The quantised (u, g) of every slope cell, each (size, size) uint32 (row = y, column = x)."""
    rng = np.random.default_rng(seed)
    qu = rng.integers(0, 65536, size=(size, size), dtype=np.uint32)
    v = (rng.integers(0, 65536, size=(size, size)).astype(np.float64) + 0.5) / 65536.0
    z = np.vectorize(NormalDist().inv_cdf)(v)  # the standard library's quantile: no scipy at run time
    qg = np.clip(np.rint(z * G_SCALE) + 32768, 0, 65535).astype(np.uint32)
    return qu, qg


def unpack(texel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(u, g) of packed values (the shader's arithmetic)."""
    texel = np.asarray(texel, dtype=np.uint32)
    u = ((texel >> 16).astype(np.float64) + 0.5) / 65536.0
    g = ((texel & 0xFFFF).astype(np.float64) - 32768.0) / G_SCALE
    return u, g


def generate(size: int = 64, seed: int = 2023) -> np.ndarray:
    """The noise texture, (size, size, 4) uint32 (see the module's doc)."""
    if size < 2:
        raise ValueError(f"noise: size={size} must be at least 2")
    qu, qg = pairs(size, seed)
    packed = (qu << 16) | qg
    corners = [np.roll(packed, (-dy, -dx), axis=(0, 1)) for dx, dy in ((0, 0), (0, 1), (1, 0), (1, 1))]
    return np.stack(corners, axis=-1).astype(np.uint32)
