"""Texture coordinates for a mesh whose file has none: a per-face box projection in world units.

Each triangle is projected onto the world plane most facing it (the axis of
the largest component of its normal, with its sign), so one world unit is
one uv unit everywhere: ``material.density`` is then microdetails per square
world unit, and ``material.uv_scale`` rescales it like any layout. The six
projections are oriented so that (+u, +v, normal) is right-handed on every
face (no mirrored uvs: the tangent frame's handedness is +1 everywhere) and,
on the four side planes, +v is world +z (up), so an anisotropy along v runs
vertically on walls:

======== ========= ========
 facing    u         v
======== ========= ========
 +z        x         y
 -z        -x        y
 +x        y         z
 -x        -y        z
 +y        -x        z
 -y        x         z
======== ========= ========

A vertex shared by triangles of different projections is split (one copy per
projection), since its uv differs between them; vertices within one
projection stay shared.
"""

from __future__ import annotations

import numpy as np

# (u axis, u sign, v axis, v sign) per projection, indexed 2 * axis + (normal component < 0)
_PROJECTIONS = np.array([
    (1, 1.0, 2, 1.0), (1, -1.0, 2, 1.0),   # +x, -x
    (0, -1.0, 2, 1.0), (0, 1.0, 2, 1.0),   # +y, -y
    (0, 1.0, 1, 1.0), (0, -1.0, 1, 1.0),   # +z, -z
])


def box_projection(positions: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(source, faces, uvs): new vertex i is old vertex ``source[i]`` with texture coordinates ``uvs[i]``."""
    p = np.asarray(positions, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    n = np.cross(p[f[:, 1]] - p[f[:, 0]], p[f[:, 2]] - p[f[:, 0]])
    axis = np.argmax(np.abs(n), axis=1)
    proj = 2 * axis + (n[np.arange(len(f)), axis] < 0)
    # one new vertex per (old vertex, projection) pair in use
    keys = (f * 6 + proj[:, None]).reshape(-1)
    unique, inverse = np.unique(keys, return_inverse=True)
    source, which = unique // 6, unique % 6
    spec = _PROJECTIONS[which]
    rows = np.arange(len(unique))
    q = p[source]
    uvs = np.stack([q[rows, spec[:, 0].astype(int)] * spec[:, 1], q[rows, spec[:, 2].astype(int)] * spec[:, 3]], axis=1)
    return source, inverse.reshape(-1, 3), uvs
