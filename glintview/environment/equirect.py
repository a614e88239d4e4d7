"""The equirectangular convention shared by the host and shaders/lib/environment.glsl.

World: right-handed, +z up. A direction ``d = (sin t cos p, sin t sin p, cos t)``
(t the polar angle from +z, p the azimuth from +x toward +y) is stored at

    u = (1 - p / pi) / 2  (mod 1),    v = t / pi,

u the column coordinate (0 the left edge, texel x at ``(x + 0.5) / W``) and
v the row coordinate (0 the top row, +z; 1 the bottom row, -z). So the image's
centre column faces world +x, its left and right edges -x, the column at
u = 3/4 faces -y and u = 1/4 faces +y: seen from inside the sphere, with +z
up, the image is not mirrored (turning right, clockwise from above, moves
right in the image), as panoramas are shot. ``environment.rotation`` R
(degrees about +z, counter-clockwise from above) turns the environment: what
the file shows at azimuth p appears in the world at p + R; a lookup of world
direction d reads the map at d turned by -R.
"""

from __future__ import annotations

import numpy as np

from glintview.images import _separable, area_weights


def row_edges(h: int) -> np.ndarray:
    """cos(t) at the h + 1 row edges, top (+1) to bottom (-1)."""
    return np.cos(np.linspace(0.0, np.pi, h + 1))


def azimuth_edges(w: int) -> np.ndarray:
    """Azimuth p at the w + 1 column edges (decreasing: p = pi (1 - 2u))."""
    return np.pi * (1.0 - 2.0 * np.arange(w + 1) / w)


def centres(h: int, w: int) -> tuple[np.ndarray, np.ndarray]:
    """Polar angle per row and azimuth per column at the texel centres."""
    t = np.pi * (np.arange(h) + 0.5) / h
    p = np.pi * (1.0 - 2.0 * (np.arange(w) + 0.5) / w)
    return t, p


def directions(h: int, w: int) -> np.ndarray:
    """(h, w, 3) unit directions at the texel centres."""
    t, p = centres(h, w)
    st = np.sin(t)[:, None]
    return np.stack([st * np.cos(p)[None, :], st * np.sin(p)[None, :], np.cos(t)[:, None] * np.ones((1, w))], axis=-1)


def solid_angles(h: int, w: int) -> np.ndarray:
    """(h,) exact solid angle of one texel of each row: (2 pi / w) (cos t_top - cos t_bottom); they sum to 4 pi."""
    c = row_edges(h)
    return (2.0 * np.pi / w) * (c[:-1] - c[1:])


def uv(d: np.ndarray) -> np.ndarray:
    """The (u, v) of unit directions ``d`` (..., 3)."""
    d = np.asarray(d, dtype=np.float64)
    p = np.arctan2(d[..., 1], d[..., 0])
    t = np.arccos(np.clip(d[..., 2], -1.0, 1.0))
    return np.stack([np.mod((1.0 - p / np.pi) / 2.0, 1.0), t / np.pi], axis=-1)


def resample(img: np.ndarray, h: int, w: int) -> np.ndarray:
    """The image at (h, w) by exact area averaging on the sphere: each new texel is the solid-angle
    weighted mean of the old texels it overlaps (rows weighted by overlap in cos t, columns by overlap in
    azimuth), so the mean radiance over the sphere is kept. Enlarging repeats texels (box)."""
    img = np.asarray(img, dtype=np.float64)
    H, W = img.shape[:2]
    if (H, W) == (h, w):
        return img
    ci, co = row_edges(H), row_edges(h)
    lo = np.maximum(co[1:, None], ci[None, 1:])  # cos decreases downward: overlap = min(top) - max(bottom)
    hi = np.minimum(co[:-1, None], ci[None, :-1])
    rows = np.clip(hi - lo, 0.0, None)
    rows /= rows.sum(axis=1, keepdims=True)
    cols = area_weights(W, w)
    return _separable(rows, img, cols)
