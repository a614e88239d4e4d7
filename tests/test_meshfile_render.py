"""Mesh files rendered (issue 13): the same triangles in any format render the same image, and glints
follow the file's uv layout when the mesh is turned in the file (anisotropy follows the tangents).
"""

import numpy as np
import pytest
import trimesh

from glintview.geometry import meshcache

FORMATS = ("obj", "gltf", "glb", "ply")
SIZE = (64, 64)


def wavy_sheet(n=16, amplitude=0.15):
    """A curved, textured sheet: glints over a range of normals, so that a wrong frame or uv would show."""
    s, t = np.meshgrid(np.linspace(-1, 1, n + 1), np.linspace(-1, 1, n + 1), indexing="xy")
    p = np.stack([s, t, amplitude * np.sin(3 * s) * np.cos(2 * t)], -1).reshape(-1, 3)
    i = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    a, b, c, d = i[:-1, :-1], i[:-1, 1:], i[1:, :-1], i[1:, 1:]
    f = np.concatenate([np.stack([a, b, d], -1).reshape(-1, 3), np.stack([a, d, c], -1).reshape(-1, 3)])
    uv = np.stack([s, t], -1).reshape(-1, 2) * 0.5 + 0.5
    return p, f, uv


def export(mesh, folder, fmt):
    folder.mkdir(parents=True, exist_ok=True)
    if fmt == "gltf":
        for name, data in mesh.export(file_type="gltf").items():
            (folder / name).write_bytes(data)
        return folder / "model.gltf"
    path = folder / f"model.{fmt}"
    data = mesh.export(file_type=fmt)
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    return path


SCENE = """
[geometry]
file = "{file}"
up = "z"

[camera.view]
position = {eye}
target = [0.0, 0.0, 0.0]
up = {up}
{lens}

[light]
elevation = {elevation}
azimuth = {azimuth}

[material]
method = "fpp"
roughness = [0.6, 0.08]
micro_roughness = [0.05, 0.05]
density = 2e6
diffuse = 0.05

[render]
size = [{w}, {h}]
"""


def render(session, scene_path, view="beauty"):
    s = session.load_scene(str(scene_path), overrides={"render.view": view})
    session.renderer.render(s, None, SIZE)
    return session.renderer.read_hdr()[..., :3].astype(np.float64)


def write_scene(folder, mesh_path, eye, up=(0.0, 0.0, 1.0), lens="fov = 40.0", elevation=45.0, azimuth=0.0):
    path = folder / "scene.toml"
    path.write_text(SCENE.format(file=mesh_path.name, eye=list(eye), up=list(up), lens=lens, elevation=elevation,
                                 azimuth=azimuth, w=SIZE[0], h=SIZE[1]))
    return path


@pytest.fixture(autouse=True)
def fresh_cache():
    meshcache.forget()
    yield


def test_the_same_triangles_render_the_same_image_in_every_format(session, tmp_path):
    p, f, uv = wavy_sheet()
    source = trimesh.Trimesh(p, f, visual=trimesh.visual.TextureVisuals(uv=uv), process=False)
    images = {}
    for fmt in FORMATS:
        folder = tmp_path / fmt
        mesh_path = export(source, folder, fmt)
        images[fmt] = render(session, write_scene(folder, mesh_path, eye=(1.2, -2.2, 1.6)))
    ref = images["ply"]
    lit = ref.max(axis=2) > 0
    assert lit.mean() > 0.3  # the sheet fills much of the view and is lit (its diffuse body)
    assert (ref.max(axis=2) > 20 * np.median(ref.max(axis=2)[lit])).sum() > 20  # glints (61), not a smooth lobe
    # The four files hold the same triangles: the binary ones the same float32 numbers (their images are
    # bitwise equal here), the OBJ decimal text (trimesh writes 8 digits), which can round to a neighbouring
    # float32, 1e-7 relative. A glint changes only where such a move takes a sample across a cell or lobe
    # edge, about 1e-7 of the pixels: none of 4096. So the means agree to float rounding (measured: 4e-6
    # of a pixel's value at most); 1e-4 of the mean leaves room for a flipped pixel or two, and the pixel
    # count bound passes no image that differs by more than rounding anywhere else.
    for fmt, img in images.items():
        assert abs(img.mean() - ref.mean()) <= 1e-4 * ref.mean(), fmt
        assert np.mean(np.abs(img - ref) > 1e-3 * ref.max()) < 2 / img[..., 0].size, fmt


def test_a_mesh_turned_in_the_file_turns_its_glints_with_it(session, tmp_path):
    # A flat sheet (anisotropic: alpha 0.6 along u, 0.08 along v) seen from straight above, lit from 45
    # degrees along +x. Turned by 90 degrees about z in the file (the uvs unchanged), with the light
    # and the camera's up turned alike, every local quantity is the same: the image must be too. The
    # control keeps the light and camera: then the light lies along the sheet's v, and the wide lobe
    # is across it, so the expected NDF (no sampling: the 'expected' view) falls by orders of magnitude.
    p, f, uv = wavy_sheet(amplitude=0.0)  # flat: every pixel sees the same half vector in the local frame
    turn = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # +90 degrees about z
    folders = {}
    for name, positions in (("plain", p), ("turned", p @ turn.T)):
        mesh = trimesh.Trimesh(positions, f, visual=trimesh.visual.TextureVisuals(uv=uv), process=False)
        folders[name] = (tmp_path / name, export(mesh, tmp_path / name, "glb"))
    ortho = "ortho = true\nheight = 2.2"
    plain = write_scene(*folders["plain"], eye=(0, 0, 5), up=(0, 1, 0), lens=ortho, azimuth=0.0)
    turned_dir, turned_mesh = folders["turned"]
    for view in ("expected", "beauty"):
        a = render(session, plain, view)
        b = render(session, write_scene(turned_dir, turned_mesh, eye=(0, 0, 5), up=(-1, 0, 0), lens=ortho,
                                        azimuth=90.0), view)
        # the same pixels up to float rounding of the turned positions (see the format test)
        assert np.mean(np.abs(a - b) > 1e-3 * a.max()) < 2 / a[..., 0].size, view
        assert abs(a.mean() - b.mean()) <= 1e-4 * a.mean(), view
    control = render(session, write_scene(turned_dir, turned_mesh, eye=(0, 0, 5), up=(0, 1, 0), lens=ortho,
                                          azimuth=0.0), "expected")
    a = render(session, plain, "expected")
    # h is 22.5 degrees from n (slope 0.41): along alpha_mu 0.6 (u) exp(-(0.41 / 0.6)^2) = 0.6 of the peak;
    # along alpha_mu = sqrt(0.08^2 - 0.05^2) = 0.062 (v) exp(-44): nothing
    assert control[..., 0].max() < 1e-6 * a[..., 0].mean()
