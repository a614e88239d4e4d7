"""deliot23: the grid selection of its tetrahedral interpolation against numpy, and its noise texture's law."""

import itertools
import math

import numpy as np

from glintview.peers import noise
from peerutil import run_probe_program

# The published triangulations (Fig. 6): corners (rotation, ratio, level) of the prism
CENTRE = {"a": (0, 1, 0), "b": (0, 0, 0), "c": (1, 1, 0), "d": (0, 1, 1), "e": (0, 0, 1), "f": (1, 1, 1)}
CENTRE_TETRA = ["aedf", "feca", "bace"]
NORMAL = {"a": (0, 1, 0), "b": (0, 0, 0), "c": (0.5, 1, 0), "d": (1, 0, 0), "e": (1, 1, 0), "f": (0, 1, 1),
          "g": (0, 0, 1), "h": (0.5, 1, 1), "i": (1, 0, 1), "j": (1, 1, 1)}
NORMAL_TETRA = ["afhg", "cahg", "bacg", "bgic", "dbci", "cghi", "cjhi", "eicj", "deci"]


def _expected(duvdx, duvdy, scale):
    """(weights by corner code, lod, ratio) from numpy: eigen decomposition, bins, and the tetrahedron holding the point."""
    J = np.array([duvdx, duvdy], dtype=np.float64)
    w, v = np.linalg.eigh(J.T @ J)
    minor, major = math.sqrt(w[0]), math.sqrt(w[1])
    axis = v[:, 1] if v[0, 1] <= 0 else -v[:, 1]
    ratio = major / minor
    lod = math.log2(minor * scale)
    t_lod = lod - math.floor(lod)
    r0 = max(2.0 ** math.floor(math.log2(ratio)), 1.0)
    t_ratio = min(max(ratio / r0 - 1.0, 0.0), 1.0)
    theta = math.degrees(math.atan2(-axis[0], axis[1]))
    grid = 90.0 / max(r0, 2.0)
    half = grid / 2.0
    bin0 = math.floor(theta / half) * half  # the half bin holding theta
    t_theta = (theta - bin0) / half
    centre = r0 == 1.0
    verts, tetra = (CENTRE, CENTRE_TETRA) if centre else (NORMAL, NORMAL_TETRA)
    q = np.array([t_theta * t_ratio if centre else t_theta, t_ratio, t_lod])
    for names in tetra:
        P = np.array([verts[c] for c in names], dtype=np.float64)
        bary = np.linalg.solve(np.vstack([P.T, np.ones(4)]), np.append(q, 1.0))
        if bary.min() >= -1e-6:
            codes = {}
            for p, b in zip(P, bary):
                x = 3.0 if centre and p[1] == 0 else 2.0 * p[0]
                code = x + 4 * p[1] + 8 * p[2]
                codes[code] = codes.get(code, 0.0) + b
            return codes, lod, ratio
    raise AssertionError("no tetrahedron holds the point")


def test_grid_selection_weights_equal_numpy(session, tmp_path):
    rng = np.random.default_rng(23)
    cases = [((0.01, 0.0), (0.0, 0.01)), ((0.01, 0.0), (0.0, 0.03)), ((0.002, 0.001), (-0.003, 0.006)),
             ((0.05, 0.0), (0.0, 0.011))]
    for _ in range(28):
        ang = rng.uniform(0, math.pi)
        a = 10 ** rng.uniform(-4, 0)
        b = a * 10 ** rng.uniform(0, 1.5)
        R = np.array([[math.cos(ang), -math.sin(ang)], [math.sin(ang), math.cos(ang)]])
        shear = rng.uniform(-0.3, 0.3)
        M = R @ np.array([[a, shear * a], [0.0, b]])
        cases.append((tuple(M[:, 0]), tuple(M[:, 1])))
    n = len(cases)
    decls = f"uniform vec2 uDx[{n}];\nuniform vec2 uDy[{n}];\n"
    body = ("    DlGrids G = dl_grids(uDx[i / 2], uDy[i / 2], 1.5);\n"
            "    vec4 code;\n"
            "    for (int k = 0; k < 4; ++k) code[k] = G.corner[k].x + 4.0 * G.corner[k].y + 8.0 * G.corner[k].z;\n"
            "    out_ = (i % 2 == 0) ? G.weight : code;\n"
            "    if (i % 2 == 1) out_ = code;")
    out = run_probe_program(session, tmp_path, "deliot23", body,
                            {"uDx": [c[0] for c in cases], "uDy": [c[1] for c in cases]}, 2 * n, decls=decls)
    checked = 0
    for k, (dx, dy) in enumerate(cases):
        weights, codes = out[2 * k], out[2 * k + 1]
        want, lod, ratio = _expected(dx, dy, 1.5)
        # near a bin, ratio or level edge float rounding may pick the neighbour tetrahedron: skip those
        edges = [lod - math.floor(lod), math.log2(ratio) % 1.0]
        if min(min(e, 1 - e) for e in edges) < 1e-4:
            continue
        got = {}
        for c, wgt in zip(codes, weights):
            got[float(c)] = got.get(float(c), 0.0) + float(wgt)
        for c in set(got) | set(want):
            assert abs(got.get(c, 0.0) - want.get(c, 0.0)) < 2e-4, (k, dx, dy, got, want)
        assert abs(sum(weights) - 1.0) < 1e-5 and min(weights) > -1e-4
        checked += 1
    assert checked >= n - 4


def test_noise_texture_law():
    size = 64
    tex = noise.generate(size=size, seed=2023)
    assert tex.shape == (size, size, 4) and tex.dtype == np.uint32
    u, g = noise.unpack(tex[..., 0])
    # uniform: mean 1/2, variance 1/12; normal: mean 0, variance 1 (4096 samples: SE 0.0045, 0.0156)
    assert abs(u.mean() - 0.5) < 4 * math.sqrt(1 / 12 / u.size)
    assert abs(u.var() - 1 / 12) < 4 * math.sqrt(1 / 180 / u.size)
    assert abs(g.mean()) < 4 / math.sqrt(g.size) and abs(g.var() - 1.0) < 4 * math.sqrt(2 / g.size)
    # independent of each other
    assert abs(np.corrcoef(u.ravel(), g.ravel())[0, 1]) < 4 / math.sqrt(u.size)
    # the four channels are the corners (x, y), (x, y + 1), (x + 1, y), (x + 1, y + 1), wrapping
    base = tex[..., 0]
    for ch, (dx, dy) in enumerate([(0, 0), (0, 1), (1, 0), (1, 1)]):
        for y, x in itertools.product((0, 5, size - 1), (0, 7, size - 1)):
            assert tex[y, x, ch] == base[(y + dy) % size, (x + dx) % size]
