"""A floor-length gown: fitted bodice, belted waist, flared skirt hanging in folds (the paper's 100k-triangle dress)."""

import numpy as np

from glintview.geometry import generator
from glintview.geometry.mesh import Mesh, grid, merge


def _smoothstep(e0: float, e1: float, x):
    u = np.clip((x - e0) / (e1 - e0), 0.0, 1.0)
    return u * u * (3.0 - 2.0 * u)


@generator("dress")
def dress(
    height: float = 2.0,
    hem_radius: float = 0.8,
    folds: int = 12,
    fold_depth: float = 0.06,
    around: int = 400,
    down: int = 120,
) -> Mesh:
    """A strapless gown standing on z = 0, ``height`` tall, centred on the z axis.

    The skirt flares from the waist to a hem of radius ``hem_radius`` and hangs
    in ``folds`` main folds (integer) whose depth grows to ``fold_depth`` at the
    hem; the bodice has an elliptical, body-like cross-section; a belt rings
    the waist. ``around`` x ``down`` quads for the gown (96,000 triangles by
    default) plus 4,000 for the belt. u runs around the body (clockwise seen
    from above) and v down from the neckline, both in world units measured
    along the cloth.
    """
    H = float(height)
    z_waist, z_hip, z_bust = 0.70 * H, 0.60 * H, 0.90 * H
    r_waist, r_bust = 0.075 * H, 0.1 * H
    depth_ratio = 0.78  # front-to-back over side-to-side, above the hips
    k = int(folds)

    def profile(z):
        """Mean radius of the cloth at height z (the x semi-axis of the section)."""
        drop = np.clip((z_waist - z) / z_waist, 0.0, 1.0)
        skirt = (hem_radius - r_waist) * drop**1.7
        hips = 0.018 * H * np.exp(-(((z - z_hip) / (0.06 * H)) ** 2))
        bust = (r_bust - r_waist) * np.exp(-(((z - z_bust) / (0.08 * H)) ** 2))
        return r_waist + skirt + hips + bust

    # Rows spaced by arc length along the profile, so the steep flare of the
    # skirt gets as many rows per metre of cloth as the near-vertical bodice.
    zs = np.linspace(H, 0.0, 4097)
    seg = np.hypot(np.diff(zs), np.diff(profile(zs)))
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    cloth_length = float(arc[-1])
    u_length = 2.0 * np.pi * float(profile(0.5 * z_waist))

    def fold(theta, z):
        # Integer angular frequencies keep the seam closed; the small phase
        # drift with depth keeps the folds from being perfectly vertical.
        drift = 0.35 * (1.0 - z / z_waist)
        main = np.sin(k * theta + 0.8 * np.sin(2.0 * theta + 0.5) + drift)
        detail = 0.3 * np.sin((k + 5) * theta + 1.3 - 0.6 * drift) + 0.15 * np.sin(3.0 * theta + 2.1)
        return (0.7 + 0.3 * np.sin(5.0 * theta + 0.4)) * main + detail

    def gown(s, t):
        # Clockwise seen from above with t running down: cross(d/ds, d/dt)
        # then points out of the body, and v can run down the cloth.
        theta = -2.0 * np.pi * s
        z = np.interp(t * cloth_length, arc, zs)
        depth = fold_depth * np.clip((z_waist - z) / z_waist, 0.0, 1.0) ** 1.2
        f = fold(theta, z)
        r = profile(z) + depth * f
        # Bodies are shallower front to back than side to side; the skirt
        # falls back to round below the hips.
        ellipse = depth_ratio + (1.0 - depth_ratio) * (1.0 - _smoothstep(0.3 * H, z_hip, z))
        # Fold crests lift the hem a little off the floor, as cloth does.
        lift = 0.01 * H * np.clip(1.0 + f, 0.0, None) * np.clip(1.0 - z / (0.12 * H), 0.0, 1.0) ** 2
        return np.stack([r * np.cos(theta), ellipse * r * np.sin(theta), z + lift], axis=-1)

    body = grid(int(around), int(down), gown, uv_scale=(u_length, cloth_length))

    # The belt: a flat band of superelliptic section following the waist,
    # run clockwise like the gown so that +u goes the same way round on both.
    e_w = depth_ratio
    band_r, band_h, band_c = 0.006 * H, 0.02 * H, r_waist + 0.003 * H

    def belt(s, t):
        theta = -2.0 * np.pi * s
        psi = 2.0 * np.pi * t
        c, w = np.cos(theta), np.sin(theta)
        out = np.stack([e_w * c, w], axis=-1)
        out /= np.linalg.norm(out, axis=-1, keepdims=True)
        cp, sp = np.cos(psi), np.sin(psi)
        radial = band_r * np.sign(cp) * np.abs(cp) ** 0.5
        vertical = -band_h * np.sign(sp) * np.abs(sp) ** 0.5
        x = band_c * c + radial * out[..., 0]
        y = e_w * band_c * w + radial * out[..., 1]
        return np.stack([x, y, z_waist + vertical], axis=-1)

    perimeter = 4.0 * (band_r + band_h)
    sash = grid(125, 16, belt, uv_scale=(2.0 * np.pi * band_c, perimeter))
    return merge([body, sash])
