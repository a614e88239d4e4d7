"""Prefiltering an equirectangular environment for the smooth part of the material.

(a) Irradiance as 9 spherical-harmonic coefficients per RGB channel
(Ramamoorthi and Hanrahan, "An Efficient Representation for Irradiance
Environment Maps", SIGGRAPH 2001): L_lm = integral of L(w) Y_lm(w) dw (their
eq. 2) for l <= 2, and E(n) = sum_lm A_l L_lm Y_lm(n) with A_0 = pi,
A_1 = 2 pi / 3, A_2 = pi / 4 (eq. 8 and 12). We store ``c_lm = A_l L_lm / pi``
so that the shader's sum is E(n) / pi, and the diffuse body is
``albedo * sum c_lm Y_lm(n)``. The integrals are exact for the image taken as
constant over each texel: every basis function is a product of a function of
cos t and one of the azimuth, each integrated in closed form over the texel.

(b) The specular lobe: the split-sum's first factor (Karis, "Real Shading in
Unreal Engine 4", SIGGRAPH 2013 course) with n = v = r, for the Beckmann NDF:
with h = normalize(r + l) the weight of light from l is D(h) (n.l) over n.l > 0
(the pdf of l from D(h) (n.h), D / (4 v.h), times n.l; the constants cancel
in the normalisation), so

    P(r, alpha) = sum_l L(l) D(h) (r.l) dw_l / sum_l D(h) (r.l) dw_l,

D(h) = exp(-tan^2 t_h / alpha^2) / (pi alpha^2 cos^4 t_h), tan^2 t_h = (1 - r.l) / (1 + r.l).
The kernel depends on r.l only, so on a latitude-longitude grid, for one output
row, it depends only on the source row and the column offset: each output row
is a sum over source rows of circular convolutions along the row, done by FFT.
``LEVELS`` levels at alpha_k = ALPHA_MIN (ALPHA_MAX / ALPHA_MIN)^(k / (LEVELS - 1)),
level k at (W0 / 2^k) x (H0 / 2^k) texels (the lobe is always wider than a
texel), which are the mip levels of one texture: the shader's textureLod at
level (LEVELS - 1) log(alpha / ALPHA_MIN) / log(ALPHA_MAX / ALPHA_MIN) blends
two neighbouring alphas. Anisotropic roughness is looked up at sqrt(ax ay),
the isotropic alpha of the same lobe area (an approximation: the lobe's
stretch along the tangent is lost).
"""

from __future__ import annotations

import numpy as np

from glintview.environment import equirect

ALPHA_MIN, ALPHA_MAX, LEVELS = 0.01, 1.0, 7
BASE_WIDTH = (256, 1024)  # the finest level's width: a power of two in this range, at most the source's
_TAIL = 13.8  # exp(-13.8) = 1e-6: the lobe is cut where D has fallen to a millionth of its peak

# real spherical harmonics up to l = 2 (Ramamoorthi and Hanrahan eq. 3), order
# (0,0), (1,-1), (1,0), (1,1), (2,-2), (2,-1), (2,0), (2,1), (2,2)
SH_BAND = np.array([0, 1, 1, 1, 2, 2, 2, 2, 2])
# the normalisations: 1 / (2 sqrt(pi)), sqrt(3 / (4 pi)), sqrt(15 / (4 pi)), sqrt(5 / (16 pi)), sqrt(15 / (16 pi))
_K0, _K1, _K2 = 0.5 / np.sqrt(np.pi), np.sqrt(3 / (4 * np.pi)), np.sqrt(15 / (4 * np.pi))
_K20, _K22 = np.sqrt(5 / (16 * np.pi)), np.sqrt(15 / (16 * np.pi))
SH_CONVOLUTION = np.array([1.0, 2.0 / 3.0, 0.25])  # A_l / pi


def sh_basis(d: np.ndarray) -> np.ndarray:
    """The 9 basis functions at unit directions d (..., 3) -> (..., 9)."""
    x, y, z = d[..., 0], d[..., 1], d[..., 2]
    return np.stack([np.full_like(x, _K0), _K1 * y, _K1 * z, _K1 * x, _K2 * x * y, _K2 * y * z,
                     _K20 * (3 * z * z - 1), _K2 * x * z, _K22 * (x * x - y * y)], axis=-1)


def _row_integrals(h: int) -> dict[str, np.ndarray]:
    """Integrals over each row band of functions of t = cos(theta), dt from the bottom edge to the top."""
    t = equirect.row_edges(h)
    s = np.sqrt(np.clip(1.0 - t * t, 0.0, None))
    F = {"1": t, "t": t * t / 2, "t2": t ** 3 / 3, "s": (t * s + np.arcsin(np.clip(t, -1, 1))) / 2,
         "s2": t - t ** 3 / 3, "ts": -(s ** 3) / 3}
    return {k: v[:-1] - v[1:] for k, v in F.items()}


def _column_integrals(w: int) -> dict[str, np.ndarray]:
    """Integrals over each column's azimuth interval."""
    p = equirect.azimuth_edges(w)
    lo, hi = p[1:], p[:-1]
    return {"1": hi - lo, "cos": np.sin(hi) - np.sin(lo), "sin": np.cos(lo) - np.cos(hi),
            "sin2": (np.cos(2 * lo) - np.cos(2 * hi)) / 2, "cos2": (np.sin(2 * hi) - np.sin(2 * lo)) / 2}


def sh_project(img: np.ndarray) -> np.ndarray:
    """(9, C) coefficients L_lm of the texel-constant image: exact integrals of each Y_lm over each texel."""
    img = np.asarray(img, dtype=np.float64)
    h, w = img.shape[:2]
    R, C = _row_integrals(h), _column_integrals(w)
    factors = [(_K0, "1", "1"), (_K1, "s", "sin"), (_K1, "t", "1"), (_K1, "s", "cos"), (_K2 / 2, "s2", "sin2"),
               (_K2, "ts", "sin"), (None, None, "1"), (_K2, "ts", "cos"), (_K22, "s2", "cos2")]
    out = []
    for k, (scale, row, col) in enumerate(factors):
        r = _K20 * (3 * R["t2"] - R["1"]) if scale is None else scale * R[row]
        out.append(np.einsum("r,rwc,w->c", r, img, C[col]))
    return np.array(out)


def irradiance_sh(img: np.ndarray) -> np.ndarray:
    """(9, C) float32 coefficients c_lm = (A_l / pi) L_lm: sum c_lm Y_lm(n) = E(n) / pi."""
    return (sh_project(img) * SH_CONVOLUTION[SH_BAND][:, None]).astype(np.float32)


def eval_sh(coeffs: np.ndarray, n: np.ndarray) -> np.ndarray:
    """sum_lm c_lm Y_lm(n) for unit normals n (..., 3) -> (..., C)."""
    return sh_basis(np.asarray(n, dtype=np.float64)) @ np.asarray(coeffs, dtype=np.float64)


def level_alphas() -> np.ndarray:
    return ALPHA_MIN * (ALPHA_MAX / ALPHA_MIN) ** (np.arange(LEVELS) / (LEVELS - 1))


def base_width(w: int) -> int:
    """The finest level's width: the largest power of two not above the source's, within BASE_WIDTH."""
    p = 1 << max(int(w).bit_length() - 1, 0)
    return int(min(max(p, BASE_WIDTH[0]), BASE_WIDTH[1]))


def lobe(img: np.ndarray, alpha: float) -> np.ndarray:
    """P(r, alpha) at every texel centre r of img (H, W, C), from img itself (module doc, (b))."""
    img = np.asarray(img, dtype=np.float64)
    h, w = img.shape[:2]
    t, _ = equirect.centres(h, w)
    st, ct = np.sin(t), np.cos(t)
    dw = equirect.solid_angles(h, w)
    cos_dp = np.cos(2.0 * np.pi * np.arange(w) / w)
    spectrum = np.fft.rfft(img, axis=1)  # (h, w/2+1, C)
    reach = min(2.0 * np.arctan(np.sqrt(_TAIL) * alpha), np.pi / 2) + np.pi / h  # plus a texel's half height
    out = np.empty_like(img)
    for i in range(h):
        rows = np.nonzero(np.abs(t - t[i]) <= reach)[0]
        cosg = st[i] * st[rows, None] * cos_dp[None, :] + ct[i] * ct[rows, None]
        ok = cosg > 0.0
        cg = np.where(ok, cosg, 0.0)
        tan2 = (1.0 - cg) / (1.0 + cg)
        k = np.where(ok, np.exp(-tan2 / (alpha * alpha)) * cg / ((1.0 + cg) / 2.0) ** 2, 0.0) * dw[rows, None]
        total = k.sum()
        kf = np.fft.rfft(k, axis=1).real  # k is even in the column offset: its transform is real
        row = np.einsum("sf,sfc->fc", kf, spectrum[rows])
        out[i] = np.fft.irfft(row, n=w, axis=0) / total
    return out


def specular_levels(img: np.ndarray) -> list[np.ndarray]:
    """The LEVELS prefiltered levels, float32, level k at (W0 / 2^k) x (W0 / 2^(k+1)) texels."""
    w0 = base_width(img.shape[1])
    levels = []
    for k, alpha in enumerate(level_alphas()):
        w = w0 >> k
        src = equirect.resample(img, w // 2, w)
        levels.append(np.maximum(lobe(src, float(alpha)), 0.0).astype(np.float32))
    return levels
