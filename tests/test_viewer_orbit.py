"""The viewer's orbit camera: presets turn into orbits and back; orbit, pan and zoom behave."""

import math

import numpy as np
import pytest

from glintview.scene import Camera
from glintview.viewer.orbit import PITCH_LIMIT, Orbit

PRESETS = [
    Camera("isotropic", (0.0, 0.0, 8.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 30.0),  # head-on, up +y
    Camera("grazing", (0.0, -19.0, 0.6), (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 40.0),
    Camera("odd", (3.0, -2.0, 5.0), (1.0, 1.0, -0.5), (0.0, 0.0, 1.0), 55.0),
    Camera("ortho", (0.0, 5.0, 8.6), (0.0, 0.0, 0.0), (0.0, 0.86, -0.5), 45.0, True, 1.5, 1.5),
]


@pytest.mark.parametrize("cam", PRESETS, ids=lambda c: c.name)
def test_a_preset_round_trips(cam):
    back = Orbit.from_camera(cam).camera(cam.name)
    assert np.allclose(back.position, cam.position, atol=1e-9)
    assert np.allclose(back.target, cam.target)
    assert np.allclose(back.up, np.asarray(cam.up) / np.linalg.norm(cam.up))
    assert (back.fov, back.ortho, back.height, back.width) == (cam.fov, cam.ortho, cam.height, cam.width)


def test_head_on_preset_is_not_at_the_pole():
    # looking down -z with up +y: the pole is +y, so the pitch is 0, far from the clamp
    o = Orbit.from_camera(PRESETS[0])
    assert abs(o.pitch) < 1e-12


def test_orbit_keeps_target_and_distance_and_undoes():
    o = Orbit.from_camera(PRESETS[2])
    r = o.rotated(120.0, -45.0)
    assert np.allclose(r.target, o.target)
    assert math.isclose(float(np.linalg.norm(r.position() - np.asarray(r.target))), o.distance)
    assert not np.allclose(r.position(), o.position())
    back = r.rotated(-120.0, 45.0)
    assert np.allclose(back.position(), o.position(), atol=1e-9)


def test_pitch_is_clamped_off_the_pole():
    o = Orbit.from_camera(PRESETS[1]).rotated(0.0, 1e6)
    assert o.pitch == pytest.approx(PITCH_LIMIT)
    forward, right, up = o.frame()
    assert np.all(np.isfinite(right)) and abs(float(np.linalg.norm(right)) - 1.0) < 1e-9


def test_pan_moves_the_target_in_the_image_plane_by_the_pixel_footprint():
    o = Orbit.from_camera(PRESETS[1])
    h = 400.0
    p = o.panned(10.0, 0.0, h)
    delta = np.asarray(p.target) - np.asarray(o.target)
    forward, right, up = o.frame()
    assert abs(float(delta @ forward)) < 1e-12  # stays in the image plane
    k = 2.0 * o.distance * math.tan(math.radians(o.fov) / 2.0) / h
    assert np.allclose(delta, -right * 10.0 * k)  # drag right: the scene follows the cursor
    q = o.panned(0.0, 10.0, h)
    assert np.allclose(np.asarray(q.target) - np.asarray(o.target), up * 10.0 * k)
    assert np.allclose(p.direction(), o.direction())  # panning does not turn the camera


def test_zoom_perspective_and_orthographic():
    o = Orbit.from_camera(PRESETS[1])
    assert o.zoomed(1).distance < o.distance < o.zoomed(-1).distance
    assert o.zoomed(2).zoomed(-2).distance == pytest.approx(o.distance)
    ortho = Orbit.from_camera(PRESETS[3])
    z = ortho.zoomed(1)
    assert z.height < ortho.height and z.width / z.height == pytest.approx(ortho.width / ortho.height)
    assert z.distance == ortho.distance


def test_fov_is_clamped():
    o = Orbit.from_camera(PRESETS[0])
    assert o.with_fov(500).fov == 170.0 and o.with_fov(-3).fov == 1.0
