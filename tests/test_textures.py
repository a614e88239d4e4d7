"""Method data textures (glintview/textures.py): the @texture declaration, the disk cache, the binding."""

import json
import os

import numpy as np
import pytest

from glintview import methods, textures
from glintview.errors import BadInput

GEN = "glintview.peers.noise:generate"


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("GLINTVIEW_CACHE_DIR", str(tmp_path / "cache"))
    textures.forget_memory()
    yield tmp_path / "cache" / "textures"
    textures.forget_memory()


def _method(tmp_path, lines):
    path = tmp_path / "m.glsl"
    path.write_text("\n".join(lines) + "\n")
    return methods.parse_method(path, "shaders/glints/m.glsl")


def test_declaration_is_parsed_with_arguments_and_options(tmp_path):
    m = _method(tmp_path, ["// @method x", f'// @texture noise generator={GEN} size=8 seed=3 filter=linear wrap=repeat "n"'])
    (t,) = m.textures
    assert (t.name, t.generator, t.args, t.filter, t.wrap, t.uniform) == \
        ("noise", GEN, (("size", 8), ("seed", 3)), "linear", "repeat", "t_noise")
    assert t.where == "shaders/glints/m.glsl:2"


@pytest.mark.parametrize("line,needle", [
    ('// @texture noise size=8 "n"', "no generator"),
    ('// @texture noise generator=glintview.peers.noise:nothing "n"', "has no function nothing"),
    ('// @texture noise generator=os:getcwd "n"', "glintview package"),
    ('// @texture noise generator=glintview.nowhere:f "n"', "cannot import"),
    (f'// @texture noise generator={GEN} filter=cubic "n"', "filter='cubic'"),
    (f'// @texture 9x generator={GEN} "n"', "identifier"),
    (f'// @texture noise generator={GEN} size "n"', "not KEY=VALUE"),
])
def test_malformed_declaration_names_file_and_line(tmp_path, line, needle):
    with pytest.raises(BadInput, match="m.glsl:2") as e:
        _method(tmp_path, ["// @method x", line])
    assert needle in str(e.value)


def test_generated_once_then_read_from_the_cache(cache, tmp_path):
    (t,) = _method(tmp_path, ["// @method x", f'// @texture noise generator={GEN} size=8 seed=3 "n"']).textures
    a = textures.load(t)
    path = textures.cache_path(t)
    assert path.parent == cache and path.exists()
    assert json.loads(path.with_suffix(".json").read_text())["args"] == {"size": 8, "seed": 3}
    assert not [p for p in cache.iterdir() if p.name.startswith(".")], "a temporary file was left behind"
    # the disk copy is read back (poisoned here so that a regeneration would show)
    np.save(path, np.full_like(a, 7))
    textures.forget_memory()
    assert np.all(textures.load(t) == 7)


def test_key_follows_the_arguments_not_their_order(cache, tmp_path):
    a, = _method(tmp_path, ["// @method x", f'// @texture noise generator={GEN} size=8 seed=3 "n"']).textures
    b, = _method(tmp_path, ["// @method x", f'// @texture noise generator={GEN} seed=3 size=8 "n"']).textures
    c, = _method(tmp_path, ["// @method x", f'// @texture noise generator={GEN} size=8 seed=4 "n"']).textures
    assert textures.cache_key(a) == textures.cache_key(b) != textures.cache_key(c)
    assert not np.array_equal(textures.load(a), textures.load(c))


def test_a_broken_cache_file_is_made_again(cache, tmp_path):
    (t,) = _method(tmp_path, ["// @method x", f'// @texture noise generator={GEN} size=8 seed=3 "n"']).textures
    good = textures.load(t).copy()
    textures.cache_path(t).write_bytes(b"not a numpy file")
    textures.forget_memory()
    assert np.array_equal(textures.load(t), good)


def test_an_unwritable_cache_warns_and_keeps_the_texture_in_memory(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("")
    monkeypatch.setenv("GLINTVIEW_CACHE_DIR", str(blocker))  # a file: its textures/ cannot be made
    textures.forget_memory()
    (t,) = _method(tmp_path, ["// @method x", f'// @texture noise generator={GEN} size=8 seed=3 "n"']).textures
    with pytest.warns(UserWarning, match="cannot cache"):
        arr = textures.load(t)
    assert arr.shape == (8, 8, 4)
    textures.forget_memory()


def test_default_cache_folder_is_xdg(monkeypatch, tmp_path):
    monkeypatch.delenv("GLINTVIEW_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert textures.cache_dir() == tmp_path / "glintview" / "textures"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert textures.cache_dir() == type(tmp_path).home() / ".cache" / "glintview" / "textures"


def test_generator_results_are_checked():
    with pytest.raises(ValueError, match="float32 or uint32"):
        textures.check_array(np.zeros((2, 2, 1), dtype=np.float64), "x")
    with pytest.raises(ValueError, match="components"):
        textures.check_array(np.zeros((2, 2, 5), dtype=np.float32), "x")
    with pytest.raises(ValueError, match="non-finite"):
        textures.check_array(np.full((2, 2, 1), np.nan, dtype=np.float32), "x")


def test_renderer_binds_each_declared_texture(session):
    # both peers declare one texture; the renderer uploads it once and binds it to unit 1
    for name in ("chermain20", "deliot23"):
        m = session.catalog.methods[name]
        assert len(m.textures) == 1
        tex = session.renderer.method_texture(m.textures[0])
        arr = textures.load(m.textures[0])
        assert (tex.width, tex.height, tex.components) == (arr.shape[1], arr.shape[0], arr.shape[2])
        assert session.renderer.method_texture(m.textures[0]) is tex
    assert os.path.isdir(textures.cache_dir())
