"""Vertex normals and tangent frames of an indexed mesh, from its positions and uv layout.

Normals (where the file has none): area-weighted vertex normals, the sum of
the adjacent triangles' ``cross(e1, e2)`` (twice the area times the unit
normal), over vertices welded by position, so that a uv seam (where a file
splits a vertex for its two uvs) is not a crease.

Tangents (always from the uv layout, a MikkTSpace-equivalent per-vertex
construction): per triangle the uv-gradient tangent of Lengyel,
``T = (e1 dv2 - e2 dv1) / det``, ``det = du1 dv2 - du2 dv1``: the direction
of +u in the triangle's plane. At each vertex the triangles' unit tangents
are projected onto the plane of the vertex normal and summed with the corner
angle as weight (as MikkTSpace weighs them), then normalised (Gram-Schmidt
against the normal again in :func:`glintview.geometry.mesh.from_arrays`).

- **Mirrored uvs.** A triangle whose uv layout is mirrored relative to its
  winding (``det < 0``) has ``+v = -cross(n, t)``. A vertex shared by
  mirrored and unmirrored triangles (the seam of a mirrored half) is split
  into one copy per handedness, as MikkTSpace splits it; otherwise the two
  tangents (+u on either side point opposite ways) would cancel. The mesh's
  tangent still points along +u everywhere; on mirrored vertices the
  bitangent ``cross(n, t)`` points along -v. The handedness (+1 / -1) per
  vertex is returned; the renderer does not take it (Mesh has no slot for it):
  the glint statistics do not need it, since the Beckmann NDF and the
  microdetail distribution are symmetric under v -> -v.
- **Degenerate uv triangles** (``|det|`` below 1e-7 of the uv edges'
  squared length: a zero uv area at float32 precision) give no tangent and
  take no part in the sum; a vertex with no other triangle (or whose
  tangents cancel) gets a fixed tangent perpendicular to its normal (the
  world axis least along it, projected), so every frame is orthonormal.
"""

from __future__ import annotations

import numpy as np

_UV_DEGENERATE = 1e-7


def area_weighted_normals(positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(n, 3) unit normals: the area-weighted sum of adjacent face normals, over position-welded vertices."""
    p = np.asarray(positions, dtype=np.float64)
    _, weld = np.unique(p, axis=0, return_inverse=True)
    weld = weld.reshape(-1)
    cross = np.cross(p[faces[:, 1]] - p[faces[:, 0]], p[faces[:, 2]] - p[faces[:, 0]])
    acc = np.zeros((weld.max() + 1, 3))
    for k in range(3):
        np.add.at(acc, weld[faces[:, k]], cross)
    n = acc[weld]
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return np.where(length > 0, n / np.where(length > 0, length, 1.0), np.array([0.0, 0.0, 1.0]))


def uv_handedness(positions, uvs, faces) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per face: the unit +u tangent (zero where degenerate), det's sign (+1/-1, 0 degenerate)."""
    p = np.asarray(positions, dtype=np.float64)
    t = np.asarray(uvs, dtype=np.float64)
    e1, e2 = p[faces[:, 1]] - p[faces[:, 0]], p[faces[:, 2]] - p[faces[:, 0]]
    d1, d2 = t[faces[:, 1]] - t[faces[:, 0]], t[faces[:, 2]] - t[faces[:, 0]]
    det = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    scale = np.maximum(np.sum(d1 * d1, axis=1), np.sum(d2 * d2, axis=1))
    ok = np.abs(det) > _UV_DEGENERATE * scale
    tangent = (e1 * d2[:, 1:2] - e2 * d1[:, 1:2]) * np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)[:, None]
    length = np.linalg.norm(tangent, axis=1, keepdims=True)
    tangent = np.where(length > 0, tangent / np.where(length > 0, length, 1.0), 0.0)
    sign = np.where(ok, np.sign(det), 0.0)
    return tangent, sign, ok


def frames(positions, normals, uvs, faces):
    """Split vertices by uv handedness and give each a tangent along +u.

    Returns ``(source, faces, tangents, handedness, degenerate)``: new vertex
    i is old vertex ``source[i]``; ``faces`` index the new vertices;
    ``handedness`` is +1 or -1 per new vertex; ``degenerate`` counts the
    triangles with a zero uv area.
    """
    faces = np.asarray(faces, dtype=np.int64)
    p = np.asarray(positions, dtype=np.float64)
    nrm = np.asarray(normals, dtype=np.float64)
    face_t, sign, ok = uv_handedness(p, uvs, faces)
    nv = len(p)
    # the copy a corner uses: mirrored faces their vertex's mirrored copy; degenerate faces the
    # copy their vertex has from a well-formed face, the unmirrored one first
    has_pos = np.zeros(nv, bool)
    has_pos[faces[sign > 0].reshape(-1)] = True
    has_neg = np.zeros(nv, bool)
    has_neg[faces[sign < 0].reshape(-1)] = True
    corner_neg = np.where((sign < 0)[:, None], True, np.where((sign > 0)[:, None], False, ~has_pos[faces] & has_neg[faces]))
    keys = (faces * 2 + corner_neg).reshape(-1)
    unique, inverse = np.unique(keys, return_inverse=True)
    new_faces = inverse.reshape(-1, 3)
    source = unique // 2
    handedness = np.where(unique % 2 == 1, -1.0, 1.0)

    # corner angles: MikkTSpace's weights
    angles = np.empty(faces.shape)
    for k in range(3):
        a = p[faces[:, (k + 1) % 3]] - p[faces[:, k]]
        b = p[faces[:, (k + 2) % 3]] - p[faces[:, k]]
        cos = np.sum(a * b, axis=1) / np.maximum(np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1), 1e-300)
        angles[:, k] = np.arccos(np.clip(cos, -1.0, 1.0))
    n_new = nrm[source]
    acc = np.zeros((len(unique), 3))
    for k in range(3):
        vn = n_new[new_faces[:, k]]
        t = face_t - vn * np.sum(vn * face_t, axis=1, keepdims=True)
        np.add.at(acc, new_faces[:, k], t * (angles[:, k] * ok)[:, None])
    length = np.linalg.norm(acc, axis=1)
    weak = length <= 1e-12 * np.maximum(np.max(length, initial=0.0), 1e-300)
    tangents = acc / np.where(weak, 1.0, length)[:, None]
    if weak.any():
        tangents[weak] = _any_perpendicular(n_new[weak])
    return source, new_faces, tangents, handedness, int(np.count_nonzero(~ok))


def _any_perpendicular(n: np.ndarray) -> np.ndarray:
    axis = np.eye(3)[np.argmin(np.abs(n), axis=1)]
    t = axis - n * np.sum(n * axis, axis=1, keepdims=True)
    return t / np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-300)
