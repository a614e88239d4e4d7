"""More known answers of the smooth BRDF (tests/test_render.py's Cook-Torrance in numpy): where the
height-correlated Smith G differs from the separable one, and a point light's inverse-square falloff."""

import math

import numpy as np

from glintview.params import light_direction
from test_render import beckmann_lambda, cook_torrance


def test_grazing_view_and_light_use_the_height_correlated_smith_g(session):
    # At a grazing view and light on a rough surface both Smith Lambdas are large, so
    # 1 / (1 + L_o + L_i) and 1 / ((1 + L_o)(1 + L_i)) differ by several percent; test_render's
    # cases keep one Lambda near 0, where the two are equal.
    changes = {"material.method": "smooth", "material.roughness": [0.5, 0.5], "material.micro_roughness": [0.1, 0.1],
               "probe.tilt": 80.0, "light.elevation": 10.0, "light.azimuth": -90.0}  # the view's mirror: wm = n
    scene = session.load_scene("probe").with_values(changes)
    v = scene.values
    tilt = math.radians(v["probe.tilt"])
    wo = np.array([0.0, math.sin(tilt), math.cos(tilt)])
    wi = np.array(light_direction(v["light.elevation"], v["light.azimuth"]))
    lo, li = beckmann_lambda(wo, v["material.roughness"]), beckmann_lambda(wi, v["material.roughness"])
    correlated, separable = 1 / (1 + lo + li), 1 / ((1 + lo) * (1 + li))
    assert abs(correlated / separable - 1) > 0.02, (lo, li)  # the case tells the two apart
    session.renderer.render(scene, None, (32, 32))
    img = session.renderer.read_hdr()
    expected = cook_torrance(v)
    assert expected.min() > 1e-3, expected  # the half vector at the normal: a bright highlight, not ~0
    assert np.allclose(img[..., :3], expected, rtol=2e-5, atol=1e-7), (img[16, 16, :3], expected)


def test_a_point_light_falls_off_with_the_square_of_its_distance(session):
    # The probe plane is centred on the world origin; a point light twice as far along the same ray
    # from the origin lights the pixels there from the same direction, with a quarter of the
    # irradiance. The central 2x2 pixels lie half a pixel (1/64 of the plane) from the origin, where
    # the direction changes by under 1e-3 of a radian: the ratio is 4 to well within 1%.
    base = session.load_scene("probe").with_values({"material.method": "smooth", "light.type": "point",
                                                    "light.intensity": 10.0})
    centre = []
    for pos in ((0.0, 0.6, 2.0), (0.0, 1.2, 4.0)):
        session.renderer.render(base.with_values({"light.position": pos}), None, (32, 32))
        img = session.renderer.read_hdr()
        centre.append(img[15:17, 15:17, :3].mean())
    assert centre[1] > 0
    assert abs(centre[0] / centre[1] - 4.0) < 0.04, centre
