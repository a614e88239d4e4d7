"""The peer methods (chermain20, deliot23) in the harness: finite everywhere, converging to their limit
where dense, every published switch effective, and their measured departure from the exact model pinned.

Neither peer follows the exact model of docs/accuracy.md, and these tests
do not pretend they do: where its figures differ, a test asserts the
measured behaviour with a tolerance from its sampling error, so that a
regression of the port is caught (docs/methods-background.md lists what
the public code does). The measured reference values were taken with
`glintview stats --method NAME` on llvmpipe at the commit that added them.
"""

import math

import numpy as np
import pytest

from glintview import ruler
from glintview.probe import ndf_ratio
from extremes import assert_finite_everywhere, extreme_configs

PEERS = ("chermain20", "deliot23")


@pytest.fixture(scope="module")
def probe(session):
    return session.load_scene("probe", overrides={"material.density_randomization": 0.0})


@pytest.mark.parametrize("method", PEERS)
def test_no_nan_or_inf_in_any_view(session, probe, method):
    # the extreme sweep zk16 and naive pass (tests/extremes.py), with fewer random points
    configs = extreme_configs(2020, random_points=6, extra=[
        {"material.roughness": 1.0, "material.micro_roughness": 0.99, "light.elevation": 5.0}])
    assert_finite_everywhere(session, probe.with_values({"material.method": method}), configs, method)


def test_chermain_is_the_smooth_beckmann_brdf_where_dense(session, probe):
    # The limit: once every cell's distribution level reaches the dictionary's
    # top (16) the cell is the Beckmann P22 of alpha_g, and any weighted mean of
    # it is D_g exactly. Here a cell holds ~4^24.7 microfacets: level 24.7, its
    # jitter (zeta = 2) reaching below 15.5 with probability 2e-6 per cell.
    x = ndf_ratio(session, probe.with_values({"material.method": "chermain20", "material.density": 1e15,
                                              "probe.extent": 100.0}), 64)
    assert abs(float(x.mean()) - 1.0) < 1e-3 and float(x.std()) < 1e-3, (x.mean(), x.std())


def test_deliot_mean_converges_to_beckmann_where_dense(session, probe):
    # The limit: D(h) = D_g, the Beckmann NDF handed to it. A vertex with n
    # microfacets at weight w has mean count (1 - (1 - p)^(w n)) (1 + (w n - 1) p)
    # = w n p + (1 - p) when w n p >> 1: each of the (up to four) grids adds a
    # relative bias (1 - p) / (n p). Here n p ~ 3e5 per vertex: bias < 2e-5,
    # far below the 1% convergence bound of docs/accuracy.md.
    scene = probe.with_values({"material.method": "deliot23", "material.density": 1e12})
    x = ndf_ratio(session, scene, 64)
    assert abs(float(x.mean()) - 1.0) < 0.01, x.mean()


SWITCHES = {
    "chermain20": [("microfacet_relative_area", 0.3, {}), ("density_randomisation", 0.5, {}),
                   ("max_anisotropy", 2.0, {"probe.tilt": 80.0, "light.elevation": 20.0, "light.azimuth": -90.0}),
                   ("rotation", False, {})],
    "deliot23": [("screen_space_scale", 1.0, {}),
                 ("fix_count", True, {"material.micro_roughness": 0.28, "material.density": 2e3}),
                 ("round_count", True, {})],
}


@pytest.mark.parametrize("method,switch,value,changes",
                         [(m, *s) for m, ss in SWITCHES.items() for s in ss], ids=lambda v: str(v))
def test_each_published_switch_changes_the_image(session, probe, method, switch, value, changes):
    base = probe.with_values({**changes, "material.method": method})
    a = ndf_ratio(session, base, 64)
    b = ndf_ratio(session, base.with_values({f"material.{method}.{switch}": value}), 64)
    assert np.isfinite(b).all()
    assert float(np.abs(a - b).mean()) > 1e-3 * max(float(a.mean()), 1e-6), f"{method}.{switch}={value} changes nothing"


# Measured on llvmpipe with `glintview stats --method NAME` and these tests' own
# images (4 independent 128 x 128 images per point): the mean of X and the
# contrast ratio std(X) / sigma_exact.
MEASURED = {
    # Chermain: the mean near 1 (the half-texel lookup offset is small at the
    # default roughness), contrast far above 1 (a product of two random
    # marginals is not a sum of independent lobes); never a black pixel.
    ("chermain20", "default"): {"mean": 0.999, "contrast": 2.29},
    ("chermain20", "sparse"): {"mean": 0.985, "contrast": 1.65},
    # Deliot: the mean high at medium counts (the "1 +" of the first hit), the
    # contrast a quarter of the exact one (bilinear slope and barycentric
    # blending), no black pixel.
    ("deliot23", "default"): {"mean": 1.150, "contrast": 0.255},
    ("deliot23", "sparse"): {"mean": 1.249, "contrast": 0.278},
}
POINTS = {"default": {}, "sparse": {"probe.extent": 0.5}}


@pytest.mark.parametrize("method,point", list(MEASURED), ids=lambda v: str(v))
def test_measured_departure_from_the_exact_model(session, probe, method, point):
    scene = probe.with_values({**POINTS[point], "material.method": method})
    m = ruler.model(scene.values, 128)
    means, contrasts, zeros = [], [], []
    for k in range(4):
        x = ndf_ratio(session, scene.with_values({"probe.uv_offset": 1000.0 * k}), 128).astype(np.float64)
        means.append(x.mean())
        contrasts.append(x.std() / m.sigma)
        zeros.append(float((x == 0).mean()))
    ref = MEASURED[(method, point)]
    # tolerance: 4 standard errors of the mean over the 4 independent images,
    # plus the reference's own rounding (1% of its value)
    for name, values in (("mean", means), ("contrast", contrasts)):
        se = float(np.std(values, ddof=1)) / math.sqrt(len(values))
        got = float(np.mean(values))
        assert abs(got - ref[name]) <= 4.0 * se + 0.01 * ref[name], (method, point, name, got, ref[name], se)
    # neither peer leaves a pixel black where the exact model has (1 - P_g)^N of them
    assert max(zeros) < 0.01 < (1.0 - m.P_g) ** m.N or (1.0 - m.P_g) ** m.N < 0.01
