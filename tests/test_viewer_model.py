"""The viewer's model (constraints as hints, A/B sides), refinement policy, A/B split, legend, scripts."""

import pytest

from glintview import paths, views
from glintview.errors import BadInput
from glintview.params import check_constraints
from glintview.registry import catalog
from glintview.scene import load
from glintview.viewer import compare, legend, reload, script
from glintview.viewer.model import MICRO, ROUGHNESS, ViewerModel
from glintview.viewer.refine import Refiner


@pytest.fixture(scope="module")
def cat():
    return catalog(paths.shaders_root())


@pytest.fixture
def model(cat):
    m = ViewerModel(load(paths.scenes_root() / "fullscreen.toml", cat.registry), cat.registry)
    m.set("material.method", "zk16", "A")  # these tests use zk16's switches (the scene's default is fpp)
    m.copy_side("A", "B")
    return m


def test_a_b_against_the_talk_in_one_call(cat):
    m = ViewerModel(load(paths.scenes_root() / "fullscreen.toml", cat.registry), cat.registry)
    assert m.get("material.method", "A") == "fpp"
    m.set("material.density", 3e5)
    m.compare_with("zk16")
    assert m.compare and m.get("material.method", "B") == "zk16" and m.get("material.method", "A") == "fpp"
    assert m.get("material.density", "B") == 3e5  # B starts as a copy of A


# ---------------------------------------------------------------- constraints
def test_micro_roughness_is_held_below_roughness_with_a_hint(model):
    model.set(ROUGHNESS, (0.3, 0.3))
    hint = model.set(MICRO, (0.5, 0.1))  # above alpha_g on u
    u, v = model.get(MICRO)
    assert u < 0.3 and v == pytest.approx(0.1)
    assert hint and "below roughness" in hint and model.hints[MICRO] == hint
    check_constraints(model.values[0], "test")
    # lowering the roughness pushes the micro roughness down on each axis
    hint = model.set(ROUGHNESS, (0.05, 0.02))
    assert hint
    assert all(l < g for l, g in zip(model.get(MICRO), model.get(ROUGHNESS)))
    check_constraints(model.values[0], "test")
    # a valid value clears the hint
    assert model.set(MICRO, (0.01, 0.01)) is None and MICRO not in model.hints


def test_out_of_range_and_unknown_keys_are_bad_input(model):
    with pytest.raises(BadInput, match="material.density"):
        model.set("material.density", -5.0)
    with pytest.raises(BadInput, match="unknown key"):
        model.set("material.densty", 5.0)


def test_sides_are_independent_and_revision_moves_only_on_change(model):
    model.set_compare(on=True, editing="B")
    r = model.revision
    model.set("material.method", "smooth")
    assert model.get("material.method", "B") == "smooth" and model.get("material.method", "A") == "zk16"
    assert model.revision > r
    r = model.revision
    model.set("material.method", "smooth")
    assert model.revision == r  # no change, no new render
    assert model.scene_for("B").values["material.method"] == "smooth"
    model.copy_side("A", "B")
    assert model.get("material.method", "B") == "zk16"
    model.set_compare(on=False)
    assert model.editing == 0


def test_probe_scene_follows_tilt(cat):
    scene = load(paths.scenes_root() / "probe.toml", cat.registry)
    m = ViewerModel(scene, cat.registry)
    before = m.scene_for(0).camera(None)
    m.set("probe.tilt", 60.0)
    after = m.scene_for(0).camera(None)
    assert after.up != before.up


# ---------------------------------------------------------------- refinement
def test_software_renders_coarse_while_dragging_and_refines_when_idle():
    r = Refiner(software=True, idle_s=0.3, budget_ms=40.0)
    assert r.decide(0.0, dirty=True, interacting=False, full_pixels=400_000) == 1.0  # first frame: full
    r.note(1.0, 400_000, 200.0)  # 200 ms at full resolution
    s = r.decide(1.0, dirty=True, interacting=True, full_pixels=400_000)
    assert s is not None and s < 1.0 and r.coarse and "while you drag" in r.status()
    assert 200.0 * s * s <= 40.0 + 1e-9  # predicted to fit the budget
    assert r.decide(1.1, dirty=False, interacting=False, full_pixels=400_000) is None  # still busy
    assert r.decide(1.5, dirty=False, interacting=False, full_pixels=400_000) == 1.0  # idle: refine
    assert not r.coarse and "refined" in r.status()
    assert r.decide(2.0, dirty=False, interacting=False, full_pixels=400_000) is None  # nothing changed


def test_a_quick_change_renders_coarse_then_refines_at_once():
    r = Refiner(software=True, idle_s=0.3)
    r.note(1.0, 400_000, 200.0)
    assert r.decide(5.0, dirty=True, interacting=False, full_pixels=400_000, quick=True) < 1.0
    assert r.decide(5.0 + 0.05, dirty=False, interacting=False, full_pixels=400_000) == 1.0


def test_hardware_renders_every_frame_at_full_resolution():
    r = Refiner(software=False)
    for t in range(3):
        assert r.decide(float(t), dirty=False, interacting=True, full_pixels=2_000_000) == 1.0


# ---------------------------------------------------------------- A/B split
@pytest.mark.parametrize("divider", [0.0, 0.3, 0.5, 0.999, 1.0])
def test_scissor_boxes_tile_the_image(divider):
    boxes = compare.scissors(divider, (101, 40), True)
    assert sum(w for _, (x, y, w, h) in boxes) == 101
    xs = [(x, x + w) for _, (x, _, w, _) in boxes]
    assert xs == sorted(xs) and all(a[1] == b[0] for a, b in zip(xs, xs[1:]))
    assert compare.scissors(divider, (101, 40), False) == [(0, (0, 0, 101, 40))]


def test_divider_drag_math():
    rect = (0.0, 0.0, 200.0, 100.0)
    assert compare.divider_at(50.0, rect) == 0.25
    assert compare.divider_at(-20.0, rect) == 0.0 and compare.divider_at(900.0, rect) == 1.0
    assert compare.near_divider(101.0, 50.0, rect, 0.5) and not compare.near_divider(140.0, 50.0, rect, 0.5)


def test_split_labels_say_what_differs(model):
    assert compare.labels(model) == ("A: zk16", "B: zk16")
    model.set("material.zk16.swizzle", False, "B")
    model.set("material.method", "smooth", "B")
    a, b = compare.labels(model)
    assert a == "A: zk16, swizzle on" and b == "B: smooth, swizzle off"


# ---------------------------------------------------------------- legend
@pytest.mark.parametrize("view", [v for v in views.VIEWS if v.name != "beauty"], ids=lambda v: v.name)
def test_legend_draws_from_the_view_numbers(view):
    lg = legend.legend(view)
    assert len(lg.stops) == len(views.RAMP)
    assert [p for p, _ in lg.stops] == [p for p, _ in views.RAMP]
    assert lg.stops[-1][1] == tuple(legend.srgb(c) for c in views.RAMP[-1][1])
    first, last = lg.ticks[0], lg.ticks[-1]
    assert first[0] == 0.0 and last[0] == 1.0
    lo, hi = (2.0 ** view.lo, 2.0 ** view.hi) if view.log else (view.lo, view.hi)
    assert float(first[1]) == pytest.approx(lo, rel=0.02)
    assert float(last[1]) == pytest.approx(hi, rel=0.02)
    # the legend's colours are the tonemap pass's ramp
    assert legend.ramp_colour(0.5) == pytest.approx(views.RAMP[2][1])


def test_beauty_has_no_legend():
    assert legend.legend(views.by_name("beauty")).stops == ()


# ---------------------------------------------------------------- scripts
def test_script_parse_checks_everything():
    acts = script.parse([{"do": "slider", "key": "material.density", "position": 0.5, "frame": 3},
                         {"do": "edit", "file": "shade.frag", "replace": ["a", "b"]}, {"do": "quit"}], "s.json")
    assert [a.do for a in acts] == ["slider", "edit", "quit"] and acts[0].frame == 3
    bad = [
        ([{"do": "fly"}], "unknown action"),
        ([{"do": "set", "key": "x"}], "missing 'value'"),
        ([{"do": "set", "key": "x", "value": 1, "colour": 2}], "unknown field 'colour'"),
        ([{"do": "edit", "file": "a"}], "exactly one of"),
        ([{"do": "slider", "key": "k", "position": "half"}], "must be a number"),
        ([{"do": "wait_frames", "n": 1, "frame": -1}], "frame must be"),
        ({"steps": []}, "only \"actions\""),
    ]
    for data, message in bad:
        with pytest.raises(BadInput, match=message):
            script.parse(data, "s.json")


def test_script_file_errors(tmp_path):
    with pytest.raises(BadInput, match="no such script"):
        script.load(tmp_path / "none.json")
    (tmp_path / "bad.json").write_text("[{")
    with pytest.raises(BadInput, match="bad.json:1: not valid JSON"):
        script.load(tmp_path / "bad.json")


def test_error_locations_are_found():
    msg = "fragment shader shaders/shade.frag failed:\nshaders/lib/glint_api.glsl:12: error: x\nshaders/lib/glint_api.glsl:12: y"
    assert reload.locations(msg) == [("shaders/lib/glint_api.glsl", 12)]
