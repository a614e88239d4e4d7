"""The stability figures of docs/accuracy.md section 4, apart from any plotting.

Two layers:

* pure numpy figure functions of frame sequences (:func:`flicker_ratio`,
  :func:`glint_events`, :func:`burstiness`, :func:`transition_dip`, and the
  block-jackknife standard errors :func:`contrast_with_se`), testable on
  synthetic data with known answers;
* thin render helpers that make those frame sequences from the probe scene
  through a :class:`glintview.session.Session` (:func:`flicker_frames`,
  :func:`light_sweep_frames`, :func:`transition_curve`).

Definitions (docs/accuracy.md section 4):

* **Temporal flicker ratio.** ``probe.uv_offset`` grows by
  ``s = d * extent / W`` per frame (``d = 1/8``); successive footprints share
  all but ``delta = 1 - (1 - d)(1 - d cos tilt)`` of their area, and under the
  exact model ``E[(X_t - X_t+1)^2] = 2 delta Var(X)``. The ratio is the
  measured mean squared frame difference over ``2 delta var(X)``, var being
  the method's own pixel variance over the same frames.
* **Light-sweep burstiness.** 48 steps of 0.5 degrees in light elevation; a
  pixel has an event at a step when ``|X_t+1 - X_t| > 0.1 (X_t + X_t+1) / 2``
  (and not both zero). Burstiness = most events at one step over the mean
  events per step; the mean is reported beside it.
* **Level-transition smearing.** The contrast ratio against the continuous
  level of detail ``log2(footprint)``, the extent swept finely over two
  octaves; the deepest dip is its minimum.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Mapping, Sequence

import numpy as np

from glintview import ruler

D_STEP = 1.0 / 8.0  # flicker: footprint shift per frame, in pixels along u
FLICKER_FRAMES = 9  # 8 frame differences
SWEEP_STEPS = 48  # light-sweep burstiness: steps ...
SWEEP_STEP_DEG = 0.5  # ... of this many degrees of light elevation
EVENT_THRESHOLD = 0.1  # an event: a change beyond 10% of the mean of the two values
BLOCK = ruler.BLOCK  # pixels per side of a jackknife block


# --------------------------------------------------------------------- numpy figures
def overlap_delta(d: float, tilt_deg: float) -> float:
    """Fraction of a footprint's area that is not shared with the next frame's."""
    return 1.0 - (1.0 - d) * (1.0 - d * math.cos(math.radians(tilt_deg)))


def uv_step(extent: float, width: int, d: float = D_STEP) -> float:
    """The uv offset per frame that moves every footprint by ``d`` pixels in u."""
    return d * extent / width


def _block_sums(a: np.ndarray, block: int) -> np.ndarray:
    """Sums of ``a`` (..., H, W) over the last two axes in ``block`` squares: (..., bh * bw).

    Pixels beyond the last whole block are dropped; images smaller than one
    block are one block.
    """
    h, w = a.shape[-2:]
    if h < block or w < block:
        return a.reshape(*a.shape[:-2], -1).sum(axis=-1, keepdims=True)
    bh, bw = h // block, w // block
    a = a[..., : bh * block, : bw * block]
    a = a.reshape(*a.shape[:-2], bh, block, bw, block).sum(axis=(-3, -1))
    return a.reshape(*a.shape[:-2], bh * bw)


def _jackknife(sums: Sequence[np.ndarray], stat) -> float:
    """Delete-one-block jackknife standard error of ``stat(*totals)``.

    ``sums`` are per-block sums (each shape (B,)) of the moments ``stat``
    needs; the blocks are large against the correlation length of the image
    (a footprint spans one to a few cells), so their sums are close to
    independent.
    """
    totals = [s.sum() for s in sums]
    b = len(sums[0])
    if b < 2:
        return math.nan
    loo = np.array([stat(*[t - s[i] for t, s in zip(totals, sums)]) for i in range(b)], dtype=np.float64)
    loo = loo[np.isfinite(loo)]
    if len(loo) < 2:
        return math.nan
    return float(math.sqrt((b - 1) / b * np.sum((loo - loo.mean()) ** 2)))


@dataclass(frozen=True)
class ContrastEstimate:
    contrast: float  # std(X) / sigma_exact
    se: float  # block jackknife standard error
    std: float
    pixels: int


def contrast_with_se(images, sigma_exact: float, block: int = BLOCK) -> ContrastEstimate:
    """The contrast ratio of independent images (each (H, W)) and its block-jackknife standard error."""
    images = [np.asarray(i, dtype=np.float64) for i in images]
    x = np.stack(images) if len({i.shape for i in images}) == 1 else None
    parts = [x] if x is not None else [i[None] for i in images]
    n = np.concatenate([_block_sums(np.isfinite(p).astype(np.float64), block).ravel() for p in parts])
    clean = [np.where(np.isfinite(p), p, 0.0) for p in parts]
    s1 = np.concatenate([_block_sums(p, block).ravel() for p in clean])
    s2 = np.concatenate([_block_sums(p * p, block).ravel() for p in clean])

    def std(n_, s1_, s2_):
        if n_ <= 0:
            return math.nan
        m = s1_ / n_
        return math.sqrt(max(s2_ / n_ - m * m, 0.0))

    s = std(n.sum(), s1.sum(), s2.sum())
    se = _jackknife([n, s1, s2], std)
    ok = math.isfinite(sigma_exact) and sigma_exact > 0
    return ContrastEstimate(contrast=s / sigma_exact if ok else math.nan, se=se / sigma_exact if ok else math.nan,
                            std=s, pixels=int(n.sum()))


@dataclass(frozen=True)
class Flicker:
    ratio: float  # mean squared frame difference / (2 delta var(X)); exact model 1
    se: float  # block jackknife standard error of the ratio
    mean_square_difference: float
    variance: float  # the method's own pixel variance over the same frames
    delta: float
    frames: int
    pixels: int

    def as_dict(self) -> dict:
        return asdict(self)


def flicker_ratio(frames, delta: float, block: int = BLOCK) -> Flicker:
    """docs/accuracy.md's temporal flicker ratio of frames (F, H, W) whose footprints move by ``delta`` per frame.

    A method that shows no variance (the smooth BRDF) has no flicker ratio
    (NaN): it neither flickers nor shows glints, which the contrast ratio
    already reports.
    """
    x = np.asarray(frames, dtype=np.float64)
    if x.ndim != 3 or x.shape[0] < 2:
        raise ValueError("flicker_ratio needs frames shaped (F >= 2, H, W)")
    if not 0.0 < delta <= 1.0:
        raise ValueError(f"delta must be in (0, 1], got {delta}")
    x = np.where(np.isfinite(x), x, np.nanmean(x[np.isfinite(x)]) if np.isfinite(x).any() else 0.0)
    d2 = np.diff(x, axis=0) ** 2  # (F-1, H, W)
    # per spatial block, summed over time: the frames share their texture, so
    # blocks must be spatial and span every frame
    sd = _block_sums(d2, block).sum(axis=0)
    nd = _block_sums(np.ones_like(d2), block).sum(axis=0)
    n = _block_sums(np.ones_like(x), block).sum(axis=0)
    s1 = _block_sums(x, block).sum(axis=0)
    s2 = _block_sums(x * x, block).sum(axis=0)

    def ratio(nd_, sd_, n_, s1_, s2_):
        m = s1_ / n_
        var = s2_ / n_ - m * m
        return (sd_ / nd_) / (2.0 * delta * var) if var > 1e-300 else math.nan

    msd = float(sd.sum() / nd.sum())
    m = s1.sum() / n.sum()
    var = float(max(s2.sum() / n.sum() - m * m, 0.0))
    r = ratio(nd.sum(), sd.sum(), n.sum(), s1.sum(), s2.sum())
    se = _jackknife([nd, sd, n, s1, s2], ratio) if math.isfinite(r) else math.nan
    return Flicker(ratio=float(r), se=se, mean_square_difference=msd, variance=var, delta=delta,
                   frames=int(x.shape[0]), pixels=int(x[0].size))


def glint_events(frames, threshold: float = EVENT_THRESHOLD) -> np.ndarray:
    """Events per step of a sequence (F, H, W): pixels whose value changes by more than ``threshold``
    of the mean of its two values (a glint appearing or vanishing), never counting a pixel that stays 0."""
    x = np.asarray(frames, dtype=np.float64)
    if x.ndim != 3 or x.shape[0] < 2:
        raise ValueError("glint_events needs frames shaped (F >= 2, H, W)")
    a, b = x[:-1], x[1:]
    change = np.abs(b - a)
    event = (change > threshold * 0.5 * (a + b)) & ~((a == 0.0) & (b == 0.0)) & np.isfinite(change)
    return event.reshape(event.shape[0], -1).sum(axis=1)


@dataclass(frozen=True)
class Burstiness:
    burstiness: float  # max events at one step / mean events per step; NaN without events
    mean_events: float  # per step
    max_events: int
    steps: int
    pixels: int
    events: list = field(default_factory=list)  # per step

    @property
    def mean_event_fraction(self) -> float:
        """Mean events per step as a fraction of the pixels."""
        return self.mean_events / self.pixels if self.pixels else math.nan

    def as_dict(self) -> dict:
        d = asdict(self)
        d["mean_event_fraction"] = self.mean_event_fraction
        return d


def burstiness(frames, threshold: float = EVENT_THRESHOLD) -> Burstiness:
    """docs/accuracy.md's light-sweep burstiness of a sequence (F, H, W) rendered along the sweep."""
    ev = glint_events(frames, threshold)
    mean = float(ev.mean())
    x = np.asarray(frames)
    return Burstiness(burstiness=float(ev.max() / mean) if mean > 0 else math.nan, mean_events=mean,
                      max_events=int(ev.max()), steps=int(len(ev)), pixels=int(x[0].size),
                      events=[int(e) for e in ev])


@dataclass(frozen=True)
class Dip:
    deepest: float  # smallest contrast ratio on the curve (the deepest dip)
    at_lod: float  # where
    highest: float  # largest contrast ratio (above 1: noisier than the exact model)
    at_lod_highest: float
    se: float  # standard error of the contrast at the deepest point (NaN if unknown)

    @property
    def depth(self) -> float:
        """1 - the deepest contrast ratio: how much contrast the worst transition loses."""
        return 1.0 - self.deepest

    def as_dict(self) -> dict:
        d = asdict(self)
        d["depth"] = self.depth
        return d


def transition_dip(lods: Sequence[float], contrasts: Sequence[float], ses: Sequence[float] | None = None) -> Dip:
    """The deepest dip (and the highest peak) of a contrast-against-level curve."""
    c = np.asarray(contrasts, dtype=np.float64)
    lods = np.asarray(lods, dtype=np.float64)
    if c.size == 0 or not np.isfinite(c).any():
        return Dip(math.nan, math.nan, math.nan, math.nan, math.nan)
    i = int(np.nanargmin(c))
    j = int(np.nanargmax(c))
    se = float(ses[i]) if ses is not None else math.nan
    return Dip(deepest=float(c[i]), at_lod=float(lods[i]), highest=float(c[j]), at_lod_highest=float(lods[j]), se=se)


def tail_defects(images, expected: float, log10_p: float = -15.0) -> int:
    """Pixels whose value the exact law all but rules out.

    K = X N P_g is the pixel's count of reflecting microdetails; its upper
    tail under the exact law is bounded by the Poisson Chernoff bound
    ``P(K' >= k) <= exp(k - lam - k ln(k / lam))``, lam = N P_g, which also
    bounds a binomial, a coverage-weighted sum of cell counts and a blend of
    two levels' counts (up to a factor 2, nothing at 1e-15). A pixel flagged
    here is a defect, not bad luck: over a million pixels a correct method
    flags one with probability about 1e-9.

    Only meaningful with a fixed density (a randomised density has heavier tails).
    """
    if not expected > 0:
        return 0
    x = np.concatenate([np.asarray(i, dtype=np.float64).ravel() for i in images])
    k = x[np.isfinite(x)] * expected
    k = k[k > expected]
    if k.size == 0:
        return 0
    log_bound = k - expected - k * np.log(k / expected)
    return int(np.sum(log_bound < log10_p * math.log(10.0)))


# --------------------------------------------------------------------- exact-model simulation
def simulate_exact_frames(rate: float, shape=(64, 64), frames: int = FLICKER_FRAMES, d: float = D_STEP,
                          tilt_deg: float = 0.0, rng=None) -> np.ndarray:
    """Frames of the exact model as the footprint moves: reflecting microdetails are a Poisson
    process of ``rate`` per pixel area, fixed in texture space; each frame counts those in every
    pixel's footprint after a shift of ``d`` pixels in u and ``d cos(tilt)`` in v per frame, and
    normalises by the expected count (X = K / (N P_g))."""
    rng = rng or np.random.default_rng()
    h, w = shape
    dv = d * math.cos(math.radians(tilt_deg))
    span_u, span_v = w + d * frames + 2, h + dv * frames + 2
    n = rng.poisson(rate * span_u * span_v)
    u = rng.uniform(-1.0, span_u - 1.0, n)
    v = rng.uniform(-1.0, span_v - 1.0, n)
    out = np.empty((frames, h, w))
    for t in range(frames):
        hist, _, _ = np.histogram2d(v - t * dv, u - t * d, bins=(h, w), range=((0, h), (0, w)))
        out[t] = hist / rate
    return out


# --------------------------------------------------------------------- render helpers
def continuous_lod(values: Mapping[str, object], width: int) -> float:
    """log2 of the footprint's short side in uv (the level of detail the grid methods use at tilt 0
    and isotropic roughness), plus the method's level bias if it has one."""
    bias = float(values.get("material.zk16.level_bias", 0.0)) if values["material.method"] == "zk16" else 0.0
    return math.log2(values["probe.extent"] / width) + bias


def _ndf(session, scene, size: int) -> np.ndarray:
    from glintview.probe import ndf_ratio

    return ndf_ratio(session, scene, size)


def flicker_frames(session, scene, size: int, frames: int = FLICKER_FRAMES, d: float = D_STEP) -> np.ndarray:
    """ndf-ratio frames (F, H, W) of ``scene`` with the uv offset stepped by ``d * extent / W``."""
    v = scene.values
    s = uv_step(v["probe.extent"], size, d)
    o = v["probe.uv_offset"]
    return np.stack([_ndf(session, scene.with_values({"probe.uv_offset": o + t * s}), size) for t in range(frames)])


def measure_flicker(session, scene, size: int, frames: int = FLICKER_FRAMES, d: float = D_STEP,
                    repeats: int = 1) -> Flicker:
    """The flicker ratio of ``scene``; ``repeats`` independent texture regions are pooled side by side."""
    from glintview.probe import repeat_shift

    o = scene.values["probe.uv_offset"]
    seqs = [flicker_frames(session, scene.with_values({"probe.uv_offset": o + repeat_shift(scene.values) * r}), size, frames, d)
            for r in range(repeats)]
    return flicker_ratio(np.concatenate(seqs, axis=2), overlap_delta(d, scene.values["probe.tilt"]))


def light_sweep_frames(session, scene, size: int, start: float | None = None, steps: int = SWEEP_STEPS,
                       step_deg: float = SWEEP_STEP_DEG) -> np.ndarray:
    """ndf-ratio frames (steps + 1, H, W) with the light raised by ``step_deg`` per step from ``start``
    (default: 12 degrees below the scene's elevation, so the sweep is centred on it)."""
    e0 = scene.values["light.elevation"] - steps * step_deg / 2.0 if start is None else start
    if e0 + steps * step_deg > 90.0:
        e0 = 90.0 - steps * step_deg
    return np.stack([_ndf(session, scene.with_values({"light.elevation": e0 + t * step_deg}), size)
                     for t in range(steps + 1)])


def measure_burstiness(session, scene, size: int, start: float | None = None, steps: int = SWEEP_STEPS,
                       step_deg: float = SWEEP_STEP_DEG) -> Burstiness:
    return burstiness(light_sweep_frames(session, scene, size, start, steps, step_deg))


@dataclass(frozen=True)
class TransitionPoint:
    lod: float
    extent: float
    expected: float  # N P_g
    contrast: float
    contrast_se: float
    bias: float
    bias_se: float

    def as_dict(self) -> dict:
        return asdict(self)


def transition_extents(extent: float, octaves: float = 2.0, per_octave: int = 16) -> list[float]:
    """Extents over ``octaves`` octaves centred on ``extent``, ``per_octave`` points per octave."""
    n = int(round(octaves * per_octave))
    return [extent * 2.0 ** (k / per_octave - octaves / 2.0) for k in range(n + 1)]


def transition_curve(session, base, size: int, extents: Sequence[float], target_se: float = 0.004,
                     most: int = 64, hold_count: bool = True) -> list[TransitionPoint]:
    """Contrast ratio against continuous level of detail as the extent moves through ``extents``.

    ``hold_count``: the density is scaled by (extent_base / extent)^2, so that
    the expected count N P_g stays that of ``base`` and the curve shows the
    level transitions alone, not the change of the count.
    """
    from glintview.probe import repeat_shift, repeats_for

    v0 = base.values
    out = []
    for e in extents:
        changes = {"probe.extent": e}
        if hold_count:
            changes["material.density"] = v0["material.density"] * (v0["probe.extent"] / e) ** 2
        scene = base.with_values(changes)
        m = ruler.model(scene.values, size)
        reps = repeats_for(m, size, target_se, most)
        o = scene.values["probe.uv_offset"]
        images = [_ndf(session, scene.with_values({"probe.uv_offset": o + repeat_shift(scene.values) * r}), size) for r in range(reps)]
        f = ruler.measure(images, m)
        c = contrast_with_se(images, m.sigma)
        out.append(TransitionPoint(lod=continuous_lod(scene.values, size), extent=e, expected=m.expected,
                                   contrast=c.contrast, contrast_se=c.se, bias=f.bias, bias_se=f.bias_se))
    return out
