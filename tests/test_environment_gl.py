"""shaders/lib/environment.glsl through a tiny program (shaders/tools/environment.frag) on the environment's textures."""

import numpy as np
import pytest

from conftest import render_fullscreen
from glintview import environment
from glintview.environment import brdf, cache, equirect, prefilter
from glintview.environment.gpu import EnvironmentTextures
from glintview.glsl.library import ShaderLibrary
from glintview.paths import shaders_root

W, H = 64, 32


pytestmark = pytest.mark.usefixtures("env_cache")  # conftest.py: a private cache folder, empty memory


@pytest.fixture(scope="module")
def library(gl_session):
    return ShaderLibrary(gl_session, shaders_root())


def _file_env(tmp_path, rgb, **kw):
    import OpenEXR

    OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION}, {"RGB": np.ascontiguousarray(rgb, np.float32)}).write(
        str(tmp_path / "env.exr"))
    return environment.load("env.exr", sun_direction=(0, 0, 1), base_dir=tmp_path, where="test", **kw)


def _draw(ctx, library, env, mode, first_unit=3, **uniforms):
    tex = EnvironmentTextures(ctx, env)
    try:
        handle = library.program("fullscreen.vert", "tools/environment.frag")
        tex.bind(handle.program, first_unit)
        return render_fullscreen(ctx, library, "tools/environment.frag",
                                 {"uMode": mode, "uSize": (W, H), **uniforms}, (W, H))[..., :3]
    finally:
        tex.release()


def test_irradiance_of_a_constant_environment(ctx, library, tmp_path):
    L = np.array([0.3, 1.0, 4.0])
    env = _file_env(tmp_path, np.ones((64, 128, 3)) * L, intensity=1.0)
    img = _draw(ctx, library, env, 0)
    np.testing.assert_allclose(img, np.broadcast_to(L, img.shape), rtol=1e-2)


def test_intensity_and_none(ctx, library, tmp_path):
    env = _file_env(tmp_path, np.ones((64, 128, 3)), intensity=2.5)
    np.testing.assert_allclose(_draw(ctx, library, env, 0), 2.5, rtol=1e-2)
    off = environment.load("none", sun_direction=(0, 0, 1), base_dir=tmp_path, where="test")
    for mode in (0, 1, 2):
        assert np.all(_draw(ctx, library, off, mode, uAlpha=(0.1, 0.1), uF0Test=(1, 1, 1)) == 0)


@pytest.mark.parametrize("rotation", [0.0, 90.0])
def test_background_follows_the_equirect_convention(ctx, library, tmp_path, rotation):
    # every texel different: the shader's lookup of the direction of texel (x, y) reads texel (x, y)
    rng = np.random.default_rng(1)
    rgb = rng.random((H, W, 3)) + 0.1
    env = _file_env(tmp_path, rgb, rotation=rotation)
    img = _draw(ctx, library, env, 1)
    # float32 acos/atan and the rasterizer's 8-bit bilinear weights put a lookup up to ~1/100 texel off its
    # centre: errors up to ~0.01 of the neighbour contrast (~1 here); a one-texel or mirrored mismatch is ~0.3
    assert np.abs(img - rgb).max() < 0.02
    assert np.abs(img - np.roll(rgb, 1, axis=1)).mean() > 0.2 and np.abs(img - rgb[:, ::-1]).mean() > 0.2


def test_background_with_derivatives_has_no_seam(ctx, library, tmp_path):
    rgb = np.ones((H, W, 3))
    rgb[:, ::2] = 3.0
    env = _file_env(tmp_path, rgb)
    img = _draw(ctx, library, env, 3)
    # a pixel per texel: level 0 everywhere, the seam column included (no jump to the 1 x 1 mean level)
    np.testing.assert_allclose(img[H // 4: 3 * H // 4], rgb[H // 4: 3 * H // 4], rtol=1e-3)


def test_specular_of_a_constant_environment_is_the_split_sum(ctx, library, tmp_path):
    L = 2.0
    env = _file_env(tmp_path, np.full((64, 128, 3), L))
    f0 = np.array([0.04, 0.5, 1.0])
    for alpha in (0.01, 0.1, 0.5):
        img = _draw(ctx, library, env, 2, uAlpha=(alpha, alpha), uF0Test=tuple(f0))
        # wo = n: n.v = 1, the table's last column (clamped); alpha's row exactly at 0.01 and interpolated between
        s = np.log(alpha / prefilter.ALPHA_MIN) / np.log(prefilter.ALPHA_MAX / prefilter.ALPHA_MIN)
        y = s * (brdf.N_ALPHA - 1)
        j0 = int(np.floor(y))
        j1 = min(j0 + 1, brdf.N_ALPHA - 1)
        ab = (1 - (y - j0)) * env.brdf[j0, -1] + (y - j0) * env.brdf[j1, -1]
        np.testing.assert_allclose(img, np.broadcast_to(L * (f0 * ab[0] + ab[1]), img.shape), rtol=1e-2)


def test_uniforms_a_program_lacks_are_skipped(ctx, library, tmp_path):
    env = _file_env(tmp_path, np.ones((8, 16, 3)))
    tex = EnvironmentTextures(ctx, env)
    try:
        handle = library.program("fullscreen.vert", "tools/u01.frag")
        tex.bind(handle.program, 1)  # a program with none of the names
    finally:
        tex.release()


def test_equirect_directions_match_the_shader_pixels():
    # the program's direction of pixel (x, y) is equirect.directions' texel (x, y) (its formula, in numpy)
    u, v = (np.arange(W) + 0.5) / W, (np.arange(H) + 0.5) / H
    p, t = np.pi * (1 - 2 * u), np.pi * v
    d = np.stack(np.broadcast_arrays(np.sin(t)[:, None] * np.cos(p)[None], np.sin(t)[:, None] * np.sin(p)[None],
                                     np.cos(t)[:, None]), axis=-1)
    np.testing.assert_allclose(d, equirect.directions(H, W), atol=1e-12)
