"""The renderer's environments on the GPU (Renderer.environment): a light that comes back to where it was
finds its sky still there, more skies than the bound release the oldest (their textures with them), and
the byte bound keeps the two most recent (the A/B split's sides) at least."""

import numpy as np
import pytest

from glintview import scene as scene_mod
from glintview.environment import gpu as gpu_mod
from glintview.renderer import Renderer
from glintview.soak import live


@pytest.fixture
def renderer(session, env_cache):
    r = Renderer(session.ctx, session.library, session.catalog)
    yield r
    r.release()


@pytest.fixture
def made(monkeypatch):
    """How many EnvironmentTextures were made (each one an upload)."""
    count = []
    real = gpu_mod.EnvironmentTextures.__init__

    def counting(self, *a, **k):
        count.append(1)
        real(self, *a, **k)

    monkeypatch.setattr(gpu_mod.EnvironmentTextures, "__init__", counting)
    return count


def sky_values(session, elevation):
    s = scene_mod.parse({"geometry": {"generator": "plane", "args": {}}, "light": {"elevation": elevation},
                         "environment": {"map": "sky"},
                         "camera": {"top": {"position": [0.0, -3.0, 2.0], "target": [0.0, 0.0, 0.0]}}}, session.registry, "sky test scene")
    return s.values


def test_a_light_that_comes_back_to_six_places_uploads_six_skies(session, renderer, made):
    # the viewer soak's light visits 6 stops in turn; an LRU of 4 missed on every visit (a re-upload each)
    values = [sky_values(session, 10.0 + 12.0 * k) for k in range(6)]
    for _ in range(3):
        for v in values:
            renderer.environment(v)
    assert len(made) == 6
    assert renderer.held()["environments"] == 6


def test_more_skies_than_the_bound_release_the_oldest_and_their_textures(session, renderer, made):
    n = Renderer.MAX_ENVIRONMENTS + 2
    values = [sky_values(session, 5.0 + 7.0 * k) for k in range(n)]
    for v in values:
        renderer.environment(v)
    first = live.gl_objects()
    for v in values:  # cyclic: every one misses, each upload releases one
        renderer.environment(v)
    assert len(made) == 2 * n
    assert renderer.held()["environments"] == Renderer.MAX_ENVIRONMENTS
    assert live.gl_objects()["Texture"] == first["Texture"]


def test_the_byte_bound_keeps_the_two_most_recent_environments(session, renderer, made):
    # the A/B split's two sides draw through one renderer: two environments over the bytes stay
    renderer.ENVIRONMENT_BYTES = 1  # smaller than any sky
    a, b, c = (sky_values(session, e) for e in (20.0, 50.0, 70.0))
    before = live.gl_objects()["Texture"]
    gpu_a = renderer.environment(a)
    gpu_b = renderer.environment(b)
    for _ in range(3):  # A, B, A, B...: no upload again
        assert renderer.environment(a) is gpu_a and renderer.environment(b) is gpu_b
    assert len(made) == 2 and renderer.held()["environments"] == 2
    renderer.environment(c)  # the third: the least recently used (a) goes
    assert renderer.held()["environments"] == 2 and len(made) == 3
    assert live.gl_objects()["Texture"] == before + 2 * len(gpu_a.textures)  # a's released; b's, c's live


def test_a_dragged_light_draws_the_last_sky_until_the_drag_ends(session, renderer, made):
    # a sky takes 0.15 to 0.2 s to make: while the light is dragged the last one stands in
    a, b = sky_values(session, 20.0), sky_values(session, 35.0)
    assert renderer.environment(a, stand_in=True) is not None and len(made) == 1  # no sky yet: made
    assert not renderer.stood_in
    gpu_a = renderer.environment(a)
    renderer.stood_in = False
    assert renderer.environment(b, stand_in=True) is gpu_a and renderer.stood_in
    assert len(made) == 1 and renderer.held()["environments"] == 1  # b's sun not filed under a's sky
    gpu_b = renderer.environment(b)  # the drag ended: b's own sky
    assert gpu_b is not gpu_a and len(made) == 2
    renderer.stood_in = False
    assert renderer.environment(a, stand_in=True) is gpu_a and not renderer.stood_in  # on the GPU: its own


def test_a_render_says_whether_a_sky_stood_in(session, renderer, made):
    def scene(elevation):
        s = scene_mod.parse({"geometry": {"generator": "plane", "args": {}}, "light": {"elevation": elevation},
                             "environment": {"map": "sky"}, "render": {"size": [32, 32]},
                             "camera": {"top": {"position": [0.0, -3.0, 2.0], "target": [0.0, 0.0, 0.0]}}},
                            session.registry, "sky test scene")
        return s

    # made_ms: the time making skies, which the viewer leaves out of its drag cost model
    renderer.render(scene(20.0), "top")
    assert renderer.made_ms > 0
    renderer.render(scene(40.0), "top", dragging=True)
    assert renderer.stood_in and len(made) == 1 and renderer.made_ms == 0
    renderer.render(scene(40.0), "top")  # the drag ended
    assert not renderer.stood_in and len(made) == 2 and renderer.made_ms > 0
    renderer.render(scene(40.0), "top")
    assert renderer.made_ms == 0


def test_the_nearest_sun_stands_in_so_each_side_of_the_split_keeps_its_own(session, renderer, made):
    # the A/B split with two lights: side A's drag must not show side B's sun, which was filed last
    side_a, side_b = sky_values(session, 15.0), sky_values(session, 75.0)
    gpu_a, gpu_b = renderer.environment(side_a), renderer.environment(side_b)
    assert renderer.environment(sky_values(session, 20.0), stand_in=True) is gpu_a  # A dragged from 15 to 20
    assert renderer.environment(sky_values(session, 70.0), stand_in=True) is gpu_b
    assert len(made) == 2 and renderer.stood_in


def test_an_image_never_stands_in(session, renderer, made, tmp_path, monkeypatch):
    # a user's environment image is one image whatever the light: nothing to stand in for
    from test_environment import _write_exr

    monkeypatch.chdir(tmp_path)
    _write_exr(tmp_path / "env.exr", np.full((32, 64, 3), 0.25))
    renderer.environment(sky_values(session, 20.0))
    values = dict(sky_values(session, 20.0), **{"environment.map": "env.exr"})
    gpu = renderer.environment(values, stand_in=True)
    assert len(made) == 2 and not renderer.stood_in and gpu.nbytes > 0
