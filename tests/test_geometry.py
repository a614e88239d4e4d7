"""Every registered generator builds a well-formed mesh, quickly, once."""

import time

import numpy as np
import pytest

from glintview import geometry

NAMES = geometry.names()

# The paper's scene table; a scene's triangle count is part of what its timings mean.
PAPER_TRIANGLES = {"terrain": 32_000, "dress": 100_000, "car": 570_000, "sponza": 262_000}


def test_the_paper_scenes_are_registered():
    assert set(PAPER_TRIANGLES) <= set(NAMES)
    assert {"quad", "plane"} <= set(NAMES)


@pytest.fixture(scope="module")
def built():
    """Each generator's default mesh from a first, uncached call, and its wall time."""
    meshes = {}
    for name in NAMES:
        start = time.perf_counter()
        mesh = geometry._GENERATORS[name]()
        meshes[name] = (mesh, time.perf_counter() - start)
    return meshes


@pytest.mark.parametrize("name", NAMES)
def test_arrays_have_the_documented_shapes_and_types(built, name):
    mesh, _ = built[name]
    n = mesh.positions.shape[0]
    assert n >= 3
    for field in ("positions", "normals", "tangents"):
        array = getattr(mesh, field)
        assert array.shape == (n, 3), field
        assert array.dtype == np.float32, field
    assert mesh.uvs.shape == (n, 2) and mesh.uvs.dtype == np.float32
    assert mesh.indices.ndim == 2 and mesh.indices.shape[1] == 3 and mesh.indices.dtype == np.uint32
    assert mesh.triangle_count == mesh.indices.shape[0] > 0
    assert mesh.interleaved().shape == (n, 11)


@pytest.mark.parametrize("name", NAMES)
def test_values_are_finite_and_indices_in_range(built, name):
    mesh, _ = built[name]
    for field in ("positions", "normals", "tangents", "uvs"):
        assert np.isfinite(getattr(mesh, field)).all(), field
    assert int(mesh.indices.max()) < mesh.positions.shape[0]


@pytest.mark.parametrize("name", NAMES)
def test_frames_are_orthonormal(built, name):
    mesh, _ = built[name]
    n = mesh.normals.astype(np.float64)
    t = mesh.tangents.astype(np.float64)
    assert np.abs(np.linalg.norm(n, axis=1) - 1.0).max() < 1e-3
    assert np.abs(np.linalg.norm(t, axis=1) - 1.0).max() < 1e-3
    assert np.abs(np.sum(n * t, axis=1)).max() < 1e-3


@pytest.mark.parametrize("name", NAMES)
def test_triangles_face_their_normals(built, name):
    mesh, _ = built[name]
    p = mesh.positions.astype(np.float64)[mesh.indices]
    geometric = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    shading = mesh.normals.astype(np.float64)[mesh.indices].sum(axis=1)
    facing = np.sum(geometric * shading, axis=1) > 0.0
    assert facing.mean() > 0.95


@pytest.mark.parametrize("name", sorted(PAPER_TRIANGLES))
def test_triangle_count_matches_the_paper(built, name):
    mesh, _ = built[name]
    expected = PAPER_TRIANGLES[name]
    assert abs(mesh.triangle_count - expected) <= 0.1 * expected, mesh.triangle_count


@pytest.mark.parametrize("name", NAMES)
def test_builds_quickly(built, name):
    _, seconds = built[name]
    assert seconds < 1.5, f"{name} took {seconds:.2f} s"


@pytest.mark.parametrize("name", NAMES)
def test_build_is_cached(name):
    first = geometry.build(name)
    assert geometry.build(name) is first
    assert geometry.build(name, {}) is first


@pytest.mark.parametrize("name", NAMES)
def test_build_is_deterministic(built, name):
    mesh, _ = built[name]
    again = geometry._GENERATORS[name]()
    assert np.array_equal(mesh.positions, again.positions)
    assert np.array_equal(mesh.indices, again.indices)


@pytest.mark.parametrize("name", NAMES)
def test_arguments_have_numeric_defaults(name):
    for parameter in geometry.parameters(name).values():
        assert isinstance(parameter.default, (int, float)) and not isinstance(parameter.default, bool), parameter
