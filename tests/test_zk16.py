"""zk16 on the probe scene against the exact model (docs/accuracy.md), through the real renderer.

Density randomisation is off (the exact figures assume a fixed density).
Each point renders enough independent 128x128 images (glintview.probe
.repeats_for) for a standard error of the mean of about 0.4%; the SE itself
is measured by batch means over 16x16 blocks (glintview.ruler). The bias
must be within 4 SE (a correct method fails a point with probability about
6e-5) and below 2%: the 2% bound of the issue has about 5 SE of room.
"""

import math

import numpy as np
import pytest

from conftest import save_failure_image
from extremes import assert_finite_everywhere, extreme_configs
from glintview import ruler
from glintview.probe import measure_point, ndf_ratio, view_image

CONFIGS = [
    # footprint area, half vector, alpha_l / alpha_g; tilt 0 and 60; uv offset 0 and 1e5
    {},
    {"probe.extent": 0.35},  # mid-transition between two levels
    {"probe.extent": 2.5, "material.micro_roughness": 0.15},
    {"probe.extent": 0.6, "light.elevation": 50.0, "light.azimuth": 30.0},
    {"probe.tilt": 60.0, "light.elevation": 40.0, "light.azimuth": -90.0},
    {"probe.tilt": 60.0, "light.elevation": 40.0, "light.azimuth": -90.0, "probe.uv_offset": 1e5},
    {"probe.uv_offset": 1e5, "probe.extent": 0.7},
    {"material.micro_roughness": 0.01, "material.density": 3e7},
    {"material.roughness": [0.4, 0.15], "material.micro_roughness": [0.1, 0.03]},
]


@pytest.fixture(scope="module")
def probe(session):
    return session.load_scene("probe", overrides={"material.density_randomization": 0.0, "material.method": "zk16"})


def _changes(c):
    return {k: tuple(v) if isinstance(v, list) else v for k, v in c.items()}


@pytest.mark.parametrize("changes", CONFIGS, ids=lambda c: ",".join(f"{k.split('.')[-1]}={v}" for k, v in c.items()) or "base")
def test_unbiased_on_the_probe(session, probe, changes, record_property):
    pt = measure_point(session, probe, _changes(changes), size=128)
    f = pt.figures
    ok = f.finite and abs(f.bias) < 4 * f.bias_se and abs(f.bias) < 0.02
    if not ok:  # leave the image behind for a look
        name = "probe-" + "-".join(f"{k.split('.')[-1]}{v}" for k, v in changes.items()).replace(" ", "")
        print("failure image:", save_failure_image(name or "probe-base",
                                                   ndf_ratio(session, probe.with_values(_changes(changes)), 128)))
    record_property("contrast_ratio", f.contrast)
    record_property("bias", f.bias)
    print(f"N P_g = {pt.model.expected:.3g}: bias {f.bias:+.4f} +- {f.bias_se:.4f}, contrast {f.contrast:.3f}")
    assert f.finite
    assert abs(f.bias) < 4 * f.bias_se, f"bias {f.bias:+.4f} beyond 4 standard errors ({f.bias_se:.4f})"
    assert abs(f.bias) < 0.02
    # The talk's linear blend of two levels lowers the contrast between whole
    # levels to 0.80 at worst (study chart 3; 1.00 on a level) and no lower;
    # without the swizzle it falls to 0.71, and a normal branch without the
    # sqrt(2) to 0.71 in dense cells. The SE of a std ratio over these 16k-260k
    # pixels is at most ~0.01 (0.02 with neighbour correlation): 0.75 to 1.05
    # admits the method and rejects either defect.
    assert 0.75 < f.contrast < 1.05, f.contrast


def test_converges_to_the_smooth_brdf(session, probe):
    # N P_g > 1e4 per pixel: far away the material is its smooth BRDF
    pt = measure_point(session, probe, {"material.density": 1e10}, size=128, repeats=1)
    assert pt.model.expected > 1e4
    assert abs(pt.figures.bias) < 0.01
    assert pt.figures.contrast < 1.5  # and the residual sparkle is the exact model's, not more


def test_no_nan_or_inf_in_any_view(session, probe):
    configs = extreme_configs(2016)
    for method in ("zk16", "naive"):
        assert_finite_everywhere(session, probe.with_values({"material.method": method}), configs, method)


def _autocorrelation(x, axis, lag):
    x = x - x.mean()
    a = np.take(x, np.arange(0, x.shape[axis] - lag), axis=axis)
    b = np.take(x, np.arange(lag, x.shape[axis]), axis=axis)
    return float((a * b).mean() / x.var())


def test_anisotropic_glints_stretch_along_the_rougher_axis(session, probe):
    # alpha_mu = (0.40, 0.10): the grid stretches 2x along u and 0.5x along v,
    # so cells are 4x longer along u than along v. Images are (rows = v,
    # columns = u); the extent is off the octaves so cells straddle pixels.
    # Measured: lag-1 autocorrelation 0.30 along u, 0.07 along v; 0.32/0.31
    # isotropic (65,536 pixels: sampling error of each about 0.01).
    scene = probe.with_values({"material.roughness": (0.42, 0.105), "material.micro_roughness": (0.12, 0.03),
                               "probe.extent": 0.6, "light.elevation": 80.0})
    x = ndf_ratio(session, scene, 128)
    along_u = _autocorrelation(x, axis=1, lag=1)
    along_v = _autocorrelation(x, axis=0, lag=1)
    assert along_u > along_v + 0.15, (along_u, along_v)
    iso = ndf_ratio(session, probe.with_values({"probe.extent": 0.6, "light.elevation": 80.0}), 128)
    assert abs(_autocorrelation(iso, 1, 1) - _autocorrelation(iso, 0, 1)) < 0.1
    off = ndf_ratio(session, scene.with_values({"material.zk16.aniso_glints": False}), 128)
    assert abs(_autocorrelation(off, 1, 1) - _autocorrelation(off, 0, 1)) < 0.1


def test_ruler_of_exact_draws_is_sound():
    # the ruler itself: iid exact binomial draws give no bias, contrast 1, zero error 0
    rng = np.random.default_rng(1)
    m = ruler.Model(area=1.0, anisotropy=1.0, N=300.0, P_g=0.01, half_vector=(0, 0, 1))
    images = [rng.binomial(300, 0.01, size=(128, 128)) / (300 * 0.01) for _ in range(4)]
    f = ruler.measure(images, m)
    assert abs(f.bias) < 4 * f.bias_se
    # SE of a sample std over n iid draws: sigma sqrt((kappa - 1) / (4 n)), with the
    # binomial's kurtosis kappa = 3 + (1 - 6 p q) / (n_mu p q) (n_mu = 300 draws per pixel)
    p, n_mu = m.P_g, m.N
    kappa = 3 + (1 - 6 * p * (1 - p)) / (n_mu * p * (1 - p))
    assert abs(f.contrast - 1) < 5 * math.sqrt((kappa - 1) / (4 * f.pixels))
    assert abs(f.zero_fraction_error) < 5 * math.sqrt(m.p_zero * (1 - m.p_zero) / f.pixels)


# (alpha_g, alpha_l) with alpha_l not proportional to alpha_g: there the grid stretch depends on alpha_mu itself
STRETCH_CASES = [((0.42, 0.105), (0.1, 0.1)), ((0.2, 0.3), (0.15, 0.05)), ((0.42, 0.105), (0.12, 0.03))]


@pytest.mark.parametrize("alpha_g,alpha_l", STRETCH_CASES)
def test_the_grid_stretch_is_alpha_mu_of_the_biscale_model(session, probe, alpha_g, alpha_l):
    # The grid is stretched by alpha_mu / sqrt(alpha_mu.x alpha_mu.y), alpha_mu^2 = alpha_g^2 - alpha_l^2
    # per axis (lib/biscale.glsl). Head-on, a pixel's footprint is a square of uv, so in grid units its
    # anisotropy (the `anisotropy` view: major / minor after the stretch) is exactly
    # max(alpha_mu) / min(alpha_mu): a known answer, no sampling error (float32: 1e-5 relative).
    # The first two cases tell alpha_mu from sqrt(alpha_g^2 + alpha_l^2): 12.74 against 2.98, 2.24
    # against 1.22; the third (alpha_l proportional to alpha_g) cannot, and shows the ratio alpha_g's.
    scene = probe.with_values({"material.roughness": alpha_g, "material.micro_roughness": alpha_l,
                               "material.max_anisotropy": 64.0})
    a = view_image(session, scene, "anisotropy", 32)
    mu = np.sqrt(np.square(alpha_g) - np.square(alpha_l))
    assert np.allclose(a, mu.max() / mu.min(), rtol=1e-4), (float(a.min()), float(a.max()), mu.max() / mu.min())
    off = view_image(session, scene.with_values({"material.zk16.aniso_glints": False}), "anisotropy", 32)
    assert np.allclose(off, 1.0, rtol=1e-4)
