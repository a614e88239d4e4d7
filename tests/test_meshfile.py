"""Mesh files (issue 13): what loading makes of OBJ, glTF, GLB and PLY files the test writes with trimesh.

Counts, texture coordinates, normals and tangents (known answers on a quad, a rotated-uv and a mirrored-uv
quad), the up axis, scene graphs, generated uvs, dropped triangles, the content cache, the size limits,
the reference rules, and scene files that name a mesh. No GL: the renders are tests/test_meshfile_render.py.
"""

import math
import os

import numpy as np
import pytest
import trimesh

from glintview import geometry, paths, scene as scene_mod
from glintview.errors import BadInput, Notice
from glintview.geometry import assets, limits, meshcache, meshfile, tangents
from glintview.registry import catalog
from glintview.session import resolve_scene_path

FORMATS = ("obj", "gltf", "glb", "ply")
QUAD = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]])
QUAD_FACES = np.array([[0, 1, 2], [0, 2, 3]])


@pytest.fixture(autouse=True)
def fresh_cache():
    meshcache.forget()
    yield
    meshcache.forget()


@pytest.fixture(scope="module")
def registry():
    return catalog(paths.shaders_root()).registry


def write(mesh_or_scene, folder, fmt, stem="model"):
    """Export with trimesh; a glTF's buffers go next to it. Returns the main file's path."""
    folder.mkdir(parents=True, exist_ok=True)
    if fmt == "gltf":
        files = mesh_or_scene.export(file_type="gltf")
        for name, data in files.items():
            (folder / (f"{stem}.gltf" if name == "model.gltf" else name)).write_bytes(data)
        return folder / f"{stem}.gltf"
    path = folder / f"{stem}.{fmt}"
    data = mesh_or_scene.export(file_type=fmt)
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    return path


def textured(positions, faces, uv=None, normals=None):
    visual = trimesh.visual.TextureVisuals(uv=np.asarray(uv, float)) if uv is not None else None
    return trimesh.Trimesh(np.asarray(positions, float), np.asarray(faces), vertex_normals=normals, visual=visual,
                           process=False)


def position_order(positions):
    return np.lexsort(np.round(np.asarray(positions, float).T, 6)[::-1])


def by_position(mesh):
    """Vertex order differs between formats (OBJ's loader regroups them): compare in position order."""
    order = position_order(mesh.positions)
    return {k: getattr(mesh, k)[order] for k in ("positions", "normals", "tangents", "uvs")}


SORTED = position_order(QUAD)


# ------------------------------------------------------------ formats and known answers

@pytest.mark.parametrize("fmt", FORMATS)
def test_a_quad_with_uvs_loads_with_its_counts_uvs_normals_and_tangents(tmp_path, fmt):
    uv = [[0, 0], [2, 0], [2, 3], [0, 3]]
    path = write(textured(QUAD, QUAD_FACES, uv, normals=np.tile([0.0, 0.0, 1.0], (4, 1))), tmp_path, fmt)
    mesh, info = meshcache.load(path, up="z")
    assert (mesh.positions.shape, mesh.triangle_count, info.generated_uv_parts) == ((4, 3), 2, 0)
    got = by_position(mesh)
    np.testing.assert_allclose(got["positions"], QUAD[SORTED], atol=1e-6)
    np.testing.assert_allclose(got["uvs"], np.asarray(uv, float)[SORTED], atol=1e-6)
    np.testing.assert_allclose(got["normals"], np.tile([0, 0, 1], (4, 1)), atol=1e-6)
    # known answer: u grows along +x, so the tangent is +x and the bitangent cross(n, t) = +y is +v
    np.testing.assert_allclose(got["tangents"], np.tile([1, 0, 0], (4, 1)), atol=1e-6)
    np.testing.assert_allclose(np.cross(got["normals"], got["tangents"]), np.tile([0, 1, 0], (4, 1)), atol=1e-6)
    assert (info.handedness == 1).all()


@pytest.mark.parametrize("fmt", FORMATS)
def test_the_tangent_follows_a_rotated_uv_layout(tmp_path, fmt):
    # the layout turned by 90 degrees: u = y, v = -x, so +u is world +y and +v is world -x
    uv = [[p[1], -p[0]] for p in QUAD]
    mesh, info = meshcache.load(write(textured(QUAD, QUAD_FACES, uv), tmp_path, fmt), up="z")
    got = by_position(mesh)
    np.testing.assert_allclose(got["tangents"], np.tile([0, 1, 0], (4, 1)), atol=1e-6)
    np.testing.assert_allclose(np.cross(got["normals"], got["tangents"]), np.tile([-1, 0, 0], (4, 1)), atol=1e-6)
    assert (info.handedness == 1).all()


def test_a_mirrored_layout_keeps_the_tangent_along_u_with_handedness_minus_one(tmp_path):
    uv = [[-p[0], p[1]] for p in QUAD]  # u grows along -x: mirrored against the counter-clockwise winding
    mesh, info = meshcache.load(write(textured(QUAD, QUAD_FACES, uv), tmp_path, "ply"), up="z")
    np.testing.assert_allclose(mesh.tangents, np.tile([-1, 0, 0], (4, 1)), atol=1e-6)
    assert (info.handedness == -1).all()  # there cross(n, t) = -y is -v: the shader would need the sign


def test_a_mirror_seam_splits_its_vertices_instead_of_cancelling_the_tangents():
    # two quads side by side sharing the edge x = 1; the right one's u mirrors the left one's
    p = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0], [1, 1, 0], [2, 1, 0]], float)
    f = np.array([[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]])
    uv = np.array([[0, 0], [1, 0], [0, 0], [0, 1], [1, 1], [0, 1]], float)
    n = np.tile([0.0, 0.0, 1.0], (6, 1))
    source, faces, t, hand, degenerate = tangents.frames(p, n, uv, f)
    assert len(source) == 8 and degenerate == 0  # the two seam vertices have one copy per side
    seam = np.isin(source, [1, 4])
    assert sorted(hand[seam]) == [-1, -1, 1, 1]
    np.testing.assert_allclose(t[hand > 0], np.tile([1, 0, 0], (int((hand > 0).sum()), 1)), atol=1e-12)
    np.testing.assert_allclose(t[hand < 0], np.tile([-1, 0, 0], (int((hand < 0).sum()), 1)), atol=1e-12)


def test_a_degenerate_uv_triangle_gets_an_orthonormal_frame_from_its_neighbours():
    p = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 2, 0]], float)
    f = np.array([[0, 1, 2], [0, 2, 3], [3, 2, 4]])
    uv = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 1]], float)  # the last triangle's uvs are on a line
    n = np.tile([0.0, 0.0, 1.0], (5, 1))
    source, faces, t, hand, degenerate = tangents.frames(p, n, uv, f)
    assert degenerate == 1 and len(source) == 5
    np.testing.assert_allclose(t[source < 4], np.tile([1, 0, 0], (4, 1)), atol=1e-12)
    lone = t[source == 4][0]  # only in the degenerate triangle: a fixed perpendicular of the normal
    assert abs(np.linalg.norm(lone) - 1) < 1e-12 and abs(lone @ [0, 0, 1]) < 1e-12


def test_corner_angle_weights_make_the_tangent_independent_of_how_a_fan_is_cut():
    # a vertex between a tangent-along-x region cut into 1 or 3 triangles: the same angle, the same weight
    p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0.7, 0.7, 0], [0.9, 0.35, 0], [0.35, 0.9, 0]], float)
    n = np.tile([0.0, 0.0, 1.0], (6, 1))
    uv = p[:, :2] @ np.array([[math.cos(0.3), math.sin(0.3)], [-math.sin(0.3), math.cos(0.3)]])
    one = tangents.frames(p, n, uv, np.array([[0, 1, 2]]))[2][0]
    three = tangents.frames(p, n, uv, np.array([[0, 1, 4], [0, 4, 5], [0, 5, 2]]))[2][0]
    np.testing.assert_allclose(one, three, atol=1e-12)


# ------------------------------------------------------------ normals, uvs, cleaning

def test_normals_from_the_file_are_kept(tmp_path):
    tilted = np.tile([0.0, 0.6, 0.8], (4, 1))
    mesh, _ = meshcache.load(write(textured(QUAD, QUAD_FACES, QUAD[:, :2], normals=tilted), tmp_path, "obj"), up="z")
    np.testing.assert_allclose(mesh.normals, tilted, atol=1e-6)
    assert np.abs(np.sum(mesh.normals * mesh.tangents, axis=1)).max() < 1e-6  # Gram-Schmidt against them


def test_without_normals_they_are_area_weighted_across_uv_seams():
    # a roof: a triangle of area 2 facing +x+z and one of area 1 facing -x+z share the ridge 0-1
    p = np.array([[0, 0, 1], [0, 2, 1], [2, 0, -1], [-1, 0, 0], [0, 0, 1]], float)
    f = np.array([[0, 2, 1], [4, 1, 3]])  # vertex 4 repeats vertex 0 (split for another uv)
    n = tangents.area_weighted_normals(p, f)
    a = np.cross(p[2] - p[0], p[1] - p[0])
    b = np.cross(p[1] - p[4], p[3] - p[4])
    expected = (a + b) / np.linalg.norm(a + b)
    np.testing.assert_allclose(n[0], expected, atol=1e-12)
    np.testing.assert_allclose(n[4], expected, atol=1e-12)  # welded by position: no crease at the seam


@pytest.mark.parametrize("fmt", FORMATS)
def test_a_mesh_without_uvs_gets_a_box_projection_in_world_units_and_a_notice(tmp_path, fmt):
    box = trimesh.creation.box(extents=(2.0, 3.0, 4.0))
    with pytest.warns(Notice, match="no texture coordinates; generated a box projection"):
        mesh, info = meshcache.load(write(box, tmp_path, fmt), up="z")
    assert info.generated_uv_parts == 1 and mesh.triangle_count == 12
    assert mesh.positions.shape[0] == 24  # each corner split per face plane: 8 corners x 3 planes
    p, uv, i = mesh.positions.astype(float), mesh.uvs.astype(float), mesh.indices
    ng = np.cross(p[i[:, 1]] - p[i[:, 0]], p[i[:, 2]] - p[i[:, 0]])
    # the table of glintview/geometry/uvgen.py, in world units: (u, v) per face plane, +v up on the sides
    for f, n in zip(i, ng):
        axis = int(np.argmax(np.abs(n)))
        sign = 1 if n[axis] > 0 else -1
        u = {(0, 1): p[f, 1], (0, -1): -p[f, 1], (1, 1): -p[f, 0], (1, -1): p[f, 0],
             (2, 1): p[f, 0], (2, -1): -p[f, 0]}[(axis, sign)]
        v = p[f, 1] if axis == 2 else p[f, 2]
        np.testing.assert_allclose(uv[f], np.c_[u, v], atol=1e-6)
    assert (info.handedness == 1).all()  # (+u, +v, normal) right-handed on every face: no mirrored uvs
    assert np.abs(np.sum(mesh.normals * mesh.tangents, axis=1)).max() < 1e-6


def test_degenerate_triangles_among_good_ones_are_dropped_with_a_count(tmp_path):
    p = np.vstack([QUAD, [[2, 0, 0], [3, 0, 0]]])
    f = np.vstack([QUAD_FACES, [[1, 4, 5], [0, 0, 1]]])  # collinear, and a repeated corner
    with pytest.warns(Notice, match="dropped 2 of 4 triangles with zero area"):
        mesh, info = meshcache.load(write(textured(p, f, p[:, :2]), tmp_path, "ply"), up="z")
    assert mesh.triangle_count == 2 and info.dropped_degenerate == 2
    assert mesh.positions.shape[0] == 4  # vertices only the dropped triangles used are gone too


def test_non_finite_normals_in_the_file_are_computed_instead(tmp_path):
    n = np.tile([0.0, 0.0, 1.0], (4, 1))
    n[2] = [0.0, 0.0, 0.0]
    with pytest.warns(Notice, match="1 normals in the file are zero"):
        mesh, _ = meshcache.load(write(textured(QUAD, QUAD_FACES, QUAD[:, :2], normals=n), tmp_path, "ply"), up="z")
    np.testing.assert_allclose(mesh.normals, np.tile([0, 0, 1], (4, 1)), atol=1e-6)


# ------------------------------------------------------------ up axis and scene graphs

def test_the_up_axis_defaults_per_format_and_turns_y_up_into_z_up(tmp_path):
    tri = textured([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], [[0, 0], [1, 0], [0, 1]])
    assert meshfile.DEFAULT_UP == {"obj": "y", "gltf": "y", "glb": "y", "ply": "z"}
    for fmt in FORMATS:
        path = write(tri, tmp_path / fmt, fmt)
        mesh, info = meshcache.load(path)
        top = mesh.positions[np.argmax(mesh.uvs[:, 1])]
        if meshfile.DEFAULT_UP[fmt] == "y":
            np.testing.assert_allclose(top, [0, 0, 1], atol=1e-6)  # the file's +y is glintview's +z
            np.testing.assert_allclose(mesh.normals[0], [0, -1, 0], atol=1e-6)  # its +z (front) faces -y
        else:
            np.testing.assert_allclose(top, [0, 1, 0], atol=1e-6)
        assert info.up == meshfile.DEFAULT_UP[fmt] == geometry.default_up(path)
        assert meshcache.load(path, up="z")[0].positions[:, 2].max() == 0.0


@pytest.mark.parametrize("fmt", ("gltf", "glb"))
def test_a_scene_graph_is_flattened_in_world_units_with_mirrors_kept_outward(tmp_path, fmt):
    tri = textured([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], [[0, 0], [1, 0], [0, 1]])
    s = trimesh.Scene()
    s.add_geometry(tri, node_name="a", transform=trimesh.transformations.translation_matrix([10, 0, 0]))
    turn = trimesh.transformations.rotation_matrix(math.pi / 2, [0, 0, 1])
    s.add_geometry(tri, node_name="b", transform=turn @ np.diag([2.0, 2.0, 2.0, 1.0]))
    s.add_geometry(tri, node_name="c", transform=np.diag([-1.0, 1.0, 1.0, 1.0]))  # a mirror
    mesh, info = meshcache.load(write(s, tmp_path, fmt), up="z")
    assert mesh.triangle_count == 3 and info.parts == 3
    p = mesh.positions.astype(float)
    for corner in ([10, 0, 0], [11, 0, 0], [0, 2, 0], [-2, 0, 0], [-1, 0, 0], [0, 1, 0]):
        assert np.min(np.linalg.norm(p - corner, axis=1)) < 1e-5, corner
    i = mesh.indices
    winding = np.cross(p[i[:, 1]] - p[i[:, 0]], p[i[:, 2]] - p[i[:, 0]])
    assert (np.sum(winding * mesh.normals[i[:, 0]], axis=1) > 0).all()  # counter-clockwise from the normal side


def test_embedded_base64_buffers_load_without_any_file(tmp_path):
    tri = textured([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], [[0, 0], [1, 0], [0, 1]])
    path = tmp_path / "embedded.gltf"
    path.write_bytes(tri.export(file_type="gltf", embed_buffers=True)["model.gltf"])
    assert "base64," in path.read_text()
    mesh, info = meshcache.load(path)
    assert mesh.triangle_count == 1 and info.companions == ()


# ------------------------------------------------------------ the cache

def test_the_cache_keeps_an_unchanged_file_and_reloads_an_edited_one(tmp_path):
    path = write(textured(QUAD, QUAD_FACES, QUAD[:, :2]), tmp_path, "obj")
    first = geometry.load_file(path)
    parses = meshcache.parses
    assert geometry.load_file(path) is first and meshcache.parses == parses
    os.utime(path, ns=(1, 1))  # touched: read and hashed again, the same content, no parse
    assert geometry.load_file(path) is first and meshcache.parses == parses
    write(textured(QUAD * 2, QUAD_FACES, QUAD[:, :2]), tmp_path, "obj")  # edited under the same name
    second = geometry.load_file(path)
    assert second is not first and meshcache.parses == parses + 1
    assert second.positions.max() == pytest.approx(2.0)


def test_the_cache_key_holds_the_referenced_buffers(tmp_path):
    path = write(textured(QUAD, QUAD_FACES, QUAD[:, :2]), tmp_path, "gltf")
    first = geometry.load_file(path)
    # rewrite only the buffers (same names: trimesh names them by index), the .gltf stays byte-equal
    text = path.read_bytes()
    write(textured(QUAD * 3, QUAD_FACES, QUAD[:, :2]), tmp_path, "gltf")
    path.write_bytes(text)
    second = geometry.load_file(path)
    assert second is not first and second.positions.max() == pytest.approx(3.0)


# ------------------------------------------------------------ limits

def test_the_limits_are_the_gpu_buffer_sizes():
    assert limits.MAX_VERTICES * 44 <= 2**31 < (limits.MAX_VERTICES + 1) * 44
    assert limits.MAX_TRIANGLES * 12 <= 2**31 < (limits.MAX_TRIANGLES + 1) * 12
    assert 3 * limits.MAX_TRIANGLES <= 2**31 - 1  # the draw call's GLsizei index count
    with pytest.raises(BadInput, match="the limit is 48,806,446"):
        limits.check(limits.MAX_VERTICES + 1, 1, "m.ply")
    with pytest.raises(BadInput, match="the limit is 178,956,970"):
        limits.check(3, limits.MAX_TRIANGLES + 1, "m.ply")


def test_a_mesh_larger_than_the_available_memory_is_refused(monkeypatch, tmp_path):
    monkeypatch.setattr(limits, "available_memory", lambda: 100)  # bytes; the quad needs 800
    with pytest.raises(BadInput, match=r"model.obj: the mesh has 4 vertices and 2 triangles.*available"):
        meshcache.load(write(textured(QUAD, QUAD_FACES, QUAD[:, :2]), tmp_path, "obj"))


# ------------------------------------------------------------ what a file may refer to

def test_references_stay_in_the_mesh_files_folder(tmp_path):
    (tmp_path / "assets" / "tex").mkdir(parents=True)
    (tmp_path / "assets" / "tex" / "a.bin").write_bytes(b"x")
    (tmp_path / "secret.bin").write_bytes(b"s")
    os.symlink(tmp_path / "secret.bin", tmp_path / "assets" / "out.bin")
    os.symlink(tmp_path / "assets" / "tex" / "a.bin", tmp_path / "assets" / "in.bin")
    mesh = tmp_path / "assets" / "m.gltf"
    assert assets.check_reference("tex/a.bin", mesh) == (tmp_path / "assets" / "tex" / "a.bin").resolve()
    assert assets.check_reference("tex\\a.bin", mesh).name == "a.bin"  # a Windows exporter's separator
    assert assets.check_reference("in.bin", mesh).name == "a.bin"  # a symlink that stays inside is fine
    assert assets.check_reference("tex/../tex/a.bin", mesh).name == "a.bin"
    for name, why in [("https://example.com/a.bin", "a URL"), ("file:///etc/passwd", "a URL"),
                      ("/etc/passwd", "an absolute path"), ("C:\\x.bin", "an absolute path"),
                      ("\\\\server\\share\\x.bin", "an absolute path"), ("../secret.bin", "outside"),
                      ("tex/../../secret.bin", "outside"), ("out.bin", "through a symlink"), ("", "empty")]:
        with pytest.raises(BadInput, match=why):
            assets.check_reference(name, mesh)
    with pytest.raises(BadInput, match="outside"):
        assets.check_reference("%2e%2e/secret.bin", mesh, uri=True)
    assert assets.is_embedded("data:application/octet-stream;base64,AAAA")
    assert not assets.is_embedded("data:,text") and not assets.is_embedded("https://x/base64,AAAA")


def test_trimesh_reads_companions_only_through_the_resolver(tmp_path, monkeypatch):
    opened = []
    real_open = open

    def spy(file, *a, **k):
        opened.append(str(file))
        return real_open(file, *a, **k)

    path = write(textured(QUAD, QUAD_FACES, QUAD[:, :2]), tmp_path, "gltf")
    monkeypatch.setattr("builtins.open", spy)
    meshcache.load(path)
    assert not [f for f in opened if str(tmp_path) in f]  # bytes were read by glintview, not by trimesh
    resolver = assets.FolderResolver(path, {}, uri=True)
    with pytest.raises(BadInput):
        resolver.get("../x.bin")
    assert resolver.refused


# ------------------------------------------------------------ scenes

def test_a_scene_file_names_a_mesh_relative_to_its_folder_and_dumps_writes_it_back(tmp_path, registry):
    write(textured(QUAD, QUAD_FACES, QUAD[:, :2]), tmp_path / "meshes", "obj", "quad")
    (tmp_path / "scenes").mkdir()
    (tmp_path / "scenes" / "a.toml").write_text('[geometry]\nfile = "../meshes/quad.obj"\nup = "z"\n')
    s = scene_mod.load(tmp_path / "scenes" / "a.toml", registry)
    assert s.file == str((tmp_path / "scenes" / ".." / "meshes" / "quad.obj").absolute()) and s.up == "z"
    assert set(s.cameras) == {"isotropic", "grazing"} and s.default_camera == "isotropic"
    assert s.mesh().triangle_count == 2
    (tmp_path / "presets").mkdir()
    scene_mod.save(s, registry, tmp_path / "presets" / "b.toml")
    text = (tmp_path / "presets" / "b.toml").read_text()
    assert 'file = "../meshes/quad.obj"' in text and 'up = "z"' in text and "generator" not in text
    back = scene_mod.load(tmp_path / "presets" / "b.toml", registry)
    assert os.path.realpath(back.file) == os.path.realpath(s.file) and back.up == "z"
    assert back.mesh() is s.mesh() and back.cameras == s.cameras and back.values == s.values


def test_a_mesh_file_alone_is_a_scene_with_the_default_material_and_framing_cameras(tmp_path, registry):
    from glintview.camera import camera_state

    box = trimesh.creation.box(extents=(200.0, 100.0, 50.0))
    box.apply_translation([1000.0, -40.0, 7.0])
    path = write(box, tmp_path, "glb", "My Asset")
    assert resolve_scene_path(str(path)) == path
    with pytest.warns(Notice):
        s = scene_mod.load(path, registry)
    assert s.name == "My Asset" and s.file == str(path.absolute()) and s.up is None
    assert s.values["material.method"] == "fpp" and s.values["material.diffuse"] == (0.18, 0.18, 0.18)
    assert s.values["environment.map"] == "sky" and s.values["light.shadows"] is True
    assert list(s.cameras) == ["isotropic", "grazing"] and s.default_camera == "isotropic"
    p = s.mesh().positions.astype(float)
    for name, cam in s.cameras.items():
        vp = camera_state(cam, (256, 256), 1.0, cam.target).view_proj.astype(float)
        clip = np.c_[p, np.ones(len(p))] @ vp  # row vectors, as pyrr builds it
        ndc = clip[:, :3] / clip[:, 3:]
        assert (clip[:, 3] > 0).all() and np.abs(ndc[:, :2]).max() < 0.95, name  # in view, with a margin
        assert cam.position[2] > cam.target[2]
    assert s.cameras["grazing"].position[2] - s.cameras["grazing"].target[2] < \
        s.cameras["isotropic"].position[2] - s.cameras["isotropic"].target[2]
