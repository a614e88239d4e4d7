"""The split-sum's second factor: the directional albedo of the shading pass's BRDF, as F0 scale and bias.

The shading pass assembles ``f = F G2 D / (4 (n.l) (n.v))`` (shaders/shade.frag)
with Schlick's F = F0 + (1 - F0) (1 - v.h)^5, Beckmann's D and the
height-correlated Smith G2 = 1 / (1 + Lambda(v) + Lambda(l)) with Walter et
al. 2007's rational Lambda (shaders/lib/beckmann.glsl; matched here term by
term), and no specular where n.l <= 0. Its integral against n.l splits as

    integral f (n.l) dl = F0 A + B,  A = integral (1 - c) G2 D / (4 n.v) dl,  B = integral c G2 D / (4 n.v) dl,

c = (1 - v.h)^5 (Karis 2013). With h drawn from D(h) (n.h) (tan^2 t_h = -alpha^2 log(1 - xi),
azimuth uniform) and l = reflect(-v, h), whose density is D (n.h) / (4 v.h), the
integrand over that density is G2 (v.h) / ((n.v) (n.h)) times (1 - c) or c. The
table integrates it by a product rule: Gauss-Legendre in xi (QUAD_XI nodes)
times midpoints in the azimuth over [0, pi] (QUAD_PHI; v lies in the xz plane
and the isotropic BRDF is symmetric in y).

Table: ``(N_ALPHA, N_MU, 2)`` float32 (A, B); column i at n.v = (i + 0.5) / N_MU
(the texture's own texel centres: look up at x = n.v), row j at
alpha_j = ALPHA_MIN (ALPHA_MAX / ALPHA_MIN)^(j / (N_ALPHA - 1)) (look up at
y = (0.5 + s (N_ALPHA - 1)) / N_ALPHA, s = log(alpha / ALPHA_MIN) / log(ALPHA_MAX / ALPHA_MIN)).
"""

from __future__ import annotations

import numpy as np

from glintview.environment.prefilter import ALPHA_MAX, ALPHA_MIN

N_MU, N_ALPHA = 64, 32
QUAD_XI, QUAD_PHI = 128, 48


def beckmann_lambda(cos_t: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    """shaders/lib/beckmann.glsl's beckmann_lambda for an isotropic alpha: a = |cos| / (alpha sin)."""
    sin2 = np.maximum(1.0 - cos_t * cos_t, 0.0)
    small = sin2 <= 1e-12
    a = np.abs(cos_t) / (alpha * np.sqrt(np.where(small, 1.0, sin2)))
    lam = (1.0 - 1.259 * a + 0.396 * a * a) / (3.535 * a + 2.181 * a * a)
    return np.where(small | (a >= 1.6), 0.0, lam)


def split_sum(mu: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    """(A, B) at each (n.v, alpha) pair (broadcast), shape (..., 2), by the quadrature of the module doc."""
    mu, alpha = np.broadcast_arrays(np.asarray(mu, np.float64), np.asarray(alpha, np.float64))
    shape = mu.shape
    mu, alpha = mu.reshape(-1, 1, 1), alpha.reshape(-1, 1, 1)
    nodes, weights = np.polynomial.legendre.leggauss(QUAD_XI)
    xi, wxi = (nodes + 1.0) / 2.0, weights / 2.0
    phi = np.pi * (np.arange(QUAD_PHI) + 0.5) / QUAD_PHI
    out = np.empty((mu.shape[0], 2))
    for lo in range(0, mu.shape[0], 64):  # chunks keep the temporaries small
        m, a = mu[lo:lo + 64], alpha[lo:lo + 64]
        tan2 = -(a * a) * np.log1p(-xi)[None, :, None]
        ch = 1.0 / np.sqrt(1.0 + tan2)
        sh = np.sqrt(tan2) * ch
        hx, hy, hz = sh * np.cos(phi)[None, None, :], sh * np.sin(phi)[None, None, :], ch
        vx, vz = np.sqrt(1.0 - m * m), m
        vh = vx * hx + vz * hz
        lz = 2.0 * vh * hz - vz
        lx, ly = 2.0 * vh * hx - vx, 2.0 * vh * hy
        ok = (lz > 0.0) & (vh > 0.0)
        g2 = 1.0 / (1.0 + beckmann_lambda(vz, a) + beckmann_lambda(np.where(ok, lz, 1.0), a))
        del lx, ly  # l's azimuth does not enter the isotropic Lambda
        f = np.where(ok, g2 * vh / (m * hz), 0.0)
        c = (1.0 - np.clip(vh, 0.0, 1.0)) ** 5
        wq = wxi[None, :, None] / QUAD_PHI
        out[lo:lo + 64, 0] = ((1.0 - c) * f * wq).sum(axis=(1, 2))
        out[lo:lo + 64, 1] = (c * f * wq).sum(axis=(1, 2))
    return out.reshape(shape + (2,))


def table_axes() -> tuple[np.ndarray, np.ndarray]:
    mu = (np.arange(N_MU) + 0.5) / N_MU
    alpha = ALPHA_MIN * (ALPHA_MAX / ALPHA_MIN) ** (np.arange(N_ALPHA) / (N_ALPHA - 1))
    return mu, alpha


def table() -> np.ndarray:
    """The (N_ALPHA, N_MU, 2) float32 table (texel (x, y) = table[y, x])."""
    mu, alpha = table_axes()
    return split_sum(mu[None, :], alpha[:, None]).astype(np.float32)
