"""The ruler: the exact statistics of docs/accuracy.md, in numpy, apart from any renderer.

For a probe configuration the exact biscale model says that every pixel's
normalised value X = D~ / D_g follows K / (N P_g) with K ~ Binomial(N, P_g),
N = N_mu A. This module computes that law's figures and measures an image
against them; :mod:`glintview.probe` renders the images.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Mapping

import numpy as np

from glintview.params import light_direction


@dataclass(frozen=True)
class Model:
    """The exact law of one probe configuration (docs/accuracy.md section 1-2)."""

    area: float  # footprint area A in uv units^2
    anisotropy: float  # 1 / cos(tilt)
    N: float  # microdetails in the footprint, N_mu A
    P_g: float  # reflecting probability of one microdetail
    half_vector: tuple[float, float, float]

    @property
    def expected(self) -> float:
        return self.N * self.P_g

    @property
    def sigma(self) -> float:
        """Standard deviation of X: sqrt((1 - P_g) / (N P_g))."""
        return math.sqrt((1.0 - self.P_g) / (self.N * self.P_g)) if self.expected > 0 else math.inf

    @property
    def p_zero(self) -> float:
        """P(X = 0) = (1 - P_g)^N, as exp(N log1p(-P_g)) so tiny P_g loses nothing."""
        return math.exp(self.N * math.log1p(-self.P_g))


def p22(slope, alpha) -> float:
    sx, sy = slope
    ax, ay = alpha
    return math.exp(-((sx / ax) ** 2 + (sy / ay) ** 2)) / (math.pi * ax * ay)


def reflect_probability(h, alpha_g, alpha_l) -> float:
    """P_g(h) = P22(s_h; alpha_g) / P22(0; alpha_l)."""
    slope = (-h[0] / h[2], -h[1] / h[2])
    return p22(slope, alpha_g) / p22((0.0, 0.0), alpha_l)


def model(values: Mapping[str, object], width: int) -> Model:
    """The exact model of the probe scene ``values`` rendered ``width`` pixels wide."""
    extent, tilt = values["probe.extent"], math.radians(values["probe.tilt"])
    area = (extent / width) ** 2 / math.cos(tilt)
    wo = np.array([0.0, math.sin(tilt), math.cos(tilt)])
    wi = np.array(light_direction(values["light.elevation"], values["light.azimuth"]))
    h = wo + wi
    h /= np.linalg.norm(h)
    p = reflect_probability(h, values["material.roughness"], values["material.micro_roughness"])
    return Model(area=area, anisotropy=1.0 / math.cos(tilt), N=values["material.density"] * area, P_g=p,
                 half_vector=tuple(float(x) for x in h))


@dataclass(frozen=True)
class Figures:
    """docs/accuracy.md section 3 for one image, with the sampling error of its mean."""

    pixels: int
    mean: float
    bias: float  # mean(X) - 1
    bias_se: float  # standard error of the mean, by batch means over blocks
    contrast: float  # std(X) / sigma_exact
    zero_fraction: float
    zero_fraction_error: float  # frac(X == 0) - (1 - P_g)^N
    finite: bool
    # docs/accuracy.md section 4: the correlation of X between pixels one
    # step apart (u, v, diagonal); 0 under the exact model, whose disjoint
    # footprints count disjoint microdetails. correlation_se: its sampling
    # error under independence, 1 / sqrt(pairs) (the diagonal's; the others
    # have slightly more pairs)
    correlation_u: float = math.nan
    correlation_v: float = math.nan
    correlation_diagonal: float = math.nan
    correlation_se: float = math.nan

    @property
    def contrast_error(self) -> float:
        return abs(math.log(self.contrast)) if self.contrast > 0 else math.inf

    @property
    def correlation_max(self) -> float:
        """The largest |correlation| of the three lags."""
        return max(abs(self.correlation_u), abs(self.correlation_v), abs(self.correlation_diagonal))

    @property
    def accuracy_error(self) -> float:
        """The summary: |bias| + contrast error."""
        return abs(self.bias) + self.contrast_error

    def as_dict(self) -> dict:
        d = asdict(self)
        d["contrast_error"] = self.contrast_error
        return d


BLOCK = 16  # pixels per side of a batch-means block
CORRELATION_ALLOWANCE = 3.0  # variance inflation of a mean over neighbouring pixels (see probe.repeats_for)


def block_standard_error(x: np.ndarray, block: int = BLOCK) -> float:
    """Standard error of the mean of a correlated image by batch means.

    Neighbouring pixels share texture cells, so the pixels are not
    independent; the means of blocks much larger than the correlation length
    (a few pixels: a footprint spans 1 to 3 cells) are close to independent,
    and SE = std(block means) / sqrt(number of blocks). Images too small for
    8 blocks fall back to the iid formula.
    """
    h, w = x.shape[:2]
    bh, bw = h // block, w // block
    if bh * bw < 8:
        return float(np.std(x) / math.sqrt(x.size))
    means = x[: bh * block, : bw * block].reshape(bh, block, bw, block).mean(axis=(1, 3))
    return float(np.std(means, ddof=1) / math.sqrt(means.size))


def neighbour_correlation(images) -> tuple[float, float, float, float]:
    """Lag-1 correlations of X in u (along a row), v (down a column) and diagonally, pooled over images.

    Each is sum((x_i - mean)(x_j - mean)) / sum((x - mean)^2) over the pairs
    (i, j) one step apart, the mean and variance being the whole set's.
    Under independence its standard error is 1 / sqrt(pairs) whatever the law
    of X (the products of independent centred values have variance
    sigma^4), which is returned with them (taken over the diagonal pairs,
    the fewest).
    """
    xs = [np.asarray(i, dtype=np.float64) for i in images]
    xs = [np.where(np.isfinite(x), x, np.nan) for x in xs]
    mean = float(np.nanmean(np.concatenate([x.ravel() for x in xs])))
    cs = [np.nan_to_num(x - mean) for x in xs]
    var = sum(float(np.sum(c * c)) / c.size for c in cs) / len(cs)
    if var <= 0.0:
        return math.nan, math.nan, math.nan, math.nan

    def lag(du: int, dv: int) -> float:
        """Mean product of pixels dv rows and du columns apart, over the whole set's variance."""
        return sum(float(np.mean(c[dv:, du:] * c[:c.shape[0] - dv, :c.shape[1] - du])) for c in cs) / len(cs) / var

    cu, cv, cd = lag(1, 0), lag(0, 1), lag(1, 1)
    pairs = sum((c.shape[0] - 1) * (c.shape[1] - 1) for c in cs)
    return cu, cv, cd, 1.0 / math.sqrt(max(pairs, 1))


def measure(images, m: Model) -> Figures:
    """Figures of one or more independent ndf-ratio images (each (H, W)) of one configuration."""
    images = [np.asarray(i, dtype=np.float64) for i in images]
    x = np.concatenate([i.ravel() for i in images])
    finite = bool(np.all(np.isfinite(x)))
    xs = x[np.isfinite(x)]
    mean = float(xs.mean())
    ses = [block_standard_error(np.where(np.isfinite(i), i, mean)) for i in images]
    se = math.sqrt(sum(s * s for s in ses)) / len(ses)
    # a sparse image can show no glint at all and so no spread of its own:
    # never claim less error than independent pixels of the exact law would have
    if math.isfinite(m.sigma):
        se = max(se, m.sigma / math.sqrt(x.size))
    std = float(xs.std())
    zero = float(np.mean(xs == 0.0))
    cu, cv, cd, cse = neighbour_correlation(images) if images[0].ndim == 2 else (math.nan,) * 4
    return Figures(
        pixels=int(x.size), mean=mean, bias=mean - 1.0, bias_se=se,
        contrast=std / m.sigma if math.isfinite(m.sigma) and m.sigma > 0 else math.nan,
        zero_fraction=zero, zero_fraction_error=zero - m.p_zero, finite=finite,
        correlation_u=cu, correlation_v=cv, correlation_diagonal=cd, correlation_se=cse,
    )
