"""Material maps (glintview/maps.py, shaders/lib/maps.glsl): each changes the image where it is not
constant and only there, by its rule (data maps scale, colour maps replace)."""

import numpy as np
import pytest
from PIL import Image

from glintview import maps, scene as scene_mod

SIZE = 128  # the quad fills the image: pixel column x sees map u = (x + 0.5) / SIZE


def quad_scene(session, **values):
    """An orthographic view straight down on a unit-uv quad, lit from 60 degrees."""
    data = {
        "geometry": {"generator": "quad", "args": {"width": 2.0, "height": 2.0}},
        "camera": {"top": {"position": [0.0, 0.0, 4.0], "target": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0],
                           "ortho": True, "height": 2.0, "width": 2.0}},
        "light": {"elevation": 75.0, "azimuth": 90.0},
        "material": {"method": "fpp", "density": 2e6, "roughness": 0.3, "micro_roughness": 0.06,
                     "diffuse": 0.2, "uv_scale": 4.0},
        "render": {"size": [SIZE, SIZE]},
    }
    s = scene_mod.parse(data, session.registry, "test scene")
    return s.with_values(values) if values else s


def render(session, scene):
    session.renderer.render(scene)
    return session.renderer.read_hdr()[..., :3].astype(np.float64)


def halves(tmp_path, name, left, right, mode):
    """A map: ``left`` over u < 1/2, ``right`` over u >= 1/2 (values 0..1, grey or RGB)."""
    a = np.zeros((8, 64, 3 if mode == "RGB" else 1))
    a[:, :32] = left
    a[:, 32:] = right
    img = (a * 255 + 0.5).astype(np.uint8)
    path = tmp_path / f"{name}.png"
    Image.fromarray(img[..., 0] if mode == "L" else img, mode).save(path)
    return str(path)


# columns clear of the two edges where bilinear filtering mixes the halves
# (u = 1/2, and u = 0 = 1 through the wrap): 8 pixels = 4 map texels
LEFT = slice(8, SIZE // 2 - 8)
RIGHT = slice(SIZE // 2 + 8, SIZE - 8)

CASES = [  # map, its value on the left (the right is the identity: 1 for data maps, the parameter for colour maps)
    ("material.density_map", 0.25, 1.0, "L"),
    ("material.roughness_map", 0.5, 1.0, "L"),
    ("material.micro_roughness_map", 0.5, 1.0, "L"),
    ("material.diffuse_map", (0.9, 0.1, 0.1), None, "RGB"),
    ("material.f0_map", (0.2, 0.9, 0.2), None, "RGB"),
]


@pytest.mark.parametrize("key,left,right,mode", CASES, ids=[c[0].split(".")[1] for c in CASES])
def test_a_map_changes_the_image_where_it_is_not_constant_and_only_there(session, tmp_path, key, left, right, mode):
    base = quad_scene(session)
    if right is None:  # a colour map replaces: its right half is the parameter's own value, as sRGB
        linear = np.array(base.values[key.removesuffix("_map")])
        right = np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * linear ** (1 / 2.4) - 0.055)
        # 8-bit sRGB cannot hold the parameter exactly: give the scene the value the map holds
        held = np.round(right * 255) / 255
        lin = np.where(held <= 0.04045, held / 12.92, ((held + 0.055) / 1.055) ** 2.4)
        base = base.with_values({key.removesuffix("_map"): tuple(float(x) for x in lin)})
    without = render(session, base)
    path = halves(tmp_path, key.split(".")[1], left, right, mode)
    with_map = render(session, base.with_values({key: path}))
    # the identity half: the same image (within float rounding of the 8-bit map's texels: 1/255 steps
    # are exact for 255/255, and the colour halves hold the parameter's own 8-bit value)
    assert np.allclose(with_map[:, RIGHT], without[:, RIGHT], rtol=2e-5, atol=1e-6)
    # the other half changes
    changed = np.abs(with_map[:, LEFT] - without[:, LEFT]).max(axis=2) > 1e-4
    assert changed.mean() > 0.2, f"{key}: only {changed.mean():.1%} of the mapped half changed"


def test_the_density_map_weights_the_specular_exactly(session, tmp_path):
    """smooth has no count: the density map's value is then exactly the specular's weight."""
    s = quad_scene(session, **{"material.method": "smooth", "material.diffuse": 0.0})
    full = render(session, s)
    path = halves(tmp_path, "density", 0.5, 1.0, "L")
    half = render(session, s.with_values({"material.density_map": path}))
    held = np.round(0.5 * 255) / 255  # the 8-bit map's value
    assert np.allclose(half[:, LEFT], held * full[:, LEFT], rtol=1e-5)
    assert np.allclose(half[:, RIGHT], full[:, RIGHT], rtol=1e-6)


def test_a_zero_density_map_leaves_no_glint_and_a_half_one_half_the_glints(session, tmp_path):
    """fpp, at N P_g of about 8 per pixel: where the map is 0, the specular is 0; where it is 1/2, the mean
    of D~ is half, within its sampling error (derived below)."""
    s = quad_scene(session, **{"material.diffuse": 0.0, "material.density": 4e5})
    path = halves(tmp_path, "density", 0.0, 1.0, "L")
    img = render(session, s.with_values({"material.density_map": path}))
    assert img[:, LEFT].max() == 0.0
    assert img[:, RIGHT].max() > 0.0
    path = halves(tmp_path, "density2", 0.5, 1.0, "L")
    img = render(session, s.with_values({"material.density_map": path}))[..., 1]
    held = np.round(0.5 * 255) / 255
    a, b = img[:, LEFT], img[:, RIGHT]
    # Each pixel's specular is K / (N A) D_l(0) with K binomial; with the counts of neighbours
    # independent (fpp: no neighbour correlation), the mean of n pixels has relative standard error
    # contrast / sqrt(n), contrast = sd / mean per pixel, measured here from the images themselves.
    # The ratio's relative error adds both in quadrature; 5 standard errors.
    se = np.hypot(a.std() / a.mean() / np.sqrt(a.size), b.std() / b.mean() / np.sqrt(b.size))
    assert a.mean() / b.mean() == pytest.approx(held, rel=5 * se)


def test_maps_are_program_variants_and_read_once(session, tmp_path):
    s = quad_scene(session)
    path = halves(tmp_path, "rough", 0.5, 1.0, "L")
    assert maps.defines(s.values) == {}
    assert maps.defines(s.with_values({"material.roughness_map": path}).values) == {"MAP_ROUGHNESS": 1}
    r = session.renderer
    render(session, s.with_values({"material.roughness_map": path}))
    n = len(r.maps._textures)
    render(session, s.with_values({"material.roughness_map": path}))
    assert len(r.maps._textures) == n  # the same file: the same texture
    # an edited file makes a new texture and frees the old one
    halves(tmp_path, "rough", 0.25, 1.0, "L")
    import os
    os.utime(path, ns=(1, 1))
    render(session, s.with_values({"material.roughness_map": path}))
    assert len(r.maps._textures) == n


def test_a_scene_file_names_a_map_relative_to_itself(session, tmp_path):
    halves(tmp_path, "glitter", 0.0, 1.0, "L")
    f = tmp_path / "look.toml"
    f.write_text('[geometry]\ngenerator = "quad"\n[camera.top]\nposition = [0, 0, 4]\nup = [0, 1, 0]\n'
                 '[material]\ndensity_map = "glitter.png"\n')
    s = scene_mod.load(f, session.registry)
    assert s.values["material.density_map"] == str(tmp_path / "glitter.png")
    # written back relative to wherever it is saved
    sub = tmp_path / "presets"
    sub.mkdir()
    scene_mod.save(s, session.registry, sub / "p.toml")
    assert 'density_map = "../glitter.png"' in (sub / "p.toml").read_text()
    assert scene_mod.load(sub / "p.toml", session.registry).values["material.density_map"] == \
        str(tmp_path / "glitter.png")
