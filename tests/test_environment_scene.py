"""The environment in the renderer: it lights the body (known answer), shows behind the scene, and an
EXR environment written here is read, rotated and cached."""

import math

import numpy as np
import OpenEXR
import pytest
from PIL import Image

from glintview import scene as scene_mod

SIZE = 96


def write_exr(path, rgb):
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with OpenEXR.File(header, {"RGB": np.ascontiguousarray(rgb, dtype=np.float32)}) as f:
        f.write(str(path))
    return str(path)


def sphere_scene(session, tmp_path, **values):
    """A sphere filling most of the image, seen from the side, under whatever environment ``values`` set."""
    black = tmp_path / "no-specular.png"
    Image.fromarray(np.zeros((2, 2), np.uint8)).save(black)
    data = {
        "geometry": {"generator": "sphere", "args": {"radius": 1.0, "segments": 128}},
        "camera": {"side": {"position": [0.0, -5.0, 0.0], "target": [0.0, 0.0, 0.0], "fov": 30.0}},
        "light": {"intensity": 1e-4},  # the least the declaration allows: 3e-5 of the answer below
        "material": {"method": "smooth", "diffuse": 0.8, "density_map": str(black)},  # a density map of 0: no specular
        "render": {"size": [SIZE, SIZE]},
    }
    s = scene_mod.parse(data, session.registry, "environment test scene")
    return s.with_values(values) if values else s


def test_a_white_diffuse_sphere_under_a_constant_environment_shows_L_times_its_albedo(session, tmp_path):
    L = 0.6
    env = write_exr(tmp_path / "grey.exr", np.full((32, 64, 3), L))
    s = sphere_scene(session, tmp_path, **{"environment.map": env})
    session.renderer.render(s)
    hdr = session.renderer.read_hdr()
    body = hdr[..., 3] > 0
    assert body.mean() > 0.3
    rgb = hdr[body][:, :3]
    # the SH irradiance of a constant is exact; the light adds at most 0.8 / pi 1e-4
    assert np.allclose(rgb, 0.8 * L, rtol=0.01), (rgb.min(), rgb.max())
    # and the background is the environment's radiance
    assert np.allclose(hdr[~body][:, :3], L, rtol=0.01)
    assert np.all(hdr[~body][:, 3] == 0.0)


def test_the_sky_lights_the_body_from_above_and_the_background_is_the_sky(session, tmp_path):
    dark = sphere_scene(session, tmp_path)
    session.renderer.render(dark)
    without = session.renderer.read_hdr()
    s = sphere_scene(session, tmp_path, **{"environment.map": "sky", "light.elevation": 40.0, "light.azimuth": 90.0})
    session.renderer.render(s)
    hdr = session.renderer.read_hdr()
    body = hdr[..., 3] > 0
    top, bottom = hdr[: SIZE // 3][body[: SIZE // 3]], hdr[2 * SIZE // 3:][body[2 * SIZE // 3:]]
    assert without[body][:, :3].max() < 1e-3
    # the upper half sees the blue sky, the lower the grey ground (lit by the sky and the sun): both light
    # the body, the upper half bluer
    assert top[:, :3].mean() > 0.05 and bottom[:, :3].mean() > 0.05
    assert (top[:, 2] / top[:, 0]).mean() > 1.5 * (bottom[:, 2] / bottom[:, 0]).mean()
    # behind the sphere: the sky above the horizon is blue-ish, brighter in blue than red
    sky = hdr[:SIZE // 6][~body[:SIZE // 6]][:, :3]
    assert sky.size and np.all(np.isfinite(sky)) and sky[:, 2].mean() > sky[:, 0].mean()


def test_rotation_turns_the_environment_about_up(session, tmp_path):
    """An environment bright toward +x only: the sphere's side toward +x (right in the image) is lit;
    turned by 180 degrees, the left side is."""
    img = np.full((32, 64, 3), 0.01)
    img[:, 24:40] = 2.0  # the centre columns face +x (README: the equirect convention)
    env = write_exr(tmp_path / "east.exr", img)
    means = []
    for rotation in (0.0, 180.0):
        s = sphere_scene(session, tmp_path, **{"environment.map": env, "environment.rotation": rotation,
                                               "environment.background": False})
        session.renderer.render(s)
        hdr = session.renderer.read_hdr()
        means.append((hdr[:, : SIZE // 3, 0].mean(), hdr[:, 2 * SIZE // 3:, 0].mean()))
    (left0, right0), (left1, right1) = means
    assert right0 > 3 * left0 and left1 > 3 * right1


def test_without_background_the_tonemap_shows_its_grey(session, tmp_path):
    env = write_exr(tmp_path / "grey.exr", np.full((32, 64, 3), 0.6))
    s = sphere_scene(session, tmp_path, **{"environment.map": env, "environment.background": False})
    session.renderer.render(s)
    hdr, ldr = session.renderer.read_hdr(), session.renderer.read_ldr()
    corner = ldr[:4, :4].reshape(-1, 3)
    assert np.all(hdr[:4, :4, :3] == 0.0) and np.all(corner == corner[0]) and corner[0].max() < 60


def test_a_bad_environment_file_is_bad_input(session, tmp_path):
    from glintview.errors import BadInput

    for path, needle in ((tmp_path / "missing.hdr", "no such file"), (tmp_path / "sky.jpg", "unknown")):
        s = sphere_scene(session, tmp_path, **{"environment.map": str(path)})
        with pytest.raises(BadInput, match=needle) as e:
            session.renderer.render(s)
        assert "environment.map" in str(e.value) and str(path) in str(e.value)
