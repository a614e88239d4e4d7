"""An arcaded courtyard after Crytek's Sponza atrium (the paper's 262k-triangle scene).

A paved floor, enclosing walls, and around a rectangular courtyard two storeys
of columns carrying round arches, with galleries behind them.
"""

import numpy as np

from glintview.geometry import generator
from glintview.geometry.mesh import Mesh, from_arrays, grid, merge

_Z = np.array([0.0, 0.0, 1.0])


def _rect(origin, edge_u, edge_v, nu: int, nv: int) -> Mesh:
    """A flat quad origin + s * edge_u + t * edge_v facing edge_u x edge_v, uv in world units."""
    o, eu, ev = (np.asarray(x, dtype=np.float64) for x in (origin, edge_u, edge_v))

    def surface(s, t):
        return o + s[..., None] * eu + t[..., None] * ev

    return grid(max(int(nu), 1), max(int(nv), 1), surface, uv_scale=(np.linalg.norm(eu), np.linalg.norm(ev)))


def _horizontal(origin, a, b, up: bool) -> Mesh:
    """A horizontal rectangle spanned by a and b from origin, facing up or down, about one quad per unit."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if (np.cross(a, b)[2] > 0) != up:
        a, b = b, a
    return _rect(origin, a, b, round(np.linalg.norm(a)), round(np.linalg.norm(b)))


def _box_sides(half_x: float, half_y: float, height: float, inward: bool) -> list[Mesh]:
    """The four vertical sides, z = 0 to height, of a centred box, facing in or out."""
    sides = []
    for axis, sign in ((0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0)):
        out = np.zeros(3)
        out[axis] = sign
        normal = -out if inward else out
        along = np.cross(_Z, normal)  # cross(along, z) = normal: the side faces along normal
        half_along = half_y if axis == 0 else half_x
        origin = out * (half_x if axis == 0 else half_y) - along * half_along
        sides.append(_rect(origin, 2.0 * half_along * along, height * _Z, 2.0 * half_along, height))
    return sides


def _ring(z: float, inner, outer, up: bool) -> list[Mesh]:
    """The horizontal frame between two centred rectangles (half sizes inner, outer) at height z."""
    (ix, iy), (ox, oy) = inner, outer
    strips = []
    for sign in (1.0, -1.0):
        strips.append(_horizontal([-ox, sign * iy, z], [2 * ox, 0, 0], [0, sign * (oy - iy), 0], up))
        strips.append(_horizontal([sign * ix, -iy, z], [sign * (ox - ix), 0, 0], [0, 2 * iy, 0], up))
    return strips


def _column(base, height: float, radius: float, n_around: int, n_up: int) -> Mesh:
    """A column: tapering shaft between a moulded base and a flared capital, closed at both ends."""
    base = np.asarray(base, dtype=np.float64)

    def surface(s, t):
        theta = 2.0 * np.pi * s
        # Rows crowd towards both ends, where the mouldings are; the shaft
        # between them is nearly straight and needs few.
        zeta = t - 0.8 * np.sin(2.0 * np.pi * t) / (2.0 * np.pi)
        r = radius * (
            1.0
            - 0.12 * zeta
            + 0.35 * np.exp(-(((zeta - 0.03) / 0.025) ** 2))
            + 0.15 * np.exp(-(((zeta - 0.09) / 0.015) ** 2))
            + 0.12 * np.exp(-(((zeta - 0.88) / 0.012) ** 2))
            + 0.6 * np.clip((zeta - 0.9) / 0.1, 0.0, 1.0) ** 2
        )
        return np.stack([r * np.cos(theta), r * np.sin(theta), height * zeta], axis=-1) + base

    shaft = grid(n_around, n_up, surface, uv_scale=(2.0 * np.pi * radius, height))
    # Flat ends: the capital is wider than the arch wall it carries and the
    # upper storey's bases overhang the gallery floor, so from the galleries,
    # from above and from below an open end would show the column hollow.
    lids = [shaft]
    for row, z, up in ((0, 0.0, False), (n_up, height, True)):
        rim = shaft.positions[row * (n_around + 1) : (row + 1) * (n_around + 1)]
        center = base + [0.0, 0.0, z]
        positions = np.vstack([center, rim])
        i = np.arange(1, n_around + 1)
        apex = np.zeros(n_around, dtype=np.int64)
        fan = np.stack([apex, i, i + 1] if up else [apex, i + 1, i], -1)
        count = positions.shape[0]
        lids.append(
            from_arrays(
                positions,
                np.tile([0.0, 0.0, 1.0 if up else -1.0], (count, 1)),
                np.tile([1.0, 0.0, 0.0], (count, 1)),
                positions[:, :2] - center[:2],
                fan,
            )
        )
    return merge(lids)


def _bay(
    center, facing, span: float, thickness: float, z_impost: float, z_top: float, n_arch: int, n_up: int
) -> list[Mesh]:
    """The wall over one round arch between two columns, ``span`` between their axes.

    ``center``: the point midway between the column axes (z ignored);
    ``facing``: the horizontal unit normal of the side facing the courtyard.
    Returns the two spandrel faces and the arch's soffit (intrados).
    """
    c = np.array([center[0], center[1], 0.0])
    m = np.asarray(facing, dtype=np.float64)
    # Running along d = z x m and up makes cross(d, z) = m: the face looks along m.
    d = np.cross(_Z, m)
    radius = 0.5 * span

    def spandrel(side):
        dd = d * side
        offset = m * side * 0.5 * thickness

        def surface(s, t):
            theta = np.pi * (1.0 - s)[..., None]
            arch = c + dd * radius * np.cos(theta) + _Z * (z_impost + radius * np.sin(theta))
            top = c + dd * radius * (2.0 * s[..., None] - 1.0) + _Z * z_top
            return arch + (top - arch) * t[..., None] + offset

        return grid(n_arch, n_up, surface, uv_scale=(span, z_top - z_impost))

    def soffit(s, t):
        theta = np.pi * (1.0 - s)[..., None]
        arch = c + d * radius * np.cos(theta) + _Z * (z_impost + radius * np.sin(theta))
        return arch + m * thickness * (t[..., None] - 0.5)

    return [spandrel(1.0), spandrel(-1.0), grid(n_arch, 2, soffit, uv_scale=(np.pi * radius, thickness))]


@generator("sponza")
def sponza(
    length: float = 30.0,
    width: float = 15.0,
    gallery: float = 2.5,
    storey: float = 5.5,
    bays_long: int = 10,
    bays_short: int = 4,
    column_radius: float = 0.28,
    detail: int = 40,
) -> Mesh:
    """A ``length`` x ``width`` courtyard building, floor at z = 0, centred on the origin.

    Walls enclose the floor; inside them, ``gallery`` units in, an arcade of
    ``bays_long`` bays along each long side and ``bays_short`` along each
    short side rings the open courtyard, two storeys of ``storey`` units, the
    upper one on the gallery floor, under a flat gallery roof. ``detail`` sets
    the columns' resolution (detail x detail quads each), about 262,000
    triangles in all by default. uv: one unit per world unit.
    """
    L, W, g, h = float(length), float(width), float(gallery), float(storey)
    bays_long, bays_short, detail = int(bays_long), int(bays_short), int(detail)
    top = 2.0 * h
    wall_h = top + 0.5
    cx, cy = 0.5 * L - g, 0.5 * W - g  # the arcade's column axes run along x = +-cx, y = +-cy
    # Three quads per unit, finer than a flat floor needs: the extra triangles
    # bring the scene to the paper's count where they cost least.
    parts = [_rect([-0.5 * L, -0.5 * W, 0.0], [L, 0, 0], [0, W, 0], 3 * L, 3 * W)]
    thickness = 1.6 * column_radius  # of the arcade's walls, narrower than the capitals they rest on
    wall = 0.5

    # Enclosing walls with an outer face and a top too, so the building also
    # holds up seen from outside or above.
    parts += _box_sides(0.5 * L, 0.5 * W, wall_h, inward=True)
    parts += _box_sides(0.5 * L + wall, 0.5 * W + wall, wall_h, inward=False)
    parts += _ring(wall_h, (0.5 * L, 0.5 * W), (0.5 * L + wall, 0.5 * W + wall), up=True)

    # Gallery floor (upper storey) and roof: slabs 0.3 thick over the ring
    # between the walls and the arcade, whose wall tops they cover.
    inner = (cx - 0.5 * thickness, cy - 0.5 * thickness)
    for z in (h, top):
        parts += _ring(z, inner, (0.5 * L, 0.5 * W), up=True)
        parts += _ring(z - 0.3, inner, (0.5 * L, 0.5 * W), up=False)

    # The arcade: the column positions run around the courtyard rectangle.
    xs = np.linspace(-cx, cx, bays_long + 1)
    ys = np.linspace(-cy, cy, bays_short + 1)
    posts = [(x, sign * cy) for sign in (1.0, -1.0) for x in xs] + [
        (sign * cx, y) for sign in (1.0, -1.0) for y in ys[1:-1]
    ]
    span_long, span_short = 2.0 * cx / bays_long, 2.0 * cy / bays_short
    for z0 in (0.0, h):
        column_h = h - 0.5 * max(span_long, span_short) - 0.7
        z_impost = z0 + column_h
        for x, y in posts:
            parts.append(_column([x, y, z0], column_h, column_radius, detail, detail))
        for sign in (1.0, -1.0):
            for x in 0.5 * (xs[1:] + xs[:-1]):
                parts += _bay([x, sign * cy], [0.0, -sign, 0.0], span_long, thickness, z_impost, z0 + h, 32, 8)
            for y in 0.5 * (ys[1:] + ys[:-1]):
                parts += _bay([sign * cx, y], [-sign, 0.0, 0.0], span_short, thickness, z_impost, z0 + h, 32, 8)
    return merge(parts)
