"""tests/test_shading.py's crests without the environment: the shipped scenes are under a sky, which lights
every diffuse body by itself, so a crest the direct light's cosine left black would no longer show there.
Here the direct light (a point light at the eye, shadows off) is the only light."""

import pytest

from test_shading import _black_drawn


@pytest.mark.parametrize("name, camera", [("snow", "grazing"), ("car", "grazing")])
def test_no_pixel_lit_by_the_direct_light_alone_is_black(session, name, camera):
    base = session.load_scene(name)
    eye = "[" + ", ".join(repr(x) for x in base.camera(camera).position) + "]"
    scene = session.load_scene(name, ["material.method=smooth", "material.diffuse=0.5", "light.type=point",
                                      f"light.position={eye}", "light.intensity=100", "environment.map=none",
                                      "light.shadows=false"])
    black, drawn = _black_drawn(session, scene, camera, (160, 90))
    assert drawn > 1000
    assert black == 0, f"{name} ({camera}): {black} of {drawn} drawn pixels are black"
