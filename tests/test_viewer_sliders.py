"""Slider position <-> parameter value from the declaration (log and linear), and the panel layout."""

import math

import pytest

from glintview import paths
from glintview.params import Param
from glintview.registry import catalog
from glintview.scene import load
from glintview.viewer import layout, sliders
from glintview.viewer.model import ViewerModel


@pytest.fixture(scope="module")
def cat():
    return catalog(paths.shaders_root())


def test_log_scale_spaces_decades_evenly(cat):
    density = cat.registry["material.density"]
    assert density.scale == "log"
    assert sliders.value_at(density, 0.0) == density.lo
    assert sliders.value_at(density, 1.0) == density.hi
    assert sliders.value_at(density, 0.5) == pytest.approx(math.sqrt(density.lo * density.hi), rel=1e-9)
    # equal slider steps are equal factors
    a, b, c = (sliders.value_at(density, t) for t in (0.2, 0.4, 0.6))
    assert b / a == pytest.approx(c / b, rel=1e-9)


def test_linear_scale(cat):
    rand = cat.registry["material.density_randomization"]
    assert rand.scale == "linear"
    assert sliders.value_at(rand, 0.5) == pytest.approx((rand.lo + rand.hi) / 2)
    assert sliders.position(rand, rand.lo) == 0.0 and sliders.position(rand, rand.hi) == 1.0


@pytest.mark.parametrize("key", ["material.density", "material.micro_roughness", "material.max_anisotropy",
                                 "material.roughness", "light.elevation", "render.exposure", "light.intensity"])
@pytest.mark.parametrize("t", [0.0, 0.013, 0.25, 0.5, 0.77, 1.0])
def test_position_inverts_value(cat, key, t):
    p = cat.registry[key]
    v = sliders.value_at(p, t)
    assert p.lo <= v <= p.hi
    p.parse(v, "test")  # always a value the declaration accepts
    assert sliders.position(p, v) == pytest.approx(t, abs=1e-9)


def test_log_range_from_zero_has_an_off_position(cat):
    intensity = Param("light.power", "float", 1.0, "a log range that starts at zero", lo=0.0, hi=1e6, scale="log")
    assert sliders.value_at(intensity, 0.0) == 0.0
    assert sliders.position(intensity, 0.0) == 0.0
    assert sliders.value_at(intensity, 1e-6) > 0.0


def test_positions_are_clamped_and_ints_rounded():
    p = Param("x.count", "int", 3, "a count", lo=1, hi=9)
    assert sliders.value_at(p, 0.49) == 5 and isinstance(sliders.value_at(p, 0.49), int)
    assert sliders.value_at(p, -3) == 1 and sliders.value_at(p, 7) == 9
    assert sliders.position(p, 100) == 1.0


def test_every_declared_parameter_has_a_widget_and_a_section(cat):
    for p in cat.registry:
        assert sliders.widget(p) in ("slider", "field", "checkbox", "combo", "colour", "vector", "path")
    reg = cat.registry
    for method in cat.methods:
        seen = set()
        for light in ("directional", "point"):
            values = dict(reg.defaults()) | {"light.type": light, "light.shadows": True, "environment.map": "sky"}
            for s in layout.sections(reg, method, True, values):
                seen |= {p.key for p in s.params}
        expected = {p.key for p in reg if p.key.count(".") == 1 or p.key.startswith(f"material.{method}.")}
        assert seen == expected, f"{method}: panel misses {expected - seen} or shows {seen - expected}"
    # the core sliders the issue names are sliders, with the declared scale
    assert sliders.widget(reg["material.density"]) == "slider" and reg["material.density"].scale == "log"
    for key in ("material.roughness", "material.micro_roughness", "material.density_randomization",
                "material.max_anisotropy", "light.elevation", "light.azimuth", "light.intensity", "render.exposure"):
        assert sliders.widget(reg[key]) == "slider", key


def test_method_switches_follow_the_selected_method(cat):
    reg = cat.registry
    for method, m in cat.methods.items():
        secs = {s.key: s for s in layout.sections(reg, method, False)}
        own = secs.get(f"material.{method}")
        assert (own is None) == (not m.params)
        if own:
            assert [p.key for p in own.params] == [p.key for p in m.params]
        assert "probe" not in secs  # a non-probe scene has no probe plane
    method_param = reg["material.method"]
    assert set(method_param.choices) == set(cat.methods)


def test_apply_slider_linked_and_unlinked_pairs(cat):
    scene = load(paths.scenes_root() / "fullscreen.toml", cat.registry)
    model = ViewerModel(scene, cat.registry)
    rough = cat.registry["material.roughness"]
    sliders.apply_slider(model, rough, sliders.position(rough, 0.5))
    assert model.get("material.roughness") == pytest.approx((0.5, 0.5))
    sliders.apply_slider(model, rough, sliders.position(rough, 0.2), axis=1, linked=False)
    assert model.get("material.roughness") == pytest.approx((0.5, 0.2))
    dens = cat.registry["material.density"]
    before = model.revision
    sliders.apply_slider(model, dens, 0.75)
    assert model.get("material.density") == pytest.approx(sliders.value_at(dens, 0.75))
    assert model.revision > before
