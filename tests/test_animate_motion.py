"""Motions (glintview/animate/motion.py) and the [animation] table (table.py), without GL."""

import math
from pathlib import Path

import numpy as np
import pytest

from glintview import paths, scene as scene_mod
from glintview.animate import motion, table
from glintview.errors import BadInput
from glintview.registry import catalog

REG = catalog(paths.shaders_root()).registry

PATH_SCENE = """
[geometry]
generator = "plane"
[camera.a]
position = [0.0, -10.0, 5.0]
[camera.b]
position = [0.0, -2.0, 1.0]
target = [0.0, 1.0, 0.0]
[animation]
motion = "camera"
fps = 2
interpolation = "{interp}"
camera = [
  {{ time = 0.0, position = [0.0, -10.0, 5.0], target = [0.0, 0.0, 0.0] }},
  {{ time = 1.0, position = [5.0, -5.0, 4.0], target = [0.0, 0.0, 0.5] }},
  {{ time = 3.0, position = [8.0, 2.0, 3.0] }},
]
"""


def _scene(text, tmp_path, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return scene_mod.load(p, REG)


@pytest.mark.parametrize("interp", ["linear", "catmull-rom"])
def test_a_camera_path_passes_through_its_keys(tmp_path, interp):
    s = _scene(PATH_SCENE.format(interp=interp), tmp_path)
    m = motion.build(s.animation, s, None, (64, 64))
    assert m.frames == 7  # 3 seconds at 2 fps, both ends
    # keys at t = 0, 1, 3 fall on frames 0, 2, 6; a key without target keeps the base camera's
    for frame, key in zip((0, 2, 6), s.animation.camera):
        cam = m.step(frame).camera
        assert np.allclose(cam.position, key.position, atol=1e-9)
        assert np.allclose(cam.target, key.target if key.target is not None else s.camera(None).target, atol=1e-9)
    # --frames 13: the same path, twice as many frames; the keys move to frames 0, 4, 12
    m13 = motion.build(s.animation, s, None, (64, 64), frames=13)
    assert np.allclose(m13.step(4).camera.position, s.animation.camera[1].position)


def test_orbit_dolly_ramp_and_slide():
    import tomllib

    snow = scene_mod.load(paths.scenes_root() / "snow.toml", REG)
    base = snow.camera("grazing")
    o = motion.orbit(base, 360.0, 8)
    r0 = np.linalg.norm(np.subtract(base.position, base.target))
    p2 = o.step(2).camera.position
    assert np.linalg.norm(np.subtract(p2, base.target)) == pytest.approx(r0)  # on the circle
    assert p2[2] == pytest.approx(base.position[2])  # about the up axis (+z): the height stays
    assert np.allclose(o.step(0).camera.position, base.position)  # a loop: frame 8 would be frame 0
    d = motion.dolly(snow.camera("isotropic"), base, 5)
    assert np.allclose(d.step(0).camera.position, snow.camera("isotropic").position)
    assert np.allclose(d.step(4).camera.position, base.position) and d.step(4).camera.fov == pytest.approx(base.fov)
    # a log-scale parameter ramps geometrically: the middle frame of 1e5 .. 1e9 is 1e7
    rm = motion.ramp(REG, table.check_ramp("material.density", 1e5, 1e9, REG, "t", "ramp"), 5)
    assert rm.step(2).changes["material.density"] == pytest.approx(1e7)
    lin = motion.ramp(REG, table.check_ramp("material.roughness", 0.2, [0.4, 0.6], REG, "t", "ramp"), 3)
    assert lin.step(1).changes["material.roughness"] == pytest.approx((0.3, 0.4))
    probe = scene_mod.load(paths.scenes_root() / "probe.toml", REG)
    sl = motion.slide(probe, 0.125, 128, 9)
    assert sl.step(8).changes["probe.uv_offset"] == pytest.approx(8 * 0.125 / 128)
    assert sl.delta == pytest.approx(1 - (7 / 8) ** 2)
    with pytest.raises(BadInput, match="probe"):
        motion.slide(snow, 0.125, 128, 9)


def test_scenes_without_a_table_orbit_and_the_probe_slides():
    probe = scene_mod.load(paths.scenes_root() / "probe.toml", REG)
    fullscreen = scene_mod.load(paths.scenes_root() / "fullscreen.toml", REG)
    if probe.animation is None:
        assert motion.default_animation(probe).motion == "slide"
    if fullscreen.animation is None:
        assert motion.default_animation(fullscreen).motion == "orbit"


BROKEN = [
    ('motion = "camera"\ncamera = [ { time = 0.0, position = [0.0, 1.0, 2.0] }, '
     '{ time = 0.0, position = [1.0, 1.0, 2.0] } ]', "animation.camera[2].time"),
    ('motion = "camera"\ncamera = [ { time = 0.0, position = [0.0, 1.0] }, { time = 1.0, position = [1.0, 1.0, 2.0] } ]',
     "animation.camera[1].position"),
    ('motion = "camera"\ncamera = [ { time = 0.0, position = [0.0, 1.0, 2.0], fov = 3 }, '
     '{ time = 1.0, position = [1.0, 1.0, 2.0] } ]', "animation.camera[1].fov"),
    ('motion = "light"', "animation.light"),
    ('motion = "light"\nlight = [ { time = 0.0, elevation = 100.0, azimuth = 0.0 }, '
     '{ time = 1.0, elevation = 10.0, azimuth = 0.0 } ]', "animation.light[1].elevation"),
    ('motion = "spin"', "animation.motion"),
    ('motion = "orbit"\nspeed = 3', "animation.speed"),
    ('motion = "ramp"\nramp = { key = "material.densty", from = 1.0, to = 2.0 }', "material.densty"),
    ('motion = "ramp"\nramp = { key = "light.type", from = "point", to = "directional" }', "light.type"),
    ('motion = "dolly"\ndolly = ["a", "c"]', "animation.dolly"),
    ('motion = "slide"', "animation.motion"),
    ('motion = "orbit"\nframes = 1', "animation.frames"),
]


@pytest.mark.parametrize("body,key", BROKEN)
def test_a_broken_animation_table_names_the_key(tmp_path, body, key):
    text = PATH_SCENE.split("[animation]")[0] + "[animation]\n" + body + "\n"
    with pytest.raises(BadInput) as e:
        _scene(text, tmp_path)
    assert key in str(e.value) and "s.toml" in str(e.value)


def test_every_shipped_scene_declares_a_default_animation():
    # make demo renders these: each scene's [animation] table builds a motion of two frames or more
    for path in sorted(paths.scenes_root().glob("*.toml")):
        s = scene_mod.load(path, REG)
        assert s.animation is not None, path.name
        m = motion.build(s.animation, s, None, s.size)
        assert m.frames >= 2 and m.kind == s.animation.motion
        m.step(m.frames - 1)
