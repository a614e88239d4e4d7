"""Scene files: every shipped scene loads; malformed ones exit 2 naming the file and the key."""

import pytest

from cliutil import REPO, glintview
from glintview import paths, scene
from glintview.errors import BadInput
from glintview.registry import catalog

REGISTRY = catalog(paths.shaders_root()).registry

GOOD = """
[geometry]
generator = "plane"
[camera.isotropic]
position = [0.0, 0.0, 5.0]
target = [0.0, 0.0, 0.0]
up = [0.0, 1.0, 0.0]
[material]
roughness = 0.3
micro_roughness = 0.1
"""

BAD = [
    ("not toml", "[geometry\n", "not valid TOML"),
    ("unknown key", GOOD + "glossiness = 2\n", "material.glossiness"),
    ("unknown table", GOOD + "[lights]\nx = 1\n", "lights"),
    ("wrong type", GOOD.replace("roughness = 0.3\n", 'roughness = "rough"\n', 1), "material.roughness"),
    ("out of range", GOOD + "density = 1e30\n", "material.density"),
    ("alpha_l not below alpha_g", GOOD.replace("micro_roughness = 0.1", "micro_roughness = 0.3"), "material.micro_roughness"),
    ("bad vec2", GOOD.replace("roughness = 0.3\n", "roughness = [0.3, 0.2, 0.1]\n", 1), "material.roughness"),
    ("unknown generator", GOOD.replace('"plane"', '"teapot"'), "geometry.generator"),
    ("unknown generator argument", GOOD.replace('generator = "plane"', 'generator = "plane"\nargs = { radius = 2.0 }'), "geometry.args.radius"),
    ("bad camera", GOOD.replace("position = [0.0, 0.0, 5.0]", "position = [0.0, 5.0]"), "camera.isotropic.position"),
    ("unknown camera key", GOOD.replace("up = [0.0, 1.0, 0.0]", "zoom = 2"), "camera.isotropic.zoom"),
    ("bad size", GOOD + "[render]\nsize = [0, 10]\n", "render.size"),
    ("unknown method switch", GOOD + "[material.zk16]\nswizle = true\n", "material.zk16.swizle"),
    ("bad method switch", GOOD + "[material.zk16]\nswizzle = 3\n", "material.zk16.swizzle"),
]


@pytest.mark.parametrize("path", sorted(paths.scenes_root().glob("*.toml")), ids=lambda p: p.stem)
def test_every_shipped_scene_loads(path):
    s = scene.load(path, REGISTRY)
    assert s.cameras and s.default_camera in s.cameras
    assert s.mesh().triangle_count > 0


@pytest.mark.parametrize("name,text,key", BAD, ids=[b[0] for b in BAD])
def test_malformed_scene_names_file_and_key(tmp_path, name, text, key):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(BadInput) as e:
        scene.load(path, REGISTRY)
    assert str(path) in str(e.value) and key in str(e.value), str(e.value)


def test_malformed_scene_exits_2_from_the_command_line(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(GOOD + "glossiness = 2\n")
    r = glintview("render", path, "-o", tmp_path / "x.png")
    assert r.returncode == 2
    assert str(path) in r.stderr and "material.glossiness" in r.stderr and "Traceback" not in r.stderr


def test_missing_scene_file(tmp_path):
    with pytest.raises(BadInput, match="no such scene file"):
        scene.load(tmp_path / "nope.toml", REGISTRY)


def test_dumps_round_trips_every_parameter(tmp_path):
    for path in sorted(paths.scenes_root().glob("*.toml")):
        s = scene.load(path, REGISTRY)
        changed = s.with_values({"material.zk16.hv_scale": 1.5, "material.roughness": (0.4, 0.2)}) if not s.is_probe else s
        out = tmp_path / f"{path.stem}.toml"
        scene.save(changed, REGISTRY, out)
        back = scene.load(out, REGISTRY)
        assert dict(back.values) == dict(changed.values), path
        assert back.cameras == changed.cameras and back.size == changed.size


def test_failed_save_leaves_the_old_file(tmp_path, monkeypatch):
    s = scene.load(REPO / "scenes" / "fullscreen.toml", REGISTRY)
    out = tmp_path / "preset.toml"
    out.write_text("old contents")

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(scene.os, "replace", boom)
    with pytest.raises(OSError):
        scene.save(s, REGISTRY, out)
    assert out.read_text() == "old contents"
    assert [p.name for p in tmp_path.iterdir()] == ["preset.toml"]  # no temporary left behind
