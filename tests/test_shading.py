"""The shading pass where the interpolated normal faces away from the viewer or the light.

Smooth meshes have such pixels at every crest and silhouette (the snow's
drifts, the car's flanks). A diffuse body there is lit like any other
surface the light reaches; only the specular term, which has no valid frame,
is zero. Before this was handled, the whole pixel was zeroed: 13 black
pixels in the default 640x360 snow image, 189 on the car from its grazing
camera under a headlight.
"""

import numpy as np
import pytest


def _black_drawn(session, scene, camera, size):
    session.renderer.render(scene, camera, size)
    hdr = session.renderer.read_hdr()
    drawn = hdr[..., 3] > 0
    return int((drawn & (hdr[..., :3].max(axis=-1) <= 0.0)).sum()), int(drawn.sum())


@pytest.mark.parametrize("name, camera", [("snow", "grazing"), ("car", "grazing")])
@pytest.mark.parametrize("method", ["smooth", "zk16"])
def test_no_lit_pixel_of_a_diffuse_body_is_black(session, name, camera, method):
    # A point light at the eye lights every triangle the camera sees (the
    # direction to the light is the direction to the viewer), so every drawn
    # pixel of a diffuse body must have some radiance. Without the handling,
    # snow (grazing) has 2 black pixels at this size and the car 12.
    base = session.load_scene(name)
    eye = "[" + ", ".join(repr(x) for x in base.camera(camera).position) + "]"
    scene = session.load_scene(name, [f"material.method={method}", "material.diffuse=0.5", "light.type=point",
                                      f"light.position={eye}", "light.intensity=100"])
    black, drawn = _black_drawn(session, scene, camera, (160, 90))
    assert drawn > 1000
    assert black == 0, f"{name} ({camera}, {method}): {black} of {drawn} drawn pixels are black"


def test_default_snow_image_has_no_black_pixel(session):
    # The image `make run` shows (snow, its default camera: grazing) under its own low sun.
    scene = session.load_scene("snow", ["material.method=smooth"])
    black, drawn = _black_drawn(session, scene, None, (320, 180))
    assert drawn > 10000
    assert black == 0, f"snow: {black} of {drawn} drawn pixels are black"
