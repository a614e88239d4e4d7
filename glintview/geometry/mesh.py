"""A triangle mesh with the attributes glint shading needs."""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class Mesh:
    """Indexed triangles. World space is right-handed with +z up.

    positions, normals, tangents: (n, 3) float32; tangents point along +u of
    the texture coordinates and are orthogonal to the normals (the bitangent
    is ``cross(normal, tangent)``, pointing along +v); uvs: (n, 2) float32;
    indices: (m, 3) uint32, counter-clockwise seen from the normal side.
    """

    positions: np.ndarray
    normals: np.ndarray
    tangents: np.ndarray
    uvs: np.ndarray
    indices: np.ndarray

    @property
    def triangle_count(self) -> int:
        return int(self.indices.shape[0])

    def interleaved(self) -> np.ndarray:
        """Vertex buffer contents: position, normal, tangent, uv (11 float32 each)."""
        return np.hstack([self.positions, self.normals, self.tangents, self.uvs]).astype("f4")

    VERTEX_FORMAT = "3f 3f 3f 2f"
    VERTEX_ATTRIBUTES = ("in_position", "in_normal", "in_tangent", "in_uv")


def from_arrays(positions, normals, tangents, uvs, indices) -> Mesh:
    """Build a Mesh, re-orthogonalising the tangents against the normals."""
    n = np.asarray(normals, dtype=np.float64)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-20)
    t = np.asarray(tangents, dtype=np.float64)
    t = t - n * np.sum(n * t, axis=1, keepdims=True)
    t /= np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-20)
    return _frozen(Mesh(
        positions=np.ascontiguousarray(positions, dtype="f4"),
        normals=np.ascontiguousarray(n, dtype="f4"),
        tangents=np.ascontiguousarray(t, dtype="f4"),
        uvs=np.ascontiguousarray(uvs, dtype="f4"),
        indices=np.ascontiguousarray(indices, dtype="u4").reshape(-1, 3),
    ))


def _frozen(mesh: Mesh) -> Mesh:
    """Meshes are cached and shared: make their arrays read-only."""
    for a in (mesh.positions, mesh.normals, mesh.tangents, mesh.uvs, mesh.indices):
        a.flags.writeable = False
    return mesh


def grid(nu: int, nv: int, surface, uv_scale=(1.0, 1.0)) -> Mesh:
    """Triangulate a parametric surface over a (nu+1) x (nv+1) vertex grid.

    ``surface(s, t)`` takes arrays of parameters in [0, 1] and returns the
    positions (..., 3). Normals and tangents come from finite differences of
    the surface, so any smooth parametrisation works. 2 * nu * nv triangles.
    """
    s, t = np.meshgrid(np.linspace(0.0, 1.0, nu + 1), np.linspace(0.0, 1.0, nv + 1), indexing="xy")
    p = np.asarray(surface(s, t), dtype=np.float64)
    dps = np.gradient(p, axis=1)
    dpt = np.gradient(p, axis=0)
    normal = np.cross(dps, dpt)
    i = np.arange((nu + 1) * (nv + 1)).reshape(nv + 1, nu + 1)
    a, b, c, d = i[:-1, :-1], i[:-1, 1:], i[1:, :-1], i[1:, 1:]
    tris = np.concatenate([np.stack([a, b, d], -1).reshape(-1, 3), np.stack([a, d, c], -1).reshape(-1, 3)])
    uv = np.stack([s * uv_scale[0], t * uv_scale[1]], -1)
    return from_arrays(p.reshape(-1, 3), normal.reshape(-1, 3), dps.reshape(-1, 3), uv.reshape(-1, 2), tris)


def merge(meshes) -> Mesh:
    """Concatenate meshes into one draw call."""
    meshes = list(meshes)
    if not meshes:
        raise ValueError("merge() needs at least one mesh")
    offsets = np.cumsum([0] + [m.positions.shape[0] for m in meshes])[:-1]
    return _frozen(Mesh(
        positions=np.concatenate([m.positions for m in meshes]),
        normals=np.concatenate([m.normals for m in meshes]),
        tangents=np.concatenate([m.tangents for m in meshes]),
        uvs=np.concatenate([m.uvs for m in meshes]),
        indices=np.concatenate([m.indices + o for m, o in zip(meshes, offsets)]).astype("u4"),
    ))
