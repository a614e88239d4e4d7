"""zk16 over footprints the probe scene cannot make: rotated, far from the origin at
negative coordinates, and beyond the talk's 16:1 anisotropy.

tools/footprint.frag evaluates glint_ndf for pixels whose footprint is a
rectangle of sides (s, s a) turned by an angle; every pixel has the same
exact law (docs/accuracy.md section 1) with N = N_mu s^2 a. Four independent
256x256 images (texture tiles far apart) per case give about 262,000
pixels; with N P_g = 1.1 (sigma 0.94) and the batch-means SE (neighbours
share cells) the SE of the bias is about 0.3%, so the bound 4 SE (a correct
method fails a case with probability 6e-5) is also well inside 2%.
"""

import math

import numpy as np
import pytest

from conftest import render_fullscreen
from glintview import ruler
from glintview.programs import method_define
from glintview.probe import view_image
from glintview.renderer import parameter_uniforms

HALF = (0.1, 0.05, 1.0)
DENSITY = 3e6
PIXEL = 1.0 / 256.0


def measure(ctx, session, changes, angle, aspect=1.0, pixel=PIXEL, tile=(0, 0), repeats=4, size=256):
    scene = session.load_scene("probe").with_values({"material.method": "zk16", "material.density": DENSITY,
                                                    "material.density_randomization": 0.0, **changes})
    v = scene.values
    uniforms = {**parameter_uniforms(session.catalog, v), "uPixel": pixel, "uAspect": aspect,
                "uAngle": math.radians(angle), "uHalf": HALF}
    images = []
    for r in range(repeats):
        uniforms["uTile"] = (tile[0] + 1000 * r, tile[1] + 700 * r)
        img = render_fullscreen(ctx, session.library, "tools/footprint.frag", uniforms, (size, size),
                                method_define(session.catalog, v["material.method"], v))
        images.append(img[..., 0])
    h = np.array(HALF) / np.linalg.norm(HALF)
    p = ruler.reflect_probability(h, v["material.roughness"], v["material.micro_roughness"])
    area = pixel * pixel * aspect
    m = ruler.Model(area=area, anisotropy=aspect, N=v["material.density"] * area, P_g=p, half_vector=tuple(h))
    return ruler.measure(images, m)


FAITHFUL = {"material.zk16.coverage": "points", "material.zk16.level_blend": "split", "material.zk16.swizzle": False}
CASES = [(angle, aspect) for angle in (0.0, 30.0, 45.0, 135.0) for aspect in (1.0, 3.0)]


@pytest.mark.parametrize("mode", ["defaults", "points", "faithful"])
@pytest.mark.parametrize("angle,aspect", CASES)
def test_rotated_footprints_are_unbiased(ctx, session, mode, angle, aspect):
    changes = {"defaults": {}, "points": {"material.zk16.coverage": "points"}, "faithful": FAITHFUL}[mode]
    f = measure(ctx, session, changes, angle, aspect)
    assert f.finite
    assert abs(f.bias) < 4 * f.bias_se and abs(f.bias) < 0.02, (f.bias, f.bias_se)
    if mode == "faithful":
        # exact counts in every cell and level: the contrast of the exact law. The SE of a
        # std ratio over 262k pixels is about 0.005 (0.015 with neighbour correlation); 0.05
        # still fails the talk's blend (0.80 mid-transition) or a correlated split (1.15).
        assert abs(f.contrast - 1.0) < 0.05, f.contrast


def test_swizzle_works_at_negative_coordinates(ctx, session):
    # mid-transition (pixel 2^-8.5) the talk's blend with the swizzle keeps a
    # contrast of about 0.82, without it about 0.71 (two independent levels):
    # measured on both sides of the origin, the swizzle must act alike
    mid = 2.0 ** -8.5
    pos = measure(ctx, session, {}, 0.0, pixel=mid, tile=(5000, 7000))
    neg = measure(ctx, session, {}, 0.0, pixel=mid, tile=(-50000, -70000))
    off = measure(ctx, session, {"material.zk16.swizzle": False}, 0.0, pixel=mid, tile=(-50000, -70000))
    assert abs(pos.contrast - neg.contrast) < 0.04, (pos.contrast, neg.contrast)
    assert neg.contrast > off.contrast + 0.06, (neg.contrast, off.contrast)


@pytest.mark.parametrize("changes,aspect", [
    ({"material.max_anisotropy": 40.0}, 40.0),
    ({"material.zk16.level_bias": -4.0}, 1.0),
])
def test_no_footprint_is_cut_short_by_the_cell_cap(ctx, session, changes, aspect):
    # beyond the talk's 16:1 (or at a much finer level) a footprint spans more
    # cells than one level may visit; the level must move up rather than drop
    # the far end of the footprint (which showed as contrast 1.1 to 1.4 here)
    f = measure(ctx, session, {**FAITHFUL, **changes}, 20.0, aspect, pixel=PIXEL / math.sqrt(aspect))
    assert abs(f.bias) < 4 * f.bias_se and abs(f.bias) < 0.02
    assert abs(f.contrast - 1.0) < 0.05, f.contrast


@pytest.mark.parametrize("method", ["zk16", "fpp"])
@pytest.mark.parametrize("tilt,limit", [(80.0, 16.0), (87.0, 16.0), (87.0, 4.0), (87.0, 64.0), (60.0, 1.5)])
def test_the_anisotropy_view_is_held_at_the_limit(session, method, tilt, limit):
    # The probe tilted about u: every footprint is a rectangle of aspect 1 / cos(tilt) (5.76 at 80
    # degrees, 19.1 at 87). lib/footprint.glsl holds the short side to at least 1 / max_anisotropy of
    # the long one, so the `anisotropy` view (major / minor) is min(1 / cos(tilt), max_anisotropy)
    # exactly: a known answer, no sampling error (float32 derivatives: 1e-4 relative measured at most).
    scene = session.load_scene("probe").with_values({
        "material.method": method, "probe.tilt": tilt, "material.max_anisotropy": limit,
        "material.density_randomization": 0.0})
    a = view_image(session, scene, "anisotropy", 32)
    want = min(1.0 / math.cos(math.radians(tilt)), limit)
    assert np.allclose(a, want, rtol=1e-3), (float(a.min()), float(a.max()), want)
