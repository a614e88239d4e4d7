"""Known-answer scenes: the smooth BRDF on the probe equals the analytic Cook-Torrance value."""

import contextlib
import math

import numpy as np
import pytest

from glintview import ruler
from glintview.params import light_direction


def beckmann_lambda(w, alpha):
    # Walter et al. 2007's rational approximation, as shaders/lib/beckmann.glsl
    sin2 = max(1 - w[2] ** 2, 0.0)
    if sin2 <= 1e-12:
        return 0.0
    a2 = (w[0] ** 2 * alpha[0] ** 2 + w[1] ** 2 * alpha[1] ** 2) / sin2
    a = abs(w[2]) / (math.sqrt(a2) * math.sqrt(sin2))
    return 0.0 if a >= 1.6 else (1 - 1.259 * a + 0.396 * a * a) / (3.535 * a + 2.181 * a * a)


def cook_torrance(values):
    """Outgoing radiance of the probe under its directional light, in numpy (float64)."""
    tilt = math.radians(values["probe.tilt"])
    wo = np.array([0.0, math.sin(tilt), math.cos(tilt)])
    wi = np.array(light_direction(values["light.elevation"], values["light.azimuth"]))
    wm = (wo + wi) / np.linalg.norm(wo + wi)
    ag = values["material.roughness"]
    d = ruler.p22((-wm[0] / wm[2], -wm[1] / wm[2]), ag) / wm[2] ** 4
    g = 1 / (1 + beckmann_lambda(wo, ag) + beckmann_lambda(wi, ag))
    f0 = np.array(values["material.f0"])
    f = f0 + (1 - f0) * (1 - float(wo @ wm)) ** 5
    radiance = np.array(values["light.color"]) * values["light.intensity"]
    return f * g * d / (4 * wo[2] * wi[2]) * radiance * wi[2]


CASES = [
    {},
    {"probe.tilt": 45.0, "light.elevation": 50.0, "light.azimuth": -80.0},
    {"material.roughness": [0.5, 0.15], "material.micro_roughness": [0.1, 0.05], "light.azimuth": 20.0,
     "light.elevation": 60.0, "material.f0": [0.9, 0.6, 0.3]},
    {"probe.tilt": 70.0, "light.elevation": 30.0, "light.azimuth": -90.0, "light.color": [1.0, 0.5, 0.25]},
]


@pytest.mark.parametrize("changes", CASES)
def test_smooth_brdf_matches_cook_torrance(session, changes):
    scene = session.load_scene("probe").with_values({**changes, "material.method": "smooth"})
    session.renderer.render(scene, None, (64, 64))
    img = session.renderer.read_hdr()
    expected = cook_torrance(scene.values)
    assert np.allclose(img[..., :3], expected, rtol=2e-5, atol=1e-7), (img[32, 32, :3], expected)
    # A: the footprint in uv units^2 (shade.frag): extent / 64 along u, extent / (64 cos tilt) along v
    e, t = scene.values["probe.extent"], math.radians(scene.values["probe.tilt"])
    assert np.allclose(img[..., 3], e * e / (64 * 64 * math.cos(t)), rtol=1e-3)


@pytest.mark.parametrize("changes", CASES)
def test_smooth_ndf_ratio_is_one(session, changes):
    scene = session.load_scene("probe").with_values({**changes, "material.method": "smooth", "render.view": "ndf-ratio"})
    session.renderer.render(scene, None, (64, 64))
    assert np.abs(session.renderer.read_hdr()[..., 0] - 1.0).max() < 1e-5


class _SampleCounter:
    """A 'timer' that counts the samples each pass lets through (GL_SAMPLES_PASSED)."""

    def __init__(self, ctx):
        self.ctx, self.samples = ctx, {}

    @contextlib.contextmanager
    def section(self, name):
        q = self.ctx.query(samples=True)
        with q:
            yield
        self.samples[name] = q.samples


def test_depth_prepass_shades_each_pixel_once(session):
    # an arcade seen along its length: many surfaces behind each pixel
    from glintview.scene import parse

    data = {"geometry": {"generator": "sponza"},
            "camera": {"along": {"position": [-14.0, 0.0, 2.0], "target": [14.0, 0.0, 3.0]}},
            "material": {"method": "smooth"}}
    scene = parse(data, session.registry, "inline")
    counter = _SampleCounter(session.ctx)
    old, session.renderer.timer = session.renderer.timer, counter
    try:
        session.renderer.render(scene, None, (96, 64))
    finally:
        session.renderer.timer = old
    pixels = 96 * 64
    assert counter.samples["depth"] > 1.5 * pixels, "the view should have overdraw for this test to mean anything"
    assert 0 < counter.samples["shade"] <= pixels
