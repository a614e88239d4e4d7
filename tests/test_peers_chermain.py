"""chermain20: its dictionary against the paper's definition, and its intermediate values against numpy."""

import math
import re
from statistics import NormalDist

import numpy as np
import pytest

from conftest import REPO
from glintview import textures
from glintview.peers import dictionary
from glintview.probe import view_image
from peerutil import run_probe_program

M32 = 0xFFFFFFFF


def test_shader_constants_match_the_texture_declaration(session):
    (decl,) = session.catalog.methods["chermain20"].textures
    args = dict(decl.args)
    text = (REPO / "shaders/glints/chermain20.glsl").read_text()
    assert int(re.search(r"#define CH_NLEVELS (\d+)", text).group(1)) == args["nlevels"]
    assert float(re.search(r"#define CH_N ([\d.]+)", text).group(1)) == args["n"]
    assert float(re.search(r"#define CH_ALPHA_DICT ([\d.]+)", text).group(1)) == args["alpha_dict"]


def test_dictionary_follows_the_paper_definition():
    # Small dictionary (6 levels, 12 distributions, 128 texels); the paper's
    # definition (section 5.1): level l of a marginal is 2^(l+1) normal lobes of
    # deviation sigma_l at +-mean_i, i < 2^l, the means drawn from N(0, alpha/sqrt 2).
    nl, n, reso, alpha, lobe = 6, 12, 128, 0.5, 0.02
    tab = dictionary.generate(nlevels=nl, n=n, distreso=reso, alpha_dict=alpha, std_dev_lobe=lobe, seed=7)
    assert tab.shape == (nl * n // 3, reso, 3) and tab.dtype == np.float32
    means = dictionary.lobe_means(nl, n, alpha, 7)
    s = dictionary.slopes(reso, alpha)
    h = s[1]
    sigma = alpha / math.sqrt(2.0)
    for level in range(nl):
        for i in range(n // 3):
            for c in range(3):
                v = tab[level * (n // 3) + i, :, c].astype(np.float64)
                # normalised: the interpolant integrates to 1
                assert abs(dictionary.interpolant_integral(v, reso, alpha) - 1.0) < 1e-5
                # the mixture of the level's 2^l lobe pairs, evaluated here directly
                m = means[i, c, : 2 ** level]
                ref = (np.exp(-0.5 * ((s[:, None] - m) / lobe) ** 2) + np.exp(-0.5 * ((s[:, None] + m) / lobe) ** 2)).sum(1)
                ref /= dictionary.interpolant_integral(ref, reso, alpha)
                assert np.allclose(v, ref, rtol=1e-4, atol=1e-6 * ref.max())
                # its second moment (symmetric: the mean is 0) is the lobes' spread plus one lobe's
                m2 = 2.0 * h * float((v * s ** 2).sum())
                expect = float((m ** 2).mean()) + lobe ** 2
                assert abs(m2 - expect) < 0.02 * expect + 2 * h * h, (level, i, c, m2, expect)
    # the number of lobes: level 0 of each marginal has one lobe pair, so one peak on |s| >= 0
    # (two where its mean is within a lobe of 0 they merge into one at 0); level l at most 2^l peaks
    for level in range(3):
        for i in range(n // 3):
            v = tab[level * (n // 3) + i, :, 0]
            big = v[1:-1] > 1e-3 * v.max()  # float32 tails far from every lobe are rounding noise
            peaks = int(((v[1:-1] > v[:-2]) & (v[1:-1] >= v[2:]) & big).sum()) + int(v[0] >= v[1] and v[0] > 1e-3 * v.max())
            assert 1 <= peaks <= 2 ** level, (level, i, peaks)
    # at high levels the lobes fill the Beckmann marginal: its variance sigma^2 + lobe^2 within the
    # sampling error of 2^l squared normals (relative SE sqrt(2 / 2^l))
    top = tab[(nl - 1) * (n // 3):(nl) * (n // 3)].astype(np.float64)
    m2 = 2.0 * h * (top * s[None, :, None] ** 2).sum(axis=1)
    rel = math.sqrt(2.0 / 2 ** (nl - 1))
    assert abs(m2.mean() / (sigma ** 2 + lobe ** 2) - 1.0) < 4 * rel / math.sqrt(m2.size)


def test_footprint_level_and_anisotropy_equal_numpy(session):
    probe = session.load_scene("probe", overrides={"material.method": "chermain20"})
    size = 32
    for extent, tilt in ((1.0, 0.0), (0.01, 0.0), (3.0, 60.0), (0.5, 85.0), (1e-6, 0.0), (200.0, 0.0)):
        scene = probe.with_values({"probe.extent": extent, "probe.tilt": tilt, "light.elevation": 80.0})
        du = extent / size
        dv = extent / (size * math.cos(math.radians(tilt)))
        major, minor = max(du, dv), min(du, dv)
        if minor * 8.0 < major:  # the published clamp lengthens the shorter derivative
            minor = major / 8.0
        level = min(max(15.0 + math.log2(minor), 0.0), 29.0) - 15.0
        got = view_image(session, scene, "level", size)
        assert np.allclose(got, level, atol=2e-4), (extent, tilt, got.mean(), level)
        aniso = view_image(session, scene, "anisotropy", size)
        assert np.allclose(aniso, major / minor, rtol=1e-3), (extent, tilt, aniso.mean(), major / minor)


def _hash(n):
    n = np.uint64(n) & M32
    n = ((n << np.uint64(13)) & M32) ^ n
    inner = ((((n * n) & M32) * np.uint64(15731)) + np.uint64(789221)) & M32  # uint32 arithmetic, kept in range
    n = (n * inner + np.uint64(1376312589)) & M32
    return float(np.float32(float(n & np.uint64(0x7FFFFFFF))) / np.float32(float(0x7FFFFFFF)))


def _lookup(table, row, x, c):
    """GL_LINEAR with clamp to edge along a row of texels at (k + 0.5) / width."""
    w = table.shape[1]
    pos = x * w - 0.5
    k0 = math.floor(pos)
    f = pos - k0
    a = table[row, min(max(k0, 0), w - 1), c]
    b = table[row, min(max(k0 + 1, 0), w - 1), c]
    return (1 - f) * a + f * b


def _cell_p22(table, slope, level, cell, alpha, density, area_share=1.0, zeta=2.0, rotation=True):
    seed = (cell[0] * 2 ** level + 1549 * cell[1] * 2 ** level) & M32
    if _hash(seed * 13) > area_share:
        return 0.0, -1.0
    ld = 0.5 * (2.0 * (level - 15) + math.log2(density))
    u = min(max(_hash(seed * 2171), 1e-7), 1 - 1e-7)
    ld += zeta * NormalDist().inv_cdf(u)
    li = min(max(math.floor(ld + 0.5), 0), 16)
    if li == 16:
        r = np.asarray(slope) / alpha
        return math.exp(-float(r @ r)) / (math.pi * alpha[0] * alpha[1]), 16.0
    theta = 2 * math.pi * _hash(seed) if rotation else 0.0
    k = np.asarray(slope) * 0.5 / np.asarray(alpha)
    r = np.abs([k[0] * math.cos(theta) + k[1] * math.sin(theta), -k[0] * math.sin(theta) + k[1] * math.cos(theta)])
    lim = 0.5 * 0.70710678 * 4.0
    if r.max() > lim:
        return 0.0, float(li)
    i = min(math.floor(_hash(seed * 16807) * 192), 191)
    j = min(math.floor(_hash(seed * 48271) * 192), 191)
    pi_ = _lookup(table, li * 64 + i // 3, r[0] / lim, i % 3)
    pj_ = _lookup(table, li * 64 + j // 3, r[1] / lim, j % 3)
    return pi_ * pj_ * 0.25 / (alpha[0] * alpha[1]), float(li)


def test_cell_dictionary_lookup_equals_numpy(session, tmp_path):
    (decl,) = session.catalog.methods["chermain20"].textures
    table = textures.load(decl).astype(np.float64)
    rng = np.random.default_rng(5)
    n = 24
    cases = []
    for _ in range(n):
        cases.append((rng.uniform(-0.4, 0.4, 2), int(rng.integers(0, 20)), rng.integers(0, 2 ** 20, 2),
                      (float(rng.uniform(0.1, 0.6)), float(rng.uniform(0.1, 0.6))), float(10 ** rng.uniform(4, 12))))
    # one program, the inputs as uniform arrays indexed by the pixel
    body = ("    float dl;\n"
            "    ch_density = uDensity;  // glint_ndf sets it from g.density\n"
            "    float v = ch_cell_p22(uSlopes[i], uLevels[i], uvec2(uCells[i]), uAlphas[i], dl);\n"
            "    out_ = vec4(v, dl, 0.0, 1.0);")
    decls = (f"uniform vec2 uSlopes[{n}];\nuniform int uLevels[{n}];\nuniform ivec2 uCells[{n}];\n"
             f"uniform vec2 uAlphas[{n}];\n")
    densities = {c[4] for c in cases}
    got = {}
    for density in sorted(densities):
        idx = [k for k, c in enumerate(cases) if c[4] == density]
        uni = {"uSlopes": [tuple(cases[k][0]) for k in idx] + [(0.0, 0.0)] * (n - len(idx)),
               "uLevels": [cases[k][1] for k in idx] + [0] * (n - len(idx)),
               "uCells": [tuple(int(v) for v in cases[k][2]) for k in idx] + [(0, 0)] * (n - len(idx)),
               "uAlphas": [cases[k][3] for k in idx] + [(0.3, 0.3)] * (n - len(idx)),
               "uDensity": density, "p_microfacet_relative_area": 1.0, "p_density_randomisation": 2.0,
               "p_rotation": 1}
        out = run_probe_program(session, tmp_path, "chermain20", body, uni, n, decls=decls)
        for j, k in enumerate(idx):
            got[k] = out[j]
    levels_seen = set()
    for k, (slope, level, cell, alpha, density) in enumerate(cases):
        ref, li = _cell_p22(table, slope, level, [int(c) for c in cell], alpha, density)
        v, dl = got[k][0], got[k][1]
        assert dl == li, (k, dl, li)
        levels_seen.add(li)
        # linear filtering's weights are fixed point on GPUs (8 bits on some): 1% of the texel step
        assert abs(v - ref) <= 0.01 * abs(ref) + 1e-4, (k, v, ref)
    assert len(levels_seen) >= 4, levels_seen  # the cases cover several dictionary levels

