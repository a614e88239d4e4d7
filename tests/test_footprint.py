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


# lib/footprint.glsl's own functions, through a test program written next to a copy of the shader tree
# (the tree itself is not touched): footprint() for given derivatives, cell_of_centre() for given cells.
SHAPE_FRAG = """#version 410 core
#include "lib/common.glsl"
#include "lib/footprint.glsl"
uniform int uMode;        // 0: footprint shape, 1: the cell of the centre at level uLevel
uniform float uMaxAniso;
uniform int uLevel;
out vec4 fragColor;
void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    if (uMode == 0) {
        // pixel (i, j): a parallelogram of sides 1e-3 and aspect 1 + j / 2 turned by i * pi / 16,
        // its second side sheared by 0.3 of the first
        float ang = float(p.x) * 3.14159265 / 16.0;
        float asp = 1.0 + 0.5 * float(p.y);
        vec2 e = vec2(cos(ang), sin(ang)), n = vec2(-e.y, e.x);
        vec2 dx = 1e-3 * e;
        vec2 dy = 1e-3 * (asp * n + 0.3 * e);
        Footprint f = footprint(vec2(0.5), ivec2(0), dx, dy, vec2(1.0), uMaxAniso);
        fragColor = vec4(f.major * 1e3, f.minor * 1e3, f.dir);
    } else {
        // pixel (i, j): the point (-i * 7 - 0.25, j * 5 - 40.5) of the level-0 grid
        ivec2 tile = ivec2(-p.x * 7 - 1, p.y * 5 - 41);
        Footprint f = footprint(vec2(0.75, 0.5), tile, vec2(1e-3, 0.0), vec2(0.0, 1e-3), vec2(1.0), 16.0);
        uvec2 cell;
        vec2 inside;
        cell_of_centre(f, uLevel, cell, inside);
        fragColor = vec4(vec2(ivec2(cell)), inside);
    }
}
"""


@pytest.fixture(scope="module")
def shape_library(session, tmp_path_factory):
    import shutil

    from glintview.glsl.library import ShaderLibrary

    root = tmp_path_factory.mktemp("shaders") / "shaders"
    shutil.copytree(session.library.root, root)
    (root / "tools" / "footprint_shape.frag").write_text(SHAPE_FRAG)
    lib = ShaderLibrary(session.ctx, root)
    yield lib
    lib.release()


@pytest.mark.parametrize("limit", [64.0, 4.0])
def test_the_footprint_is_the_principal_axes_of_the_pixel(ctx, shape_library, limit):
    # Known answer (float64 here, float32 there: 1e-4 relative): the long side is the square root of the
    # largest eigenvalue of J J^T (J = [dx dy]), along its eigenvector; the short side is the area
    # |det J| over the long one, held to at least 1 / limit of it. 16 angles x 8 aspects, all sheared.
    out = render_fullscreen(ctx, shape_library, "tools/footprint_shape.frag",
                            {"uMode": 0, "uMaxAniso": limit, "uLevel": 0}, (16, 8)).astype(np.float64)
    for j in range(8):
        for i in range(16):
            ang, asp = i * math.pi / 16, 1.0 + 0.5 * j
            e, n = np.array([math.cos(ang), math.sin(ang)]), np.array([-math.sin(ang), math.cos(ang)])
            jac = np.column_stack([e, asp * n + 0.3 * e])
            w, vecs = np.linalg.eigh(jac @ jac.T)
            major = math.sqrt(w[-1])
            minor = max(abs(np.linalg.det(jac)) / major, major / limit)
            major_got, minor_got, dx, dy = out[j, i]
            assert abs(major_got / major - 1) < 1e-4 and abs(minor_got / minor - 1) < 1e-4, (i, j, out[j, i], major, minor)
            assert abs(abs(dx * vecs[0, -1] + dy * vecs[1, -1]) - 1) < 1e-4, (i, j, out[j, i], vecs[:, -1])


@pytest.mark.parametrize("level", [-2, 0, 1, 3])
def test_the_cell_of_the_centre_is_a_floor_division_at_negative_coordinates(ctx, shape_library, level):
    # Known answer: the centre (x, y) of the level-0 grid lies in the level-L cell floor((x, y) / 2^L),
    # at (x, y) / 2^L minus that cell; x runs over negative values (where a division truncating
    # toward zero, rather than a floor, lands in the neighbour cell), y over both signs.
    out = render_fullscreen(ctx, shape_library, "tools/footprint_shape.frag",
                            {"uMode": 1, "uMaxAniso": 16.0, "uLevel": level}, (16, 16)).astype(np.float64)
    ys, xs = np.mgrid[0:16, 0:16]
    px, py = -xs * 7 - 1 + 0.75, ys * 5 - 41 + 0.5
    s = 2.0 ** level
    cx, cy = np.floor(px / s), np.floor(py / s)
    assert np.array_equal(out[..., 0], cx) and np.array_equal(out[..., 1], cy), (out[..., 0][0, :4], cx[0, :4])
    assert np.allclose(out[..., 2], px / s - cx, atol=1e-6) and np.allclose(out[..., 3], py / s - cy, atol=1e-6)


def raw_images(ctx, session, changes, pixel, repeats=2, size=128):
    """tools/footprint.frag's D / D_g for square footprints of side ``pixel`` (zk16 unless changed)."""
    scene = session.load_scene("probe").with_values({"material.method": "zk16", "material.density": DENSITY,
                                                    "material.density_randomization": 0.0, **changes})
    v = scene.values
    uniforms = {**parameter_uniforms(session.catalog, v), "uPixel": pixel, "uAspect": 1.0, "uAngle": 0.0,
                "uHalf": HALF}
    out = []
    for r in range(repeats):
        uniforms["uTile"] = (1000 * r, 700 * r)
        out.append(render_fullscreen(ctx, session.library, "tools/footprint.frag", uniforms, (size, size),
                                     method_define(session.catalog, v["material.method"], v))[..., 0])
    return np.array(out)


@pytest.mark.parametrize("changes", [{}, {"material.zk16.level_blend": "split"}], ids=["linear", "split"])
def test_no_jump_across_a_level_boundary(ctx, session, changes):
    # Zooming through a level boundary (pixel 2^-8: lod -8 exactly) must not change the picture: just
    # below it the blend is almost all the finer level's neighbour-to-be (t -> 1), just above almost all
    # the level itself (t -> 0), the same cells either way. Pixels 0.02% smaller and larger move each
    # footprint by at most 0.03 pixels, so the two images agree pixel for pixel but for the few counts
    # a footprint's edge changes: measured correlation 0.976; a blend that jumps levels at the
    # boundary correlates the two images as unrelated levels do (measured below 0.5). (fpp's level is
    # the material's, not the footprint's: it has no such boundary; tests/test_fpp.py tests its shares.)
    pixel = 2.0 ** -8
    below = raw_images(ctx, session, changes, pixel * (1 - 2e-4))
    above = raw_images(ctx, session, changes, pixel * (1 + 2e-4))
    r = float(np.corrcoef(below.ravel(), above.ravel())[0, 1])
    assert r > 0.9, r
