"""Chermain et al. 2020's dictionary of multiscale 1D slope distributions (paper section 5.1, its Fig. 5).

The algorithm of the authors' generator (``real_time_glint_dictgenerator``,
``imgtool dictgenerator``), written anew:

- each of the ``n`` marginal distributions (``n / 3`` per colour channel)
  draws ``2^(nlevels - 1)`` lobe means from a normal law of standard
  deviation ``sigma_dict = alpha_dict / sqrt(2)`` (the Beckmann marginal's);
- level ``l`` (0 .. nlevels - 1) of a distribution is the mixture of its
  first ``2^l`` means, each lobe with its mirror image (``-mean``), every lobe
  a normal of standard deviation ``std_dev_lobe``: ``2^(l+1)`` lobes,
  symmetric, nested (level ``l + 1`` keeps the lobes of level ``l``), and
  converging to the Beckmann marginal as ``l`` grows;
- it is tabulated at ``distreso`` slopes ``|s| = k (4 sigma_dict) / distreso``,
  k = 0 .. distreso - 1, and normalised so that its linear interpolation
  integrates to 1 over ``[-4 sigma_dict, 4 sigma_dict]``.

Differences from the published generator, none of which changes the law:
the means come from numpy's generator (the published one uses
``std::default_random_engine``: other numbers, same distribution); the
normalising integral is the exact integral of the interpolant (published: a
Riemann sum with step ``delta`` = 0.001, within 0.1% of it); the texture holds
float32 (the published EXR files are loaded as half floats).

The texture: row ``level * (n / 3) + i`` holds distribution ``i`` of level
``level`` in its three components (distribution ``3 i + c`` in channel c);
``distreso`` texels wide. The published dictionary file,
``dict_16_192_64_0p5_0p02``, is nlevels 16, n 192, distreso 64, alpha 0.5,
lobe 0.02: the defaults here.
"""

from __future__ import annotations

import math

import numpy as np

VERSION = 1


def lobe_means(nlevels: int, n: int, alpha_dict: float, seed: int) -> np.ndarray:
    """The lobe means, (n / 3, 3, 2^(nlevels - 1)): distribution i's channel c is distribution 3 i + c."""
    rng = np.random.default_rng(seed)
    sigma = alpha_dict / math.sqrt(2.0)
    return rng.normal(0.0, sigma, size=(n // 3, 3, 2 ** (nlevels - 1)))


def slopes(distreso: int, alpha_dict: float) -> np.ndarray:
    """The tabulated |slope| of each texel: k (4 sigma_dict) / distreso."""
    return np.arange(distreso) * (4.0 * alpha_dict / math.sqrt(2.0) / distreso)


def interpolant_integral(values: np.ndarray, distreso: int, alpha_dict: float) -> np.ndarray:
    """Integral over [-4 sigma, 4 sigma] of the linear interpolation of a table along its last axis.

    Texel k sits at k h (h = 4 sigma / distreso); beyond the last texel the
    interpolation holds its value (clamp to edge) up to 4 sigma.
    """
    h = 4.0 * alpha_dict / math.sqrt(2.0) / distreso
    half = h * (values.sum(axis=-1) - 0.5 * values[..., 0] + 0.5 * values[..., -1])
    return 2.0 * half


def generate(nlevels: int = 16, n: int = 192, distreso: int = 64, alpha_dict: float = 0.5,
             std_dev_lobe: float = 0.02, seed: int = 2020) -> np.ndarray:
    """The dictionary texture, (nlevels * n / 3, distreso, 3) float32 (see the module's doc)."""
    if n % 3 or n < 3:
        raise ValueError(f"dictionary: n={n} must be a positive multiple of 3 (three distributions per texel)")
    if not 1 <= nlevels <= 20 or distreso < 2 or alpha_dict <= 0 or std_dev_lobe <= 0:
        raise ValueError("dictionary: nlevels 1..20, distreso >= 2, alpha_dict > 0 and std_dev_lobe > 0")
    per = n // 3
    means = np.abs(lobe_means(nlevels, n, alpha_dict, seed))  # a lobe and its mirror: only |mean| matters
    h = 4.0 * alpha_dict / math.sqrt(2.0) / distreso
    norm = 1.0 / (std_dev_lobe * math.sqrt(2.0 * math.pi))
    # Each lobe pair is summed into the texels within 9 lobe widths of it
    # (beyond, a normal density is below 3e-18 of its peak), so the cost is
    # per lobe, not per lobe and texel: the same sums as the published
    # generator's, seconds instead of minutes.
    w = int(math.ceil(9.0 * std_dev_lobe / h)) + 1
    offsets = np.arange(-w, w + 1)
    count = means.shape[-1]
    block = np.zeros(count, dtype=np.int64)  # level of first use: mean j enters at level ceil(log2(j + 1))
    block[1:] = np.ceil(np.log2(np.arange(2, count + 1))).astype(np.int64)
    out = np.empty((nlevels, per, distreso, 3), dtype=np.float64)
    for i in range(per):
        for c in range(3):
            a = means[i, c]
            k = np.rint(a / h).astype(np.int64)[:, None] + offsets  # (M, 2w + 1)
            ok = (k >= 0) & (k < distreso)
            sk = k * h
            val = np.exp(-0.5 * ((sk - a[:, None]) / std_dev_lobe) ** 2) + \
                np.exp(-0.5 * ((sk + a[:, None]) / std_dev_lobe) ** 2)
            bins = (block[:, None] * distreso + k)[ok]
            sums = np.bincount(bins, weights=val[ok], minlength=nlevels * distreso).reshape(nlevels, distreso)
            dens = np.cumsum(sums, axis=0) * norm / (2.0 * 2.0 ** np.arange(nlevels))[:, None]
            dens /= interpolant_integral(dens, distreso, alpha_dict)[:, None]
            out[:, i, :, c] = dens
    return out.reshape(nlevels * per, distreso, 3).astype(np.float32)
