"""The texels-per-pixel readout (glintview/viewer/texels.py) and the footprint it reads (the beauty view's alpha)."""

import math

import numpy as np

from glintview.viewer import texels


def values(**kw):
    v = {"material.density": 1e6, "material.uv_scale": (1.0, 1.0), "material.density_map": "",
         "material.roughness_map": "", "material.micro_roughness_map": "", "material.diffuse_map": "",
         "material.f0_map": ""}
    v.update(kw)
    return v


def test_the_readout_states_width_microdetails_and_map_texels():
    area = (1 / 256) ** 2  # a pixel 1/256 uv wide
    line = texels.readout(area, values(), {})
    assert "3.91e-03 uv wide" in line and "N_mu A = 15.3 microdetails" in line and "map" not in line
    # a 512-texel map read in the mesh's uv; the glints' uv scaled by 4: a pixel is 1/1024 of the map's uv
    line = texels.readout(area, values(**{"material.uv_scale": (4.0, 4.0), "material.density_map": "/m.png"}),
                          {"material.density_map": (512, 512)})
    assert "density map 0.5 texels" in line
    assert texels.readout(0.0, values(), {}) == "centre pixel: no surface"
    assert texels.readout(None, values(), {}) == "centre pixel: no surface"


def test_the_footprint_in_alpha_follows_uv_scale(session):
    scene = session.load_scene("probe")
    areas = []
    for scale in (1.0, 3.0):
        session.renderer.render(scene.with_values({"material.uv_scale": scale}), None, (32, 32))
        areas.append(float(np.median(session.renderer.read_hdr()[..., 3])))
    assert areas[1] / areas[0] == __import__("pytest").approx(9.0, rel=1e-3)
    assert math.isclose(areas[0], (scene.values["probe.extent"] / 32) ** 2, rel_tol=1e-3)
