"""The simplest generators: a quad (full-screen pass, probe), a ground plane and a sphere."""

import numpy as np

from glintview.geometry import generator
from glintview.geometry.mesh import Mesh, from_arrays, grid


@generator("quad")
def quad(width: float = 2.0, height: float = 2.0, uv_width: float = 1.0, uv_height: float = 1.0) -> Mesh:
    """Two triangles in the z = 0 plane, centred at the origin, facing +z.

    u runs along +x and v along +y, from 0 to uv_width / uv_height.
    """
    x, y = width / 2.0, height / 2.0
    positions = [(-x, -y, 0), (x, -y, 0), (x, y, 0), (-x, y, 0)]
    uvs = [(0, 0), (uv_width, 0), (uv_width, uv_height), (0, uv_height)]
    normals = [(0, 0, 1)] * 4
    tangents = [(1, 0, 0)] * 4
    return from_arrays(positions, normals, tangents, uvs, [(0, 1, 2), (0, 2, 3)])


@generator("plane")
def plane(size: float = 100.0, uv_per_unit: float = 1.0) -> Mesh:
    """A large square ground plane (two triangles) for views to the horizon."""
    return quad(width=size, height=size, uv_width=size * uv_per_unit, uv_height=size * uv_per_unit)


@generator("sphere")
def sphere(radius: float = 1.0, segments: int = 96, uv_per_unit: float = 1.0) -> Mesh:
    """A UV sphere about the origin (the look-development ball): u runs once around (+x toward +y, the
    equator's length times uv_per_unit), v from the south pole to the north (half of it);
    2 x segments x segments / 2 triangles. Normals and tangents are the sphere's own (finite
    differences vanish at the poles)."""
    rings = max(segments // 2, 2)

    def surface(s, t):
        phi, theta = 2.0 * np.pi * s, np.pi * (1.0 - t)  # theta from +z
        st = np.sin(theta)
        return np.stack([radius * st * np.cos(phi), radius * st * np.sin(phi), radius * np.cos(theta)], -1)

    length = 2.0 * np.pi * radius * uv_per_unit
    m = grid(segments, rings, surface, uv_scale=(length, length / 2.0))
    phi = 2.0 * np.pi * m.uvs[:, 0].astype(np.float64) / length
    tangents = np.stack([-np.sin(phi), np.cos(phi), np.zeros_like(phi)], -1)
    return from_arrays(m.positions, m.positions.astype(np.float64) / radius, tangents, m.uvs, m.indices)
