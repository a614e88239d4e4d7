"""Presets: a saved and reloaded preset round-trips every parameter; a failed save leaves the old file."""

import os

import pytest

from glintview import paths
from glintview.errors import BadInput
from glintview.registry import catalog
from glintview.scene import dumps, load, parse
from glintview.viewer import presets, sliders
from glintview.viewer.model import MICRO, ROUGHNESS, ViewerModel
from glintview.viewer.orbit import Orbit


@pytest.fixture(scope="module")
def cat():
    return catalog(paths.shaders_root())


def _other(p, value):
    """A valid value of ``p`` other than ``value``, from the declaration alone."""
    if p.kind == "bool":
        return not value
    if p.kind == "choice":
        return next(c for c in p.choices if c != value)
    if p.kind in ("float", "int"):
        if p.lo is None or p.hi is None:
            return value + 1
        for t in (0.37, 0.61, 0.13):
            v = sliders.value_at(p, t)
            if v != value:
                return v
    if p.kind == "vec2":
        return (sliders.value_at(p, 0.41), sliders.value_at(p, 0.29))
    if p.kind in ("rgb", "vec3"):
        lo, hi = p.lo, p.hi
        return tuple(lo + (hi - lo) * f for f in (0.31, 0.52, 0.27)) if p.kind == "rgb" else (0.5, -1.25, 7.0)
    if p.kind == "file":  # a keyword, or a file: a preset writes it relative to itself
        if p.choices:
            return next(c for c in p.choices if c != value)
        glitter = str(paths.scenes_root() / "maps" / "dress-glitter.png")
        return glitter if value != glitter else ""
    raise AssertionError(p.kind)


def _changed_model(cat, scene_file):
    scene = load(paths.scenes_root() / scene_file, cat.registry)
    m = ViewerModel(scene, cat.registry)
    for p in cat.registry:
        if p.key.startswith("probe.") and not scene.is_probe:
            continue
        if p.key in (ROUGHNESS, MICRO):
            continue
        m.set(p.key, _other(p, m.get(p.key)))
    m.set(ROUGHNESS, (0.45, 0.2))
    m.set(MICRO, (0.05, 0.11))
    assert not m.hints
    return scene, m


@pytest.mark.parametrize("scene_file", ["fullscreen.toml", "probe.toml"])
def test_preset_round_trips_every_parameter(cat, tmp_path, scene_file):
    scene, m = _changed_model(cat, scene_file)
    changed = [k for k in m.values[0] if m.values[0][k] != scene.values[k]]
    assert len(changed) >= len(list(cat.registry)) - (0 if scene.is_probe else 3)  # (probe.* in probe scenes only)
    orbit = Orbit.from_camera(scene.camera(None)).rotated(40.0, -15.0).zoomed(2)
    path = tmp_path / "preset.toml"
    presets.save(m.scene_for(0), cat.registry, path, camera=orbit.camera())
    back = presets.load(path, cat.registry)
    assert dict(back.values) == dict(m.values[0])  # every parameter, exactly
    if not scene.is_probe:
        cam = back.camera(None)
        assert back.default_camera == presets.VIEW_CAMERA
        assert cam.position == pytest.approx(tuple(orbit.position()))
        assert set(scene.cameras) <= set(back.cameras)  # the presets stay one click away
    # and through the text form too
    again = parse(__import__("tomllib").loads(dumps(back, cat.registry)), cat.registry, "again")
    assert dict(again.values) == dict(back.values)


def test_failed_save_leaves_the_old_file_intact(cat, tmp_path, monkeypatch):
    scene = load(paths.scenes_root() / "fullscreen.toml", cat.registry)
    path = tmp_path / "look.toml"
    presets.save(scene, cat.registry, path)
    old = path.read_bytes()
    m = ViewerModel(scene, cat.registry)
    m.set("material.density", 1e9)

    def disk_full(fd):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", disk_full)
    with pytest.raises(BadInput, match="No space left on device.*old file.*unchanged"):
        presets.save(m.scene_for(0), cat.registry, path)
    monkeypatch.undo()
    assert path.read_bytes() == old
    assert sorted(p.name for p in tmp_path.iterdir()) == ["look.toml"]  # no temporary file left behind
    assert load(path, cat.registry).values["material.density"] == scene.values["material.density"]


def test_save_refuses_bad_paths(cat, tmp_path):
    scene = load(paths.scenes_root() / "fullscreen.toml", cat.registry)
    with pytest.raises(BadInput, match="does not exist"):
        presets.save(scene, cat.registry, tmp_path / "missing" / "x.toml")
    with pytest.raises(BadInput, match=r"\.toml"):
        presets.save(scene, cat.registry, tmp_path / "x.json")
