"""Snow-covered terrain: a heightfield of wind-blown drifts (the paper's 32k-triangle snow scene)."""

import numpy as np

from glintview.geometry import generator
from glintview.geometry.mesh import Mesh, grid


def _value_noise(x: np.ndarray, y: np.ndarray, lattice: np.ndarray) -> np.ndarray:
    """Value noise in [0, 1] at lattice coordinates (x, y) >= 0."""
    i = np.floor(x).astype(np.intp)
    j = np.floor(y).astype(np.intp)
    fx, fy = x - i, y - j
    # Quintic fade: C2 across cell borders, so the finite-difference normals
    # of the heightfield show no creases along the lattice lines.
    fx = fx * fx * fx * (fx * (fx * 6.0 - 15.0) + 10.0)
    fy = fy * fy * fy * (fy * (fy * 6.0 - 15.0) + 10.0)
    v00, v10 = lattice[j, i], lattice[j, i + 1]
    v01, v11 = lattice[j + 1, i], lattice[j + 1, i + 1]
    bottom = v00 + (v10 - v00) * fx
    top = v01 + (v11 - v01) * fx
    return bottom + (top - bottom) * fy


@generator("terrain")
def terrain(
    size: float = 20.0,
    resolution: int = 126,
    height: float = 3.0,
    seed: int = 7,
    octaves: int = 4,
    wind: float = 0.6,
) -> Mesh:
    """A square snowfield of ``size`` x ``size`` world units centred on the origin.

    Heights run from 0 to ``height``: rolling fractal value noise (``octaves``
    octaves from a numpy RNG seeded with ``seed``, so every build is the same)
    stretched into drifts lying across the wind blowing at angle ``wind``
    (radians from +x), plus rounded wind-carved crests. ``resolution`` quads a
    side, 2 * resolution**2 triangles (31,752 by default). u runs along +x and
    v along +y, one unit per world unit.
    """
    resolution = int(resolution)
    rng = np.random.default_rng(int(seed))

    def surface(s, t):
        x = (s - 0.5) * size
        y = (t - 0.5) * size
        c, w = np.cos(wind), np.sin(wind)
        # Drifts are long ridges across the wind: stretch the noise along the
        # across-wind axis so features there are wider than along the wind.
        along = x * c + y * w
        across = -x * w + y * c
        along = along - along.min()
        across = across - across.min()
        smooth = np.zeros_like(x)
        crests = np.zeros_like(x)
        # The finest octave stays a few grid cells wide, so no feature aliases.
        amp, freq, total = 1.0, 0.11, 0.0
        for octave in range(int(octaves)):
            fu, fv = freq, freq * 0.45
            lattice = rng.random((int(across.max() * fv) + 3, int(along.max() * fu) + 3))
            n = _value_noise(along * fu, across * fv, lattice)
            smooth += amp * n
            # Ridges along the n = 1/2 contours: the drift crests and sastrugi
            # wind leaves on snow. (1 - (2n - 1)^2)^2 rather than the usual
            # 1 - |2n - 1|: its crests are rounded, where the usual creases
            # would alias into zigzag highlights on a 32k-triangle grid.
            if octave >= 1:
                crests += amp * (1.0 - (2.0 * n - 1.0) ** 2) ** 2
            total += amp
            amp *= 0.47
            freq *= 2.03
        h = smooth / total + 0.35 * crests / total
        # A gentle overall slope so the field reads as a hillside at grazing views.
        h += 0.25 * (t - 0.5)
        h = (h - h.min()) / max(float(h.max() - h.min()), 1e-12)
        return np.stack([x, y, h * height], axis=-1)

    return grid(resolution, resolution, surface, uv_scale=(size, size))
