"""A car: a rounded, finely grooved body on four wheels (the paper's 570k-triangle car).

The grooves are shallow channels running the length of the body, the kind of
surface brushed or scratched paint glints along; the body's tangents (+u) run
along its length so anisotropic glints follow them.
"""

import numpy as np

from glintview.geometry import generator
from glintview.geometry.mesh import Mesh, from_arrays, grid, merge


def _spow(x, e):
    """Signed power: the superellipse's |x|^e keeping the sign of x."""
    return np.sign(x) * np.abs(x) ** e


def _arc_length_table(e: float, aspect: float, samples: int = 4096):
    """(sigma, beta): the angle beta of a superellipse at arc-length fraction sigma.

    The angle parametrisation crowds points into the rounded corners and
    leaves the flat faces sparse; grooves and vertices spaced evenly along
    the outline need the arc-length one.
    """
    beta = np.linspace(0.0, 2.0 * np.pi, samples)
    y, z = _spow(np.cos(beta), e), aspect * _spow(np.sin(beta), e)
    seg = np.hypot(np.diff(y), np.diff(z))
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    return arc / arc[-1], beta


def _disc(center, normal, radius: float, n_around: int, n_rings: int) -> Mesh:
    """A flat disc facing ``normal``: a centre fan and rings, no degenerate triangles."""
    n = np.asarray(normal, dtype=np.float64)
    n /= np.linalg.norm(n)
    e1 = np.cross([0.0, 0.0, 1.0] if abs(n[2]) < 0.9 else [1.0, 0.0, 0.0], n)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)  # so that e1 x e2 = n: angle increases counter-clockwise seen from n
    phi = np.linspace(0.0, 2.0 * np.pi, n_around, endpoint=False)
    r = radius * np.arange(1, n_rings + 1) / n_rings
    local = np.stack(np.broadcast_arrays(r[:, None] * np.cos(phi), r[:, None] * np.sin(phi)), -1).reshape(-1, 2)
    local = np.vstack([[0.0, 0.0], local])
    positions = np.asarray(center) + local[:, :1] * e1 + local[:, 1:] * e2
    ring = 1 + np.arange(n_rings)[:, None] * n_around + np.arange(n_around)
    nxt = np.roll(ring, -1, axis=1)
    fan = np.stack([np.zeros(n_around, dtype=np.int64), ring[0], nxt[0]], -1)
    a, b, c, d = ring[:-1], nxt[:-1], ring[1:], nxt[1:]
    quads = np.concatenate([np.stack([a, c, d], -1).reshape(-1, 3), np.stack([a, d, b], -1).reshape(-1, 3)])
    count = positions.shape[0]
    normals, tangents = np.tile(n, (count, 1)), np.tile(e1, (count, 1))
    return from_arrays(positions, normals, tangents, local + radius, np.vstack([fan, quads]))


def _tip_cap(body: Mesh, nu: int, nv: int, column: int, tip, normal, tip_at_start: bool) -> Mesh:
    """Close the end ring of grid column ``column`` with a fan to the point ``tip``.

    ``tip_at_start``: the tip lies on the -s side of the ring (column 0), which
    decides the winding that matches the grid's.
    """
    ring = np.arange(nv + 1) * (nu + 1) + column
    positions = np.vstack([tip, body.positions[ring]])
    normals = np.vstack([normal, body.normals[ring]])
    tangents = np.vstack([[0.0, 1.0, 0.0], body.tangents[ring]])
    uvs = np.vstack([[body.uvs[ring[0], 0], 0.5 * body.uvs[ring[-1], 1]], body.uvs[ring]])
    j = np.arange(1, nv + 1)
    apex = np.zeros(nv, dtype=np.int64)
    tris = np.stack([apex, j, j + 1] if tip_at_start else [apex, j + 1, j], -1)
    return from_arrays(positions, normals, tangents, uvs, tris)


@generator("car")
def car(
    length: float = 4.2,
    width: float = 1.8,
    height: float = 1.4,
    grooves: int = 90,
    groove_depth: float = 0.003,
    along: int = 367,
    around: int = 720,
    wheel_radius: float = 0.36,
) -> Mesh:
    """A car ``length`` x ``width`` x ``height`` world units, nose to +x, standing on z = 0.

    The body is a superellipsoid-like hull (boxy sections, rounded ends) with a
    cabin rising over its rear middle and tumblehome narrowing the cabin; its
    surface carries ``grooves`` lengthwise channels spaced evenly around the
    section, ``groove_depth`` deep. ``along`` x ``around`` quads for the body
    (528,480 triangles by default) with fans closing nose and tail; four wheels
    of radius ``wheel_radius``, each a tyre (a torus of superelliptic section)
    and a flat hubcap, bring the default total to 571,392. u runs along the
    body (world units), v around its section.
    """
    a = 0.5 * length
    hw = 0.5 * width
    z_center = 0.45 * height
    body_half = 0.23 * height
    cabin_height = height - z_center - body_half
    e_section, n_length = 0.5, 3.0
    sigma_table, beta_table = _arc_length_table(e_section, 0.45)
    # Keep the end rings just short of the tips: the fans close the rest.
    s0 = 0.5 / along

    def base(s, t):
        xi = -np.cos(np.pi * (s0 + (1.0 - 2.0 * s0) * s))
        w = np.clip(1.0 - np.abs(xi) ** n_length, 0.0, 1.0) ** (1.0 / n_length)
        beta = np.interp(np.mod(t, 1.0), sigma_table, beta_table)
        cy = _spow(np.cos(beta), e_section)
        # -sin: the section runs clockwise seen from +x, so cross(d/ds, d/dt) points out.
        sz = -_spow(np.sin(beta), e_section)
        cabin = cabin_height * np.exp(-(((xi + 0.15) / 0.42) ** 4))
        upper = np.maximum(sz, 0.0) ** 2
        y = hw * w * cy * (1.0 - 0.3 * (cabin / cabin_height) * upper)
        # The hood sits lower than the boot, and the underside rises towards the nose.
        z = z_center + body_half * (1.0 - 0.15 * xi) * w * sz + cabin * w * upper
        return np.stack([a * xi, y, z], axis=-1), w

    def surface(s, t):
        p, w = base(s, t)
        h = 1e-5
        dps = base(s + h, t)[0] - base(s - h, t)[0]
        dpt = base(s, t + h)[0] - base(s, t - h)[0]
        n = np.cross(dps, dpt)
        n /= np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-30)
        # Channels cut along the normal of the smooth hull; they fade out where
        # the hull closes in at nose and tail instead of bunching into spikes.
        g = (0.5 + 0.5 * np.cos(2.0 * np.pi * int(grooves) * t)) ** 2
        return p - (groove_depth * w * g)[..., None] * n

    nu, nv = int(along), int(around)
    # v in world units around the middle section, where the body is largest.
    outline = base(np.full(1025, 0.5), np.linspace(0.0, 1.0, 1025))[0]
    perimeter = float(np.linalg.norm(np.diff(outline, axis=0), axis=1).sum())
    body = grid(nu, nv, surface, uv_scale=(length, perimeter))
    nose = _tip_cap(body, nu, nv, nu, [a, 0.0, z_center], [1.0, 0.0, 0.0], tip_at_start=False)
    tail = _tip_cap(body, nu, nv, 0, [-a, 0.0, z_center], [-1.0, 0.0, 0.0], tip_at_start=True)

    parts = [body, nose, tail]
    tyre_r, tyre_w = 0.28 * wheel_radius, 0.33 * wheel_radius
    ring_r = wheel_radius - tyre_r
    for xw in (-0.62 * a, 0.62 * a):
        for side in (-1.0, 1.0):
            center = np.array([xw, side * (hw - tyre_w), wheel_radius])

            def tyre(s, t, center=center):
                phi = 2.0 * np.pi * s
                psi = 2.0 * np.pi * t
                radial = ring_r + tyre_r * _spow(np.cos(psi), 0.6)
                # -sin as for the body: keeps the tyre's normals pointing out.
                axial = -tyre_w * _spow(np.sin(psi), 0.6)
                return np.stack([radial * np.cos(phi), axial, radial * np.sin(phi)], axis=-1) + center

            parts.append(grid(128, 32, tyre, uv_scale=(2.0 * np.pi * wheel_radius, 4.0 * (tyre_r + tyre_w))))
            hub = center + np.array([0.0, side * 0.6 * tyre_w, 0.0])
            parts.append(_disc(hub, [0.0, side, 0.0], ring_r + 0.3 * tyre_r, 128, 9))
    return merge(parts)
