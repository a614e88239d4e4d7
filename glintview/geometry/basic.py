"""The simplest generators: a quad (full-screen pass, probe) and a ground plane."""

import numpy as np

from glintview.geometry import generator
from glintview.geometry.mesh import Mesh, from_arrays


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
