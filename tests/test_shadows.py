"""Shadows from the glint light (lib/shadow.glsl, glintview/shadows.py): no glint where the light is blocked."""

import math

import numpy as np
import pytest

from glintview import geometry, scene as scene_mod
from glintview.geometry import mesh as mesh_mod
from glintview.params import light_of
from glintview.shadows import shadow_camera

SIZE = 128  # the image covers x, y in [-1, 1]: pixel (row, col) at x = -1 + (col + 0.5) / 64


def _blocker(height: float = 0.5, side: float = 0.5):
    """A 2 x 2 ground quad and, ``height`` above its centre, a ``side`` x ``side`` square."""
    ground = geometry.build("quad", {"width": 2.0, "height": 2.0})
    lid = geometry.build("quad", {"width": side, "height": side})
    lid = mesh_mod.from_arrays(lid.positions + np.array([0.0, 0.0, height], "f4"), lid.normals, lid.tangents,
                               lid.uvs, lid.indices)
    return mesh_mod.merge([ground, lid])


@pytest.fixture(autouse=True, scope="module")
def _blocker_generator():
    """The test's generator, registered for this module only (the scene reference lists the registry's)."""
    geometry.generator("test_blocker")(_blocker)
    yield
    geometry._GENERATORS.pop("test_blocker", None)


def blocker_scene(session, shadows: bool, **values):
    data = {
        "geometry": {"generator": "test_blocker"},
        "camera": {"top": {"position": [0.0, 0.0, 4.0], "up": [0.0, 1.0, 0.0], "ortho": True, "height": 2.0,
                           "width": 2.0}},
        # toward +x at 45 degrees: the square's shadow falls 0.5 toward -x, beside the square itself
        "light": {"elevation": 45.0, "azimuth": 0.0, "shadows": shadows},
        "material": {"method": "fpp", "density": 2e7, "roughness": 0.3, "micro_roughness": 0.06, "diffuse": 0.0},
        "render": {"size": [SIZE, SIZE]},
    }
    s = scene_mod.parse(data, session.registry, "shadow test scene")
    return s.with_values(values) if values else s


def region(img, x0, x1, y0, y1):
    cols = slice(int((x0 + 1) * SIZE / 2), int((x1 + 1) * SIZE / 2))
    rows = slice(int((1 - y1) * SIZE / 2), int((1 - y0) * SIZE / 2))  # top row first
    return img[rows, cols]


# the umbra: x in [-0.75, -0.25], y in [-0.25, 0.25], less a margin of the filter's reach (4 texels of a
# 2048 map over the scene's 2.9-unit bounding sphere: 0.006) and of the bias; a lit control of the same size
UMBRA = (-0.7, -0.3, -0.2, 0.2)
LIT = (-0.7, -0.3, 0.45, 0.85)


@pytest.mark.parametrize("method", ["fpp", "zk16", "smooth"])
def test_no_glint_where_the_light_is_blocked(session, method):
    r = session.renderer
    r.render(blocker_scene(session, True, **{"material.method": method}))
    shadowed = r.read_hdr()[..., :3]
    r.render(blocker_scene(session, False, **{"material.method": method}))
    unshadowed = r.read_hdr()[..., :3]
    assert region(shadowed, *UMBRA).max() == 0.0
    # the test can fail: without shadows the same pixels glint, and the lit control glints either way
    assert region(unshadowed, *UMBRA).max() > 0.0
    assert region(shadowed, *LIT).max() > 0.0
    assert np.array_equal(region(shadowed, *LIT), region(unshadowed, *LIT))


def test_a_point_light_casts_the_shadow_too(session):
    s = blocker_scene(session, True, **{"light.type": "point", "light.position": (2.0, 0.0, 2.0),
                                        "light.intensity": 20.0})
    r = session.renderer
    r.render(s)
    img = r.read_hdr()[..., :3]
    # from (2, 0, 2) the square's edges at x = -0.25, 0.25 (height 0.5) project to x = -1.0 and -0.33
    assert region(img, -0.9, -0.45, -0.15, 0.15).max() == 0.0
    assert region(img, 0.4, 0.9, 0.45, 0.85).max() > 0.0


def test_the_shadow_camera_holds_the_bounding_sphere():
    for light in (light_of({"light.type": "directional", "light.elevation": 30.0, "light.azimuth": 70.0,
                            "light.position": (0, 0, 0), "light.intensity": 1.0, "light.color": (1, 1, 1)}),
                  light_of({"light.type": "point", "light.elevation": 0.0, "light.azimuth": 0.0,
                            "light.position": (3.0, -2.0, 4.0), "light.intensity": 1.0, "light.color": (1, 1, 1)})):
        centre, radius = np.array([0.3, -0.2, 0.1]), 1.5
        cam = shadow_camera(light, centre, radius, 1024)
        m = cam.view_proj.astype(np.float64)
        rng = np.random.default_rng(3)
        d = rng.normal(size=(2000, 3))
        p = centre + radius * d / np.linalg.norm(d, axis=1, keepdims=True)
        clip = np.c_[p, np.ones(len(p))] @ m  # row vectors, as pyrr's matrices
        ndc = clip[:, :3] / clip[:, 3:]
        assert np.all(np.abs(ndc) <= 1.0 + 1e-6), light.kind
        assert cam.texel > 0 and math.isfinite(cam.texel)


def test_the_shadow_pass_is_timed_on_its_own_row(session):
    from glintview.timing import WallTimer

    timer = WallTimer(session.ctx)
    old = session.renderer.timer
    session.renderer.timer = timer
    try:
        session.renderer.render(blocker_scene(session, True))
        session.renderer.render(blocker_scene(session, True))
    finally:
        session.renderer.timer = old
    assert "shadow" in timer.samples and "shade" in timer.samples
