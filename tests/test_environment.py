"""glintview.environment: SH irradiance, the prefiltered lobe, the split-sum table, the sky, loading and caching."""

import re
from pathlib import Path

import numpy as np
import pytest

from glintview import environment
from glintview.environment import brdf, cache, equirect, prefilter, sky
from glintview.errors import BadInput

REPO = Path(__file__).resolve().parent.parent


pytestmark = pytest.mark.usefixtures("env_cache")  # conftest.py: a private cache folder, empty memory


def _normals(n=200, seed=0):
    v = np.random.default_rng(seed).normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


# ------------------------------------------------------------------ the convention

def test_equirect_convention():
    # centre column faces +x, u = 3/4 faces -y, u = 1/4 faces +y, v = 0 is +z
    np.testing.assert_allclose(equirect.uv(np.array([1.0, 0, 0])), [0.5, 0.5])
    np.testing.assert_allclose(equirect.uv(np.array([0, -1.0, 0])), [0.75, 0.5])
    np.testing.assert_allclose(equirect.uv(np.array([0, 1.0, 0])), [0.25, 0.5])
    assert equirect.uv(np.array([0, 0, 1.0]))[1] == 0.0
    d = equirect.directions(8, 16)
    uv = equirect.uv(d)
    np.testing.assert_allclose(uv[..., 0], ((np.arange(16) + 0.5) / 16)[None, :].repeat(8, 0), atol=1e-12)
    np.testing.assert_allclose(uv[..., 1], ((np.arange(8) + 0.5) / 8)[:, None].repeat(16, 1), atol=1e-12)
    assert equirect.solid_angles(8, 16).sum() * 16 == pytest.approx(4 * np.pi)


def test_resample_keeps_the_mean_on_the_sphere():
    img = np.random.default_rng(1).random((64, 128, 3))
    mean = lambda a: np.einsum("rwc,r->c", a, equirect.solid_angles(*a.shape[:2])) / (4 * np.pi)  # noqa: E731
    for h, w in ((32, 64), (8, 16), (100, 200)):
        np.testing.assert_allclose(mean(equirect.resample(img, h, w)), mean(img), rtol=1e-10)


# ------------------------------------------------------------------ (a) SH irradiance

def test_sh_irradiance_of_a_constant_is_the_constant():
    L = np.array([0.5, 2.0, 7.0])
    coeffs = prefilter.irradiance_sh(np.ones((64, 128, 3)) * L)
    np.testing.assert_allclose(prefilter.eval_sh(coeffs, _normals()), np.tile(L, (200, 1)), rtol=1e-4)


def _clamped_z_irradiance(nz):
    """E(n) / pi for L = max(z, 0) by brute force: a fine midpoint rule over the upper hemisphere."""
    h, w = 400, 800
    d = equirect.directions(h, w)[: h // 2]
    dw = equirect.solid_angles(h, w)[: h // 2]
    out = []
    for z in nz:
        n = np.array([np.sqrt(1 - z * z), 0.0, z])
        out.append(np.einsum("rw,r->", d[..., 2] * np.maximum(d @ n, 0), dw) / np.pi)
    return np.array(out)


def test_sh_irradiance_of_clamped_cosine_sky_matches_the_closed_form():
    # L = max(z, 0) = sum f_l P_l(z), f = 1/4, 1/2, 5/16, 0, -3/32, ...; Funk-Hecke with the clamped cosine's
    # A_0 = pi, A_1 = 2pi/3, A_2 = pi/4 gives the 9-term E(n)/pi = 1/4 + z/3 + (5/64) P_2(z) exactly.
    # The terms left out are all >= 0 and largest at the pole, where E/pi = 2/3 exactly: the truncation
    # error is at most 2/3 - (1/4 + 1/3 + 5/64) = 1/192 anywhere (Ramamoorthi and Hanrahan's bound for this L).
    img = np.maximum(equirect.directions(128, 256)[..., 2:3], 0.0).repeat(3, axis=2)
    coeffs = prefilter.irradiance_sh(img)
    z = np.linspace(-1, 1, 21)
    n = np.stack([np.sqrt(1 - z * z), np.zeros_like(z), z], axis=1)
    got = prefilter.eval_sh(coeffs, n)[:, 0]
    closed = 0.25 + z / 3 + (5 / 64) * (1.5 * z * z - 0.5)
    # the texel-constant image differs from max(z, 0) by O(texel^2) on average: 1e-4 is ample at 128 rows
    np.testing.assert_allclose(got, closed, atol=1e-4)
    exact = _clamped_z_irradiance(z)
    assert np.all(np.abs(got - exact) <= 1 / 192 + 2e-4)
    assert abs(got[-1] - exact[-1]) > 0.8 / 192  # the bound is met, not loose, at the pole


# ------------------------------------------------------------------ (b) the prefiltered lobe

def _smooth_env(h, w):
    d = equirect.directions(h, w)
    x, y, z = d[..., 0], d[..., 1], d[..., 2]
    return np.stack([1 + 0.5 * x, 1 + 0.3 * z * z + 0.2 * y, np.full_like(x, 2.0)], axis=-1)


def test_lobe_at_the_smallest_alpha_is_the_source():
    # at alpha = 0.01 the lobe's angular spread (~ sqrt(2) alpha) is about one texel at 512 columns: a smooth
    # environment is reproduced to the lobe's second moment, (sqrt(2) alpha)^2 ~ 2e-4 of its curvature
    img = _smooth_env(256, 512)
    lv = prefilter.specular_levels(img)
    assert lv[0].shape == (256, 512, 3)
    np.testing.assert_allclose(lv[0], img, atol=2e-3)
    # and a single bright texel stays within a few texels: the lobe ~ exp(-r^2 / (2 sigma^2)), sigma = sqrt(2)
    # alpha = 1.15 texels, falls below 1e-4 of its peak beyond 4.3 sigma = 5 texels (columns: / sin t = 0.94)
    spot = np.zeros((256, 512, 3))
    spot[100, 200] = 1.0
    out = prefilter.lobe(spot, prefilter.ALPHA_MIN)
    ys, xs = np.nonzero(out[..., 0] > 1e-4 * out[..., 0].max())
    assert abs(ys - 100).max() <= 5 and abs(xs - 200).max() <= 6


def test_every_level_keeps_the_mean():
    img = np.random.default_rng(2).random((256, 512, 3)) * 3
    mean = lambda a: np.einsum("rwc,r->c", a.astype(np.float64), equirect.solid_angles(*a.shape[:2])) / (4 * np.pi)  # noqa: E731
    ref = mean(img)
    for level in prefilter.specular_levels(img):
        np.testing.assert_allclose(mean(level), ref, rtol=5e-3)


def test_levels_follow_alpha_and_blur_more():
    img = np.random.default_rng(3).random((128, 256, 3))
    levels = prefilter.specular_levels(img)
    assert len(levels) == prefilter.LEVELS
    assert [lv.shape[1] for lv in levels] == [256 >> k for k in range(prefilter.LEVELS)]
    spread = [lv.std() for lv in levels]
    assert all(a > b for a, b in zip(spread, spread[1:]))
    np.testing.assert_allclose(prefilter.level_alphas()[[0, -1]], [prefilter.ALPHA_MIN, prefilter.ALPHA_MAX])


def test_lobe_against_direct_sum():
    # the FFT route equals the direct normalised sum of D(h) (r.l) dw over every texel
    img = np.random.default_rng(4).random((16, 32, 1))
    alpha = 0.3
    d = equirect.directions(16, 32).reshape(-1, 3)
    dw = np.repeat(equirect.solid_angles(16, 32), 32)
    cg = d @ d.T
    ok = cg > 0
    c = np.where(ok, cg, 0)
    k = np.where(ok, np.exp(-((1 - c) / (1 + c)) / alpha**2) * c / ((1 + c) / 2) ** 2, 0) * dw[None, :]
    direct = (k @ img.reshape(-1, 1)) / k.sum(axis=1, keepdims=True)
    np.testing.assert_allclose(prefilter.lobe(img, alpha).reshape(-1, 1), direct, rtol=1e-9)


# ------------------------------------------------------------------ (c) the split-sum table

def test_brdf_table_at_a_mirror_head_on_is_one():
    t = brdf.table()
    assert t.shape == (brdf.N_ALPHA, brdf.N_MU, 2)
    a, b = t[0, -1]  # alpha = 0.01, n.v = 1 - 1 / (2 N_MU)
    assert a + b == pytest.approx(1.0, abs=1e-3)
    assert b < 1e-3  # Schlick's (1 - v.h)^5 at v.h ~ 1
    assert np.all(t >= 0) and np.all(t.sum(axis=2) <= 1.0 + 1e-6)


def _mc_split_sum(mu, alpha, n, rng):
    """Independent Monte Carlo of A, B: l uniform over the hemisphere (not the table's importance sampling),
    the BRDF written out from shaders/lib/beckmann.glsl; returns means and standard errors."""
    u1, u2 = rng.random(n), rng.random(n)
    lz = u1
    r = np.sqrt(1 - lz * lz)
    l = np.stack([r * np.cos(2 * np.pi * u2), r * np.sin(2 * np.pi * u2), lz], axis=1)
    v = np.array([np.sqrt(1 - mu * mu), 0.0, mu])
    h = l + v
    h /= np.linalg.norm(h, axis=1, keepdims=True)
    c2 = h[:, 2] ** 2
    D = np.exp(-(1 - c2) / c2 / alpha**2) / (np.pi * alpha**2 * c2 * c2)
    G = 1 / (1 + brdf.beckmann_lambda(np.full(n, mu), alpha) + brdf.beckmann_lambda(lz, alpha))
    vh = h @ v
    fc = (1 - np.clip(vh, 0, 1)) ** 5
    base = G * D / (4 * mu) * 2 * np.pi  # over the uniform hemisphere density 1 / (2 pi); n.l cancels f's 1 / n.l
    out = []
    for f in (base * (1 - fc), base * fc):
        out.append((f.mean(), f.std(ddof=1) / np.sqrt(n)))
    return out


@pytest.mark.parametrize("i,j", [(40, 31), (20, 24), (60, 16), (10, 31)])
def test_brdf_table_matches_monte_carlo(i, j):
    # 400,000 samples, seed fixed; the table (a deterministic quadrature) must lie within 4 standard errors of
    # the estimate (a correct table fails with probability 6e-5 per value; the seed makes it the same each run)
    mu_axis, alpha_axis = brdf.table_axes()
    mu, alpha = mu_axis[i], alpha_axis[j]
    value = brdf.table()[j, i]
    for k, (mean, se) in enumerate(_mc_split_sum(mu, alpha, 400_000, np.random.default_rng(10 * i + j))):
        assert abs(value[k] - mean) <= 4 * se + 1e-5, (k, value[k], mean, se)


# ------------------------------------------------------------------ the sky

@pytest.mark.parametrize("elev", [2.0, 15.0, 45.0, 89.0])
def test_sky_is_finite_non_negative_normalised_and_brighter_toward_the_sun(elev):
    e = np.radians(elev)
    sun = np.array([np.cos(e) * np.cos(0.7), np.cos(e) * np.sin(0.7), np.sin(e)])
    img = sky.sky(sun)
    assert img.dtype == np.float32 and np.all(np.isfinite(img)) and np.all(img >= 0)
    assert sky.horizontal_irradiance(img) @ sky.LUMA == pytest.approx(1.0, rel=1e-2)
    lum = img @ sky.LUMA
    d = equirect.directions(*img.shape[:2])
    near = (d @ sun > np.cos(np.radians(10))) & (d[..., 2] > 0.05)
    far = (d @ sun < np.cos(np.radians(55))) & (d[..., 2] > 0.05)
    assert lum[near].mean() > 1.5 * lum[far].mean()
    # the ground: grey albedo 0.2 under a sky of irradiance 1 and a sun of SUN_OVER_SKY at elevation e
    np.testing.assert_allclose(img[-1, 0], [sky.GROUND_ALBEDO / np.pi * (1 + sky.SUN_OVER_SKY * np.sin(e))] * 3,
                               rtol=1e-6)


def test_sky_is_blue_overhead():
    img = sky.sky([0.0, 0.5, 0.5])
    top = img[5].mean(axis=0)
    assert top[2] > top[0]


@pytest.mark.parametrize("elev", [-0.5, -6.0, -30.0, -90.0])
def test_sun_below_the_horizon_gives_a_dim_twilight(elev):
    e = np.radians(elev)
    img = sky.sky([np.cos(e), 0.0, np.sin(e)])
    assert np.all(np.isfinite(img)) and np.all(img >= 0) and img.max() > 0
    irr = sky.horizontal_irradiance(img) @ sky.LUMA
    assert irr == pytest.approx(max(10 ** (elev / 3), 1e-6), rel=1e-2)


def test_twilight_is_continuous_at_sunset():
    above = sky.sky([1.0, 0.0, 1e-6])
    below = sky.sky([1.0, 0.0, -1e-6])
    np.testing.assert_allclose(below, above, rtol=1e-3, atol=1e-7)  # a sun 2e-6 rad lower


# ------------------------------------------------------------------ loading, caching, bad input

def _write_exr(path, rgb):
    import OpenEXR

    OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION}, {"RGB": np.ascontiguousarray(rgb, np.float32)}).write(
        str(path))
    return path


def test_load_none_sky_and_a_file(tmp_path):
    env = environment.load("none", sun_direction=(0, 0, 1), base_dir=tmp_path, where="scene.toml: environment.map")
    assert not env.enabled and env.intensity == 0.0
    env = environment.load("sky", sun_direction=(1, 0, 1), base_dir=tmp_path, where="w", intensity=2.0)
    assert env.kind == "sky" and env.intensity == 2.0 and len(env.specular) == prefilter.LEVELS
    _write_exr(tmp_path / "env.exr", np.full((32, 64, 3), 0.25))
    env = environment.load("env.exr", sun_direction=(0, 0, 1), base_dir=tmp_path, where="w", rotation=90)
    assert env.kind == "file" and env.source == tmp_path / "env.exr" and env.rotation == 90
    np.testing.assert_allclose(prefilter.eval_sh(env.sh, _normals(10)), 0.25, rtol=1e-4)
    assert env.brdf.shape == (brdf.N_ALPHA, brdf.N_MU, 2)


def test_cache_by_content(tmp_path):
    path = _write_exr(tmp_path / "env.exr", np.random.default_rng(5).random((32, 64, 3)))
    first = environment.load(str(path), sun_direction=(0, 0, 1), base_dir=tmp_path, where="w")
    files = sorted(p.name for p in (tmp_path / "cache" / "environment").iterdir())
    assert any(f.startswith("file-") for f in files) and any(f.startswith("brdf-") for f in files)
    cache.forget_memory()
    again = environment.load(str(path), sun_direction=(0, 0, 1), base_dir=tmp_path, where="w")
    np.testing.assert_array_equal(again.specular[3], first.specular[3])
    _write_exr(tmp_path / "env.exr", np.random.default_rng(6).random((32, 64, 3)))  # same name, new content
    changed = environment.load(str(path), sun_direction=(0, 0, 1), base_dir=tmp_path, where="w")
    assert not np.array_equal(changed.sh, first.sh)
    assert len(list((tmp_path / "cache" / "environment").glob("file-*.npz"))) == 2


def test_a_broken_cache_file_is_made_again(tmp_path):
    environment.load("sky", sun_direction=(0, 1, 1), base_dir=tmp_path, where="w")
    (entry,) = (tmp_path / "cache" / "environment").glob("sky-*.npz")
    entry.write_bytes(b"garbage")
    cache.forget_memory()
    env = environment.load("sky", sun_direction=(0, 1, 1), base_dir=tmp_path, where="w")
    assert np.all(np.isfinite(env.radiance)) and entry.stat().st_size > 1000


def test_an_unwritable_cache_warns_and_works(tmp_path, monkeypatch):
    (tmp_path / "ro").write_text("a file where the folder should be")
    monkeypatch.setenv("GLINTVIEW_CACHE_DIR", str(tmp_path / "ro"))
    with pytest.warns(UserWarning, match="cannot cache the prefiltered environment"):
        env = environment.load("sky", sun_direction=(0, 1, 1), base_dir=tmp_path, where="w")
    assert env.kind == "sky"


@pytest.mark.parametrize("make,message", [
    (lambda p: None, "no such file"),
    (lambda p: p.with_suffix(".png").write_bytes(b"x"), "unknown image type '.png'; expected .hdr, .exr"),
    (lambda p: _write_exr(p, np.ones((30, 30, 3))), "30 x 30 pixels; an equirectangular environment is twice"),
    (lambda p: _write_exr(p, np.where(np.arange(3) == 1, -1.0, 1.0) * np.ones((8, 16, 3))), "negative value -1"),
    (lambda p: _write_exr(p, np.where(np.arange(3) == 1, np.nan, 1.0) * np.ones((8, 16, 3))), "NaN or infinite"),
    (lambda p: p.write_bytes(b"\x76\x2f\x31\x01garbage"), "not a readable OpenEXR"),
])
def test_bad_environment_files_name_the_file(tmp_path, make, message):
    path = tmp_path / "env.exr"
    made = make(path)
    spec = "env.png" if message.startswith("unknown") else "env.exr"
    del made
    with pytest.raises(BadInput, match=message) as e:
        environment.load(spec, sun_direction=(0, 0, 1), base_dir=tmp_path, where="snow.toml: environment.map")
    assert "snow.toml: environment.map" in str(e.value) and spec in str(e.value)


def test_bad_specs():
    for spec in ("", "  "):
        with pytest.raises(BadInput, match="expected \"none\", \"sky\" or the path"):
            environment.load(spec, sun_direction=(0, 0, 1), base_dir=Path("."), where="w")
    with pytest.raises(BadInput, match="sun direction"):
        environment.load("sky", sun_direction=(0, 0, 0), base_dir=Path("."), where="w")


# ------------------------------------------------------------------ host and shader agree

def test_glsl_constants_match_the_host():
    text = (REPO / "shaders/lib/environment.glsl").read_text()
    const = {m[0]: float(m[1]) for m in re.findall(r"const float (\w+) = ([0-9.]+);", text)}
    assert const == {"ENV_ALPHA_MIN": prefilter.ALPHA_MIN, "ENV_ALPHA_MAX": prefilter.ALPHA_MAX,
                     "ENV_LEVELS": prefilter.LEVELS, "ENV_BRDF_ALPHA_TEXELS": brdf.N_ALPHA}
    assert brdf.ALPHA_MIN == prefilter.ALPHA_MIN and brdf.ALPHA_MAX == prefilter.ALPHA_MAX
