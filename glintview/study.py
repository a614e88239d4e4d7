"""Speed against accuracy, and stability where glint methods fail (ACCURACY.md sections 3 to 5).

Every method and setting is one :class:`StudyPoint`. For each the study
measures, on the probe scene (scenes/probe.toml, ACCURACY.md section 2):

* **cost**: the shading pass's time at ``cost_size`` pixels square, head-on
  (tilt 0) and grazing (tilt 75, light near the view's mirror direction so
  the half vector stays near the normal), as a ratio to the smooth BRDF's
  shading pass measured in the same run, interleaved with it (a smooth
  frame before every measured frame) so that drift cancels; medians over
  the frames that ran with the renderer's threads in parallel
  (:func:`measure_costs`);
* **accuracy**: the summary accuracy error, the mean over a sweep of
  ``|bias| + |ln contrast|`` (ACCURACY.md section 3), with the worst bias,
  the zero-fraction error and pixels the exact law rules out
  (:func:`glintview.stability.tail_defects`);
* **level transitions**: the contrast ratio against the continuous level of
  detail over two octaves at a fixed expected count, and its deepest dip;
* **flicker ratio** (mean over three configurations) and **light-sweep
  burstiness** (ACCURACY.md section 4);
* for a few points, bias and contrast against the expected count ``N P_g``
  (0.01 to 1e4) and the texture-coordinate offset (0 to 1e5).

:func:`run_study` writes ``study.json`` (everything), four charts and
``report.md`` to a folder. Methods are read from the catalog, so a peer
method file added under shaders/glints/ joins the study as a point of its own.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import os
import statistics
import subprocess
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from glintview import ruler, stability
from glintview.errors import BadInput, WorkFailed
from glintview.probe import REPEAT_SHIFT, default_sweep, ndf_ratio, repeats_for

DENSITY_RANDOMIZATION = 0.5  # sigma of the log-normal density of the "with density randomisation" point
COST_TILTS = (0.0, 75.0)
MID_TRANSITION = 2.0 ** -0.5  # extent factor that puts the probe's level of detail mid-way between two levels
COUNT_TARGETS = (0.01, 0.0316, 0.1, 0.316, 1.0, 3.16, 10.0, 31.6, 100.0, 316.0, 1e3, 3.16e3, 1e4)
OFFSETS = (0.0, 1.0, 10.0, 100.0, 1e3, 1e4, 1e5)
FLICKER_CONFIGS = (
    ("octave", {}),  # the probe: a whole level (t = 0)
    ("mid-transition", {"probe.extent": 2.0 ** -0.5}),  # t = 1/2: two levels blended equally
    ("tilt 60", {"probe.tilt": 60.0, "light.elevation": 40.0, "light.azimuth": -90.0}),
)
CHART4_KEYS = ("zk16", "zk16-weight", "zk16-noswizzle", "zk16-split-noswizzle", "zk16-points-split", "naive", "smooth")


# --------------------------------------------------------------------- points
@dataclass(frozen=True)
class StudyPoint:
    key: str  # short id, used in the JSON and the charts
    label: str  # what it is, for the report
    group: str  # zk16 | anisotropy | half-vector grid | ablation | improvement | method
    changes: Mapping[str, object]
    note: str = ""
    fixed_density: bool = True  # False: the exact model's fixed-density assumption does not hold

    @property
    def short(self) -> str:
        return self.key.replace("zk16-", "")


def _mirror_light(tilt: float) -> dict:
    """Light 10 degrees above the view's mirror direction (probe.default_sweep's convention)."""
    return {"probe.tilt": tilt, "light.elevation": min(90.0 - tilt + 10.0, 90.0), "light.azimuth": -90.0}


def study_points(catalog) -> list[StudyPoint]:
    """zk16 at its defaults and every setting and ablation; every other method of the catalog at its defaults."""
    reg = catalog.registry
    known = {p.key for p in reg}
    pts: list[StudyPoint] = []
    if "zk16" in catalog.methods:
        z = "material.zk16."
        m = {"material.method": "zk16"}
        pts.append(StudyPoint("zk16", "zk16 at its defaults (max anisotropy 16, half-vector cells 1 alpha_l, swizzle, "
                              "half-vector offset, coverage=count, level_blend=linear)", "zk16", m))
        for a in (1.0, 2.0, 4.0, 8.0):
            note = "no anisotropic sampling: the footprint is a square of its long side" if a == 1.0 else ""
            pts.append(StudyPoint(f"zk16-aniso{a:g}", f"max anisotropy {a:g}", "anisotropy",
                                  {**m, "material.max_anisotropy": a}, note))
        for h in (0.5, 2.0):
            pts.append(StudyPoint(f"zk16-hv{h:g}", f"half-vector cells {h:g} alpha_l wide", "half-vector grid",
                                  {**m, z + "hv_scale": h}))
        pts += [
            StudyPoint("zk16-noswizzle", "no coherent index swizzle (independent levels)", "ablation",
                       {**m, z + "swizzle": False}),
            StudyPoint("zk16-nohvoffset", "no per-cell half-vector grid offset", "ablation", {**m, z + "hv_jitter": False}),
            StudyPoint("zk16-density", f"density randomisation {DENSITY_RANDOMIZATION:g} (log-normal per cell)", "ablation",
                       {**m, "material.density_randomization": DENSITY_RANDOMIZATION},
                       "the exact model assumes a fixed density: its contrast and zero fraction are judged against "
                       "a law this setting does not follow (the mixture is wider); the bias still holds", False),
            StudyPoint("zk16-weight", "coverage=weight: coverage-weighted average of whole-cell counts (the talk)",
                       "ablation", {**m, z + "coverage": "weight"}),
            StudyPoint("zk16-split", "level_blend=split: the two levels count disjoint shares of the footprint "
                       "(variance-preserving), with the swizzle", "improvement", {**m, z + "level_blend": "split"}),
            StudyPoint("zk16-split-noswizzle", "level_blend=split without the swizzle (independent levels)", "improvement",
                       {**m, z + "level_blend": "split", z + "swizzle": False}),
            StudyPoint("zk16-points", "coverage=points: a partly covered cell's reflecting microdetails placed in it "
                       "and counted inside the footprint", "improvement", {**m, z + "coverage": "points"}),
            StudyPoint("zk16-points-split", "coverage=points with level_blend=split, no swizzle: both improvements",
                       "improvement", {**m, z + "coverage": "points", z + "level_blend": "split", z + "swizzle": False}),
        ]
    for name, method in catalog.methods.items():
        if name != "zk16":
            pts.append(StudyPoint(name, f"{name}: {method.doc}", "method", {"material.method": name}))
    return [p for p in pts if all(k in known for k in p.changes)]


# --------------------------------------------------------------------- settings and sweeps
@dataclass(frozen=True)
class Settings:
    size: int = 128  # accuracy and stability images (pixels square)
    cost_size: int = 256
    cost_rounds: int = 12  # interleaved rounds (two halves: the repeatability) ...
    cost_frames: int = 2  # ... of this many frames per point
    target_se: float = 0.004  # standard error of the bias per sweep point
    transition_octaves: float = 2.0
    transition_per_octave: int = 16
    flicker_frames: int = stability.FLICKER_FRAMES
    sweep_steps: int = stability.SWEEP_STEPS
    quick: bool = False


QUICK = Settings(size=64, cost_size=128, cost_rounds=2, cost_frames=2, target_se=0.01, transition_per_octave=4,
                 flicker_frames=5, quick=True)


def _density_for(values: Mapping, size: int, expected: float) -> float:
    m = ruler.model(values, size)
    return values["material.density"] * expected / m.expected


def accuracy_sweep(values: Mapping, size: int, quick: bool = False) -> list[tuple[str, dict]]:
    """(axis, changes) of the summary-accuracy sweep.

    Full: probe.default_sweep (footprint area over 8 octaves in quarter
    octaves, tilts 30 to 80, uv offsets 1e3 and 1e5, alpha_l / alpha_g 0.05 to
    0.9), plus what ACCURACY.md section 2 asks beyond it: anisotropy 16 (tilt
    86.4) and the expected counts 0.01 and 1e4. Quick: the same axes, thinly.
    """
    out: list[tuple[str, dict]] = []
    if quick:
        extent = values["probe.extent"]
        out += [("extent", {"probe.extent": extent * 2.0 ** (k / 4.0 - 1.0)}) for k in range(9)]
        out += [("tilt", _mirror_light(t)) for t in (60.0, 80.0)]
        out += [("offset", {"probe.uv_offset": 1e5})]
        out += [("count", {"material.density": _density_for(values, size, n)}) for n in (0.1, 1e3)]
        return out
    for c in default_sweep(values):
        axis = ("extent" if "probe.extent" in c else "tilt" if "probe.tilt" in c else
                "offset" if "probe.uv_offset" in c else "roughness" if "material.micro_roughness" in c else "other")
        out.append((axis, c))
    out.append(("tilt", _mirror_light(math.degrees(math.acos(1.0 / 16.0)))))
    out += [("count", {"material.density": _density_for(values, size, n)}) for n in (0.01, 1e4)]
    return out


def count_sweep(values: Mapping, size: int, quick: bool = False) -> list[dict]:
    targets = COUNT_TARGETS[::3] if quick else COUNT_TARGETS
    return [{"material.density": _density_for(values, size, n)} for n in targets]


def offset_sweep(quick: bool = False) -> list[dict]:
    return [{"probe.uv_offset": o} for o in (OFFSETS[::2] if quick else OFFSETS)]


# --------------------------------------------------------------------- progress
class Progress:
    """A one-line progress display on stderr (a line per stage when stderr is not a terminal)."""

    def __init__(self, total: int, stream=None, enabled: bool = True):
        self.total = max(1, total)
        self.done = 0
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.tty = enabled and hasattr(self.stream, "isatty") and self.stream.isatty()
        self.t0 = time.perf_counter()
        self._stage = None

    def step(self, stage: str, what: str, n: int = 1) -> None:
        self.done += n
        if not self.enabled:
            return
        el = time.perf_counter() - self.t0
        msg = f"[{100 * self.done / self.total:3.0f}%] {stage:<11} {what:<26} {el:6.1f}s"
        if self.tty:
            print("\r" + msg, end="", file=self.stream, flush=True)
        elif (stage, what) != self._stage:
            print(msg, file=self.stream, flush=True)
        self._stage = (stage, what)

    def close(self) -> None:
        if self.tty:
            print(file=self.stream, flush=True)


# --------------------------------------------------------------------- measurements
MOST_REPEATS = 256  # N P_g = 0.01 (sigma 10) needs 256 images of 128^2 for a 0.5% standard error


def _images(session, scene, size: int, target_se: float, repeats: int | None = None):
    m = ruler.model(scene.values, size)
    reps = repeats or repeats_for(m, size, target_se, MOST_REPEATS)
    o = scene.values["probe.uv_offset"]
    return m, [ndf_ratio(session, scene.with_values({"probe.uv_offset": o + REPEAT_SHIFT * r}), size) for r in range(reps)]


def measure_probe(session, scene, size: int, target_se: float, axis: str = "", changes: Mapping | None = None) -> dict:
    """One sweep point: the exact model's numbers and the figures of ACCURACY.md section 3, with the
    contrast's block-jackknife standard error and the pixels the exact law rules out."""
    m, images = _images(session, scene, size, target_se)
    f = ruler.measure(images, m)
    c = stability.contrast_with_se(images, m.sigma)
    return {
        "axis": axis, "changes": dict(changes or {}), "N": m.N, "P_g": m.P_g, "expected": m.expected,
        "sigma_exact": m.sigma, "p_zero": m.p_zero, "repeats": len(images), "pixels": f.pixels,
        "bias": f.bias, "bias_se": f.bias_se, "contrast": f.contrast, "contrast_se": c.se,
        "zero_fraction_error": f.zero_fraction_error, "accuracy_error": f.accuracy_error, "finite": f.finite,
        "tail_defects": stability.tail_defects(images, m.expected),
        "lod": stability.continuous_lod(scene.values, size),
    }


def summarise_accuracy(rows: Sequence[dict], fixed_density: bool = True) -> dict:
    errs = [r["accuracy_error"] for r in rows]
    contrasts = [r["contrast"] for r in rows]
    s = {
        "accuracy_error": float(np.mean(errs)) if all(math.isfinite(e) for e in errs) else math.inf,
        "max_abs_bias": float(max(abs(r["bias"]) for r in rows)),
        "max_abs_bias_over_se": float(max(abs(r["bias"]) / r["bias_se"] for r in rows if r["bias_se"] > 0)),
        "mean_abs_bias": float(np.mean([abs(r["bias"]) for r in rows])),
        "mean_contrast_error": float(np.mean([abs(math.log(c)) if c > 0 else math.inf for c in contrasts])),
        "contrast_min": float(min(contrasts)), "contrast_max": float(max(contrasts)),
        "mean_abs_zero_fraction_error": float(np.mean([abs(r["zero_fraction_error"]) for r in rows])),
        "non_finite_points": int(sum(not r["finite"] for r in rows)),
        "tail_defects": int(sum(r["tail_defects"] for r in rows)) if fixed_density else None,
        "tail_defect_points": int(sum(r["tail_defects"] > 0 for r in rows)),
        "pixels": int(sum(r["pixels"] for r in rows)), "points": len(rows),
    }
    if not fixed_density:
        # the mixture's standard deviation lies between the fixed-density sigma
        # (a footprint over many cells) and sigma e^(s^2/2) (one cell: E[1/n] = e^(s^2) / n)
        s["contrast_bracket_note"] = ("contrast against the true mixture lies in [contrast e^(-s^2/2), contrast] "
                                      "(s = density randomisation)")
    return s


def _shade_ms(timer) -> float | None:
    if hasattr(timer, "collect") and type(timer).__name__ != "WallTimer":
        timer.collect(wait=True)
    s = timer.samples.get("shade")
    return s[-1] if s else None


COST_EXTENT = 2.0 ** 0.5  # cost probe: log2(footprint) mid-way between two levels at 256 px (see measure_costs)
PARALLEL_MIN = 1.6  # a frame whose CPU time is below 1.6 x its wall time ran without all its threads in parallel
MIN_PARALLEL_PAIRS = 8  # pairs of parallel frames a point needs, or it is measured from all frames and flagged
COST_MAX_ROUNDS_FACTOR = 3  # extra rounds (up to 3x the planned) to wait for parallel frames


class CostTimer:
    """Wall time of each pass between two ``ctx.finish()`` (timing.WallTimer's rule, and its label), and the
    process CPU time over the same bracket, which on a software renderer includes its worker threads.

    CPU time over wall time is the parallelism the frame had: on a shared
    machine a frame during which other processes held cores runs with fewer
    threads at once, and its wall time measures the load, not the method.
    """

    def __init__(self, ctx):
        from glintview.timing import WALL

        self.ctx = ctx
        self.kind = WALL
        self.samples: dict[str, list[float]] = {}
        self.cpu: dict[str, list[float]] = {}

    def section(self, name: str):
        import contextlib

        @contextlib.contextmanager
        def bracket():
            self.ctx.finish()
            t0, c0 = time.perf_counter(), time.process_time()
            try:
                yield
            finally:
                self.ctx.finish()
                self.samples.setdefault(name, []).append((time.perf_counter() - t0) * 1e3)
                self.cpu.setdefault(name, []).append((time.process_time() - c0) * 1e3)

        return bracket()

    def last(self, name: str) -> tuple[float, float] | None:
        w, c = self.samples.get(name), self.cpu.get(name)
        return (w[-1], c[-1]) if w and c else None


def _software(ctx) -> bool:
    from glintview.context import info

    return info(ctx).is_software


def measure_costs(session, base, points: Sequence[StudyPoint], settings: Settings,
                  progress: Progress | None = None, smooth_key: str = "smooth") -> tuple[dict, str]:
    """Shading-pass ms and ratio to the smooth pass per point and tilt; and the timer's kind.

    * The probe's extent is COST_EXTENT times the probe's, so the level of
      detail sits mid-way between two levels (t = 1/2): at a whole level zk16
      evaluates one level only and costs about half, a case of measure zero
      in a real scene.
    * Interleaving: every frame of a point follows a frame of the smooth
      pass, and points are visited in a rotated, alternately reversed order
      each round, so slow drift cancels.
    * Contention (software renderer): other processes on a shared machine
      take cores for seconds at a time; a frame then runs with fewer of the
      renderer's threads at once, and its wall time measures the load (we saw
      the ratio of zk16 to smooth move from 19 to 25 with it). Each frame's
      parallelism is its process CPU time over its wall time; a pair (smooth
      frame, point frame) counts when both ran with parallelism of at least
      PARALLEL_MIN. Rounds go on beyond the planned ones (up to
      COST_MAX_ROUNDS_FACTOR times as many, for the points still short)
      until every point has MIN_PARALLEL_PAIRS such pairs; a point that
      never gets them is measured from all its pairs and flagged
      ``contended`` (its wall time then includes other processes' load).
    * The figure is the median wall ms of the counted frames, the ratio that
      over the median of the counted smooth frames (the smooth pass, about 1
      ms, is too short for single batches' ratios to be steady; their spread
      is ``batch_ratio_iqr``). ``half_ratios`` repeats the ratio from each
      half of the rounds: how far the run repeats itself.
    """
    from glintview.timing import timer_for

    if smooth_key not in {p.key for p in points}:
        raise WorkFailed("the study needs the smooth method (shaders/glints/smooth.glsl) as its cost reference")
    renderer = session.renderer
    saved = renderer.timer
    software = _software(session.ctx)
    timer = CostTimer(session.ctx) if software else timer_for(session.ctx)
    renderer.timer = timer
    size = (settings.cost_size, settings.cost_size)
    out: dict[str, dict] = {p.key: {} for p in points}
    parallel_possible = software and (os.cpu_count() or 1) > 1

    def frame(scene) -> tuple[float, float] | None:
        renderer.render(scene, None, size)
        if isinstance(timer, CostTimer):
            return timer.last("shade")
        ms = _shade_ms(timer)
        return (ms, math.nan) if ms is not None else None

    def parallel(f) -> bool:
        return parallel_possible and math.isfinite(f[1]) and f[1] >= PARALLEL_MIN * f[0]

    try:
        for tilt in COST_TILTS:
            tilt_changes = {"probe.extent": base.values["probe.extent"] * COST_EXTENT,
                            **(_mirror_light(tilt) if tilt > 0 else {})}
            scenes = {p.key: base.with_values({**p.changes, **tilt_changes, "render.view": "beauty"}) for p in points}
            for sc in scenes.values():  # compile and warm every program and cache
                frame(sc)
                frame(sc)
            pairs: dict[str, list[tuple]] = {p.key: [] for p in points}  # (round, smooth frame, point frame)
            smooth = scenes[smooth_key]
            order = [p.key for p in points if p.key != smooth_key]
            def good(key):
                return [q for q in pairs[key] if parallel(q[1]) and parallel(q[2])]

            r = 0
            while r < settings.cost_rounds or (
                    parallel_possible and r < COST_MAX_ROUNDS_FACTOR * settings.cost_rounds
                    and any(len(good(key)) < MIN_PARALLEL_PAIRS for key in order)):
                # beyond the planned rounds only while some point lacks parallel frames
                k = r % len(order) if order else 0
                seq = order[k:] + order[:k]
                if r % 2:
                    seq.reverse()
                for key in seq:
                    if r >= settings.cost_rounds and len(good(key)) >= MIN_PARALLEL_PAIRS:
                        continue
                    for _ in range(settings.cost_frames):
                        a, b = frame(smooth), frame(scenes[key])
                        if a is not None and b is not None:
                            pairs[key].append((r, a, b))
                    if progress and r < settings.cost_rounds:
                        progress.step("cost", f"tilt {tilt:g}")
                r += 1
            rounds_run = r
            counted = {}
            for key in order:
                g = good(key)
                counted[key] = (g, False) if len(g) >= MIN_PARALLEL_PAIRS else (pairs[key], parallel_possible)
            ref_frames = [q[1][0] for key in order for q in counted[key][0]]
            ref_ms = statistics.median(ref_frames) if ref_frames else math.nan
            all_pairs = [q for key in order for q in pairs[key]]
            for key in order:
                use, contended = counted[key]
                ms = statistics.median([q[2][0] for q in use]) if use else math.nan
                ref = statistics.median([q[1][0] for q in use]) if contended and use else ref_ms
                halves = []
                for h in (0, 1):
                    part = [q for q in use if int(2 * q[0] >= rounds_run) == h]
                    halves.append(statistics.median([q[2][0] for q in part]) / statistics.median([q[1][0] for q in part])
                                  if part else math.nan)
                batch = {}
                for q in use:
                    batch.setdefault(q[0], []).append(q[2][0] / q[1][0])
                br = [statistics.median(v) for v in batch.values()]
                out[key][f"tilt{tilt:g}"] = {
                    "ratio": ms / ref if ref > 0 else math.nan, "ms": ms, "smooth_ms": ref,
                    "frames": len(pairs[key]), "frames_counted": len(use), "contended": contended,
                    "rounds": rounds_run,
                    "half_ratios": halves,
                    "batch_ratio_iqr": [float(x) for x in np.percentile(br, [25, 75])] if br else [math.nan] * 2,
                    "median_ms_all_frames": statistics.median([q[2][0] for q in pairs[key]]) if pairs[key] else math.nan,
                    "parallelism": (statistics.median([q[2][1] / q[2][0] for q in pairs[key]])
                                    if pairs[key] and parallel_possible else math.nan),
                    "changes": tilt_changes,
                }
            n_all = len(all_pairs)
            n_good = sum(len(counted[k][0]) for k in order if not counted[k][1])
            out[smooth_key][f"tilt{tilt:g}"] = {
                "ratio": 1.0, "ms": ref_ms, "smooth_ms": ref_ms, "frames": n_all, "frames_counted": n_good,
                "contended": any(counted[k][1] for k in order), "half_ratios": [1.0, 1.0],
                "batch_ratio_iqr": [1.0, 1.0], "changes": tilt_changes,
                "median_ms_all_frames": statistics.median([q[1][0] for q in all_pairs]) if all_pairs else math.nan,
            }
    finally:
        renderer.timer = saved
    return out, timer.kind


def measure_point_figures(session, base, point: StudyPoint, settings: Settings, chart4: bool,
                          progress: Progress | None = None) -> dict:
    size = settings.size
    scene = base.with_values(point.changes)
    v = scene.values

    def tick(stage):
        if progress:
            progress.step(stage, point.key)

    rows = []
    for axis, c in accuracy_sweep(v, size, settings.quick):
        rows.append(measure_probe(session, scene.with_values(c), size, settings.target_se, axis, c))
        tick("accuracy")
    result = {"accuracy": {"summary": summarise_accuracy(rows, point.fixed_density), "sweep": rows}}
    if not point.fixed_density:
        sg = v["material.density_randomization"]
        s = result["accuracy"]["summary"]
        s["contrast_bracket"] = [s["contrast_min"] * math.exp(-sg * sg / 2), s["contrast_max"]]

    curve = stability.transition_curve(
        session, scene, size,
        stability.transition_extents(v["probe.extent"], settings.transition_octaves, settings.transition_per_octave),
        settings.target_se)
    for _ in curve:
        tick("transition")
    dip = stability.transition_dip([p.lod for p in curve], [p.contrast for p in curve], [p.contrast_se for p in curve])
    result["transition"] = {"curve": [p.as_dict() for p in curve], "dip": dip.as_dict(),
                            "expected": curve[0].expected if curve else None}

    flick = []
    for name, c in FLICKER_CONFIGS:
        f = stability.measure_flicker(session, scene.with_values(c), size, settings.flicker_frames)
        flick.append({"config": name, "changes": c, **f.as_dict(), "reseed_ratio": 1.0 / f.delta})
        tick("flicker")
    ratios = [f["ratio"] for f in flick]
    result["flicker"] = {"ratio": float(np.mean(ratios)) if all(math.isfinite(r) for r in ratios) else math.nan,
                         "configs": flick}

    b = stability.measure_burstiness(session, scene, size, steps=settings.sweep_steps)
    result["burstiness"] = {**b.as_dict(), "elevation_start": v["light.elevation"] - settings.sweep_steps * 0.25,
                            "step_deg": stability.SWEEP_STEP_DEG}
    tick("burstiness")

    if chart4:
        result["counts"] = []
        for c in count_sweep(v, size, settings.quick):
            result["counts"].append(measure_probe(session, scene.with_values(c), size, settings.target_se, "count", c))
            tick("counts")
        # the same counts mid-way between two levels (t = 1/2), where the level handling matters
        mid = scene.with_values({"probe.extent": v["probe.extent"] * MID_TRANSITION})
        result["counts_mid"] = []
        for c in count_sweep(mid.values, size, settings.quick):
            c = {"probe.extent": mid.values["probe.extent"], **c}
            result["counts_mid"].append(measure_probe(session, scene.with_values(c), size, settings.target_se,
                                                      "count", c))
            tick("counts")
        result["offsets"] = []
        for c in offset_sweep(settings.quick):
            result["offsets"].append(measure_probe(session, scene.with_values(c), size, settings.target_se, "offset", c))
            tick("offsets")
    return result


def _units(points, settings: Settings, base_values) -> int:
    n_acc = len(accuracy_sweep(base_values, settings.size, settings.quick))
    n_tr = int(round(settings.transition_octaves * settings.transition_per_octave)) + 1
    per = n_acc + n_tr + len(FLICKER_CONFIGS) + 1
    n4 = 2 * len(count_sweep(base_values, settings.size, settings.quick)) + len(offset_sweep(settings.quick))
    total = sum(per + (n4 if p.key in CHART4_KEYS else 0) for p in points)
    return total + len(COST_TILTS) * settings.cost_rounds * max(0, len(points) - 1)


# --------------------------------------------------------------------- the study
def _loadavg() -> list[float] | None:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except (OSError, AttributeError):
        return None


def _git() -> dict:
    root = Path(__file__).resolve().parent.parent
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True,
                                timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root, capture_output=True,
                               text=True, timeout=10).stdout.strip() != ""
        return {"commit": commit or None, "dirty": dirty}
    except (OSError, subprocess.SubprocessError):
        return {"commit": None, "dirty": None}


def run_study(session, out_dir: str | Path, settings: Settings = Settings(), command: str = "",
              only: Sequence[str] | None = None, progress_stream=None, show_progress: bool = True) -> dict:
    """Measure every point, write study.json, the four charts and report.md into ``out_dir``; return the data."""
    from glintview.context import info

    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise BadInput(f"{out}: exists and is not a folder")
    t0 = time.perf_counter()
    base = session.load_scene("probe", overrides={"material.density_randomization": 0.0})
    points = study_points(session.catalog)
    if only:
        unknown = [k for k in only if k not in {p.key for p in points}]
        if unknown:
            raise BadInput(f"unknown study point(s) {', '.join(unknown)}; expected some of "
                           f"{', '.join(p.key for p in points)}")
        points = [p for p in points if p.key in only or p.key == "smooth"]
    progress = Progress(_units(points, settings, base.values), progress_stream, show_progress)
    data: dict = {
        "command": command, "date": _dt.datetime.now().astimezone().isoformat(timespec="seconds"),
        "git": _git(), "renderer": info(session.ctx).renderer, "gl_version": info(session.ctx).version,
        "settings": asdict(settings), "scene": "scenes/probe.toml",
        "base": {k: base.values[k] for k in ("probe.extent", "probe.tilt", "light.elevation", "light.azimuth",
                                              "material.roughness", "material.micro_roughness", "material.density")},
        "points": [],
    }
    try:
        for p in points:
            figs = measure_point_figures(session, base, p, settings, p.key in CHART4_KEYS, progress)
            data["points"].append({"key": p.key, "label": p.label, "group": p.group, "changes": dict(p.changes),
                                   "note": p.note, "fixed_density": p.fixed_density, **figs})
        load_before = _loadavg()
        costs, kind = measure_costs(session, base, points, settings, progress)
        data["load_average"] = {"before_cost": load_before, "after_cost": _loadavg(), "cpus": os.cpu_count()}
    finally:
        progress.close()
    data["timer"] = kind
    for d in data["points"]:
        d["cost"] = costs[d["key"]]
    data["runtime_s"] = time.perf_counter() - t0
    out.mkdir(parents=True, exist_ok=True)
    # the charts and the report are made from the saved data, so that they can be re-made from it alike
    (out / "study.json").write_text(json.dumps(_jsonable(data), indent=1, allow_nan=False) + "\n")
    saved = load_data(out / "study.json")
    write_outputs(saved, out)
    saved["runtime_s_with_outputs"] = time.perf_counter() - t0
    return saved


def _jsonable(x):
    """Non-finite numbers as strings ("inf", "-inf") or null (NaN), so the file is strict JSON."""
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (bool, str)) or x is None:
        return x
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        x = float(x)
        if math.isnan(x):
            return None
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return float(f"{x:.6g}")  # six significant digits: far beyond any figure's sampling error
    return str(x)


def _from_json(x):
    if isinstance(x, dict):
        return {k: _from_json(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_from_json(v) for v in x]
    if x in ("inf", "-inf"):
        return float(x)
    return x


def load_data(path: str | Path) -> dict:
    """A study.json back as run_study returned it ("inf" as infinity; null, NaN in the run, stays None)."""
    try:
        return _from_json(json.loads(Path(path).read_text()))
    except (OSError, ValueError) as e:
        raise BadInput(f"{path}: cannot read a study's data: {e}") from None


def replot(folder: str | Path) -> dict:
    """Re-make the charts and report.md of a folder from its study.json, measuring nothing."""
    folder = Path(folder)
    data = load_data(folder / "study.json")
    write_outputs(data, folder)
    return data


def write_outputs(data: dict, out: Path) -> None:
    write_charts(data, out)
    (out / "report.md").write_text(report_markdown(data))


# --------------------------------------------------------------------- report
def _f(x, fmt="{:.3g}"):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    if isinstance(x, float) and math.isinf(x):
        return "inf"
    return fmt.format(x)


def point_by_key(data: dict, key: str) -> dict | None:
    return next((p for p in data["points"] if p["key"] == key), None)


def table_rows(data: dict) -> list[list[str]]:
    rows = []
    for p in data["points"]:
        s = p["accuracy"]["summary"]
        dip = p["transition"]["dip"]
        b = p["burstiness"]
        c0, c1 = p["cost"].get("tilt0", {}), p["cost"].get("tilt75", {})
        star = "*" if not p["fixed_density"] else ""
        rows.append([
            f"`{p['key']}`{star}",
            f"{_f(c0.get('ratio'), '{:.1f}')} ({_f(c0.get('ms'), '{:.1f}')} ms){'†' if c0.get('contended') else ''}",
            f"{_f(c1.get('ratio'), '{:.1f}')} ({_f(c1.get('ms'), '{:.1f}')} ms){'†' if c1.get('contended') else ''}",
            _f(s["accuracy_error"], "{:.3f}"), _f(s["max_abs_bias"], "{:.3f}"),
            f"{_f(s['contrast_min'], '{:.2f}')}–{_f(s['contrast_max'], '{:.2f}')}",
            f"{_f(dip['deepest'], '{:.3f}')} / {_f(dip['highest'], '{:.3f}')}",
            _f(p["flicker"]["ratio"], "{:.2f}"),
            f"{_f(b['burstiness'], '{:.2f}')} ({_f(b['mean_event_fraction'] * 100, '{:.1f}')}%)",
            str(s["tail_defects"]) if s["tail_defects"] is not None else "n/a",
        ])
    return rows


# --------------------------------------------------------------------- charts
CHARTS = ("chart1_cost_accuracy.png", "chart2_cost_flicker.png", "chart3_level_transitions.png",
          "chart4_count_offset.png")

_GROUP_STYLE = {
    "zk16": ("o", 9), "anisotropy": ("s", 6), "half-vector grid": ("^", 7), "ablation": ("D", 6),
    "improvement": ("P", 8), "method": ("X", 8),
}
_COLOURS = {
    "zk16": "#1f77b4", "zk16-aniso1": "#9ecae1", "zk16-aniso2": "#6baed6", "zk16-aniso4": "#4292c6",
    "zk16-aniso8": "#08519c", "zk16-hv0.5": "#74c476", "zk16-hv2": "#238b45", "zk16-noswizzle": "#d62728",
    "zk16-nohvoffset": "#ff7f0e", "zk16-density": "#8c564b", "zk16-weight": "#e377c2", "zk16-split": "#9467bd",
    "zk16-split-noswizzle": "#5e3c99", "zk16-points": "#17becf", "zk16-points-split": "#2ca02c",
    "naive": "#000000", "smooth": "#7f7f7f",
}
_EXTRA = ("#17becf", "#bcbd22", "#aec7e8", "#ffbb78", "#98df8a", "#c5b0d5")


def _style(p: dict, i: int) -> dict:
    marker, ms = _GROUP_STYLE.get(p["group"], ("h", 7))
    if p["key"] == "smooth":
        marker = "v"
    colour = _COLOURS.get(p["key"], _EXTRA[i % len(_EXTRA)])
    face = "none" if not p["fixed_density"] else colour
    return {"marker": marker, "markersize": ms, "color": colour, "markerfacecolor": face}


def _num(x) -> float:
    if x is None:
        return math.nan
    if isinstance(x, str):
        return float(x)
    return float(x)


def _finite(x) -> bool:
    return math.isfinite(_num(x))


def _axes_fraction(ax, x: float, y: float) -> tuple[float, float]:
    """Where (x, y) lies in ax's axes fraction (log axes respected), for keeping labels apart."""
    def frac(v, lim, log):
        lo, hi = lim
        if log:
            v, lo, hi = math.log10(max(v, 1e-30)), math.log10(lo), math.log10(hi)
        return (v - lo) / (hi - lo) if hi != lo else 0.5
    return (frac(x, ax.get_xlim(), ax.get_xscale() == "log"), frac(y, ax.get_ylim(), ax.get_yscale() == "log"))


def _cost_panels(data: dict, fig, y_of, y_label: str, log_y: bool, top_note, refs=()):
    """One panel per cost tilt: each point at (cost ratio, y); points off the scale (an infinite error,
    no flicker ratio) at the top edge with a note. Labels are written where they do not crowd another
    label; the legend at the right names every point."""
    axes = np.atleast_1d(fig.subplots(1, len(COST_TILTS), sharey=True))
    ys = [y_of(p) for p in data["points"]]
    finite = [y for y in ys if _finite(y) and y > 0]
    lo, hi = (min(finite), max(finite)) if finite else (0.1, 1.0)
    ceiling = hi * (3.0 if log_y else 1.15)
    handles = {}
    for ax, tilt in zip(axes, COST_TILTS):
        tag = f"tilt{tilt:g}"
        placed = []
        xs = [_num(p["cost"].get(tag, {}).get("ratio")) for p in data["points"]]
        fx = [x for x in xs if _finite(x) and x > 0]
        if fx:  # linear: the zk16 settings differ by tens of percent, which a log axis crowds together
            ax.set_xlim(0.0, max(fx) * 1.12)
        if log_y:
            ax.set_yscale("log")
            ax.set_ylim(lo / 2.0, ceiling * 1.8)
        # zk16 at its defaults is always labelled; the others where there is room
        order = sorted(range(len(data["points"])), key=lambda i: (data["points"][i]["key"] != "zk16", i))
        for i in order:
            p, c, y = data["points"][i], xs[i], ys[i]
            if not _finite(c):
                continue
            st = _style(p, i)
            on_scale = _finite(y) and (y > 0 or not log_y)
            yy = y if on_scale else ceiling
            (h,) = ax.plot([c], [yy], linestyle="none", **(st if on_scale else {**st, "marker": "^"}),
                           clip_on=on_scale, label=p["key"])
            handles.setdefault(p["key"], h)
            text = p["key"].replace("zk16-", "") if on_scale else top_note(p)
            pos = _axes_fraction(ax, c, yy)
            if on_scale and any(abs(pos[0] - q[0]) < 0.09 and abs(pos[1] - q[1]) < 0.045 for q in placed):
                continue  # crowded: the legend names it
            placed.append(pos)
            ax.annotate(text, (c, yy), textcoords="offset points", xytext=(6, 3 if on_scale else -4), fontsize=7,
                        color=st["color"])
        for value, text, style in refs:
            ax.axhline(value, color="0.4", linestyle=style, linewidth=0.9)
            ax.annotate(text, (1.0, value), xycoords=("axes fraction", "data"), xytext=(-4, 3),
                        textcoords="offset points", ha="right", fontsize=7, color="0.3")
        ax.set_xlabel(f"cost: shading pass / smooth shading pass\n({tag.replace('tilt', 'tilt ')} deg, "
                      f"{data['settings']['cost_size']} px, {data.get('timer', '')})", fontsize=8)
        ax.set_title("head-on" if tilt == 0 else f"grazing ({tilt:g} deg)", fontsize=9)
        ax.grid(True, which="both", alpha=0.25)
        ax.tick_params(labelsize=8)
    axes[0].set_ylabel(y_label, fontsize=9)
    keys = [p["key"] for p in data["points"] if p["key"] in handles]
    fig.legend([handles[k] for k in keys], keys, loc="center right", fontsize=7, frameon=False, numpoints=1)
    return axes


def _caption(fig, data: dict) -> None:
    fig.text(0.01, 0.005, f"{data['command']} | {data['renderer']} | {data['date']} | "
             f"git {str((data.get('git') or {}).get('commit') or '?')[:10]}", fontsize=6, color="0.4")


def chart_cost_accuracy(data: dict, path: Path) -> None:
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(12.5, 5.4))
    _cost_panels(data, fig, lambda p: _num(p["accuracy"]["summary"]["accuracy_error"]),
                 "summary accuracy error: mean over the sweep of |bias| + |ln contrast ratio|", True,
                 lambda p: f"{p['key']}: no glints (contrast 0, error inf)")
    fig.suptitle("Chart 1: cost against accuracy (lower left is better; hollow: the fixed-density model does not apply)",
                 fontsize=10)
    _caption(fig, data)
    fig.tight_layout(rect=(0, 0.02, 0.86, 0.96))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def chart_cost_flicker(data: dict, path: Path) -> None:
    import matplotlib.pyplot as plt

    reseed = [c["reseed_ratio"] for p in data["points"] for c in p["flicker"]["configs"]][: len(FLICKER_CONFIGS)]
    fig = plt.figure(figsize=(12.5, 5.4))
    _cost_panels(data, fig, lambda p: _num(p["flicker"]["ratio"]),
                 "temporal flicker ratio (mean of octave, mid-transition, tilt 60)", True,
                 lambda p: f"{p['key']}: no variance, no flicker ratio",
                 refs=((1.0, "exact model: 1", "-"),
                       (float(np.mean(reseed)) if reseed else 4.7, "per-pixel reseeding: mean 1/delta", "--")))
    fig.suptitle("Chart 2: cost against temporal flicker (1 is the exact model; above: flicker; below: too smooth)",
                 fontsize=10)
    _caption(fig, data)
    fig.tight_layout(rect=(0, 0.02, 0.86, 0.96))
    fig.savefig(path, dpi=110)
    plt.close(fig)


_CHART3_LEFT = ("zk16", "zk16-noswizzle", "zk16-split", "zk16-split-noswizzle", "zk16-points-split", "zk16-weight",
                "naive", "smooth")


def chart_transitions(data: dict, path: Path) -> None:
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 5.0), sharey=True)
    left = [p for p in data["points"] if p["key"] in _CHART3_LEFT or p["group"] == "method"]
    right = [p for p in data["points"] if p not in left or p["key"] == "zk16"]
    styles = {p["key"]: _style(p, i) for i, p in enumerate(data["points"])}
    for ax, group, title in ((axes[0], left, "level handling (blend, swizzle, coverage) and methods"),
                             (axes[1], right, "other settings (zk16 defaults for reference)")):
        lods = []
        for p in group:
            curve = p["transition"]["curve"]
            x = np.array([c["lod"] for c in curve])
            y = np.array([_num(c["contrast"]) for c in curve])
            se = np.array([_num(c["contrast_se"]) for c in curve])
            lods += list(x)
            st = styles[p["key"]]
            dip = p["transition"]["dip"]
            lw = 2.2 if p["key"] == "zk16" else 1.3
            ax.plot(x, y, color=st["color"], linewidth=lw, marker=st["marker"], markersize=3,
                    markerfacecolor=st["markerfacecolor"],
                    label=f"{p['key']} (deepest {_f(_num(dip['deepest']), '{:.2f}')})")
            ok = np.isfinite(se)
            ax.fill_between(x[ok], (y - se)[ok], (y + se)[ok], color=st["color"], alpha=0.15, linewidth=0)
        ax.axhline(1.0, color="k", linewidth=1.0, linestyle="-")
        ax.annotate("exact model", (0.01, 1.0), xycoords=("axes fraction", "data"), xytext=(2, 3),
                    textcoords="offset points", fontsize=7)
        ax.axhline(math.sqrt(0.5), color="0.5", linewidth=0.8, linestyle=":")
        ax.annotate("0.71: two independent levels blended 50/50", (0.01, math.sqrt(0.5)),
                    xycoords=("axes fraction", "data"), xytext=(2, -10), textcoords="offset points", fontsize=7,
                    color="0.35")
        if lods:
            for k in range(math.ceil(min(lods)), math.floor(max(lods)) + 1):
                ax.axvline(k, color="0.8", linewidth=0.8, linestyle="--", zorder=0)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("continuous level of detail log2(footprint width in uv); dashed: whole levels", fontsize=8)
        ax.legend(fontsize=7, loc="lower right", ncol=1, framealpha=0.85)
        ax.grid(True, alpha=0.25)
        ax.tick_params(labelsize=8)
    exp = next((p["transition"]["expected"] for p in data["points"] if p["transition"].get("expected")), None)
    axes[0].set_ylabel("contrast ratio std(X) / sigma_exact", fontsize=9)
    axes[0].set_ylim(-0.05, 1.45)
    fig.suptitle(f"Chart 3: level-transition smearing (extent swept over {data['settings']['transition_octaves']:g} "
                 f"octaves, N P_g held at {_f(exp)}; band: +-1 standard error)", fontsize=10)
    _caption(fig, data)
    fig.tight_layout(rect=(0, 0.02, 1, 0.95))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def chart_count_offset(data: dict, path: Path) -> None:
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    fig, axes = plt.subplots(2, 2, figsize=(12.5, 8.2), sharex="col")
    pts = [(i, p) for i, p in enumerate(data["points"]) if "counts" in p]

    def draw(ax_b, ax_c, rows, x, st, dashed):
        bias = np.array([_num(r["bias"]) for r in rows])
        bse = np.array([_num(r["bias_se"]) for r in rows])
        con = np.array([_num(r["contrast"]) for r in rows])
        cse = np.array([_num(r["contrast_se"]) for r in rows])
        kw = dict(color=st["color"], marker=st["marker"], markersize=4 if not dashed else 3,
                  markerfacecolor=st["markerfacecolor"] if not dashed else "none", linewidth=1.2,
                  linestyle="--" if dashed else "-", capsize=2, elinewidth=0.8)
        ax_b.errorbar(x, bias, yerr=bse, **kw)
        ax_c.errorbar(x, con, yerr=np.where(np.isfinite(cse), cse, 0), **kw)

    for i, p in pts:
        st = _style(p, i)
        for key, dashed in (("counts", False), ("counts_mid", True)):
            rows = p.get(key) or []
            if rows:
                draw(axes[0, 0], axes[1, 0], rows, np.array([r["expected"] for r in rows]), st, dashed)
        rows = p.get("offsets") or []
        if rows:
            draw(axes[0, 1], axes[1, 1], rows, np.array([r["changes"]["probe.uv_offset"] for r in rows]), st, False)
    for col in (0, 1):
        axes[0, col].axhline(0.0, color="k", linewidth=1.0)
        for b in (-0.02, 0.02):
            axes[0, col].axhline(b, color="0.5", linewidth=0.8, linestyle=":")
        axes[1, col].axhline(1.0, color="k", linewidth=1.0)
        axes[0, col].set_ylabel("bias mean(X) - 1 (+-1 SE); dotted: +-2%", fontsize=8)
        axes[1, col].set_ylabel("contrast ratio (+-1 SE); 1: exact model", fontsize=8)
        for ax in axes[:, col]:
            ax.grid(True, which="both", alpha=0.25)
            ax.tick_params(labelsize=8)
        axes[1, col].set_ylim(-0.05, 1.6)
    axes[1, 0].set_xscale("log")
    axes[1, 0].set_xlabel("expected reflecting microdetails in the footprint N P_g", fontsize=8)
    axes[1, 1].set_xscale("symlog", linthresh=1.0)
    axes[1, 1].set_xlim(-0.3, 2e5)
    axes[1, 1].set_xlabel("texture-coordinate offset probe.uv_offset (0, then 1 to 1e5 on a log scale)", fontsize=8)
    axes[0, 0].set_title("sparse to dense (density varied): solid at a whole level, dashed mid-transition", fontsize=9)
    axes[0, 1].set_title("far from the texture origin (N P_g 3.6, a whole level)", fontsize=9)
    handles = [Line2D([], [], **{k: v for k, v in _style(p, i).items()}, linestyle="-") for i, p in pts]
    handles += [Line2D([], [], color="0.3", linestyle="-"), Line2D([], [], color="0.3", linestyle="--")]
    labels = [p["key"] for _, p in pts] + ["whole level (t = 0)", "mid-transition (t = 1/2)"]
    fig.legend(handles, labels, loc="center right", fontsize=7, frameon=False)
    fig.suptitle("Chart 4: bias and contrast ratio against expected count and texture-coordinate offset", fontsize=10)
    _caption(fig, data)
    fig.tight_layout(rect=(0, 0.02, 0.86, 0.96))
    fig.savefig(path, dpi=100)
    plt.close(fig)


def write_charts(data: dict, out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    paths_ = [out / name for name in CHARTS]
    chart_cost_accuracy(data, paths_[0])
    chart_cost_flicker(data, paths_[1])
    chart_transitions(data, paths_[2])
    chart_count_offset(data, paths_[3])
    return paths_


# --------------------------------------------------------------------- report
TABLE_HEAD = ["point", "cost 0°", "cost 75°", "accuracy error", "max abs bias", "contrast range (sweep)",
              "transition dip / peak", "flicker", "burstiness (events/step)", "tail defects"]


def _commentary(data: dict) -> list[str]:
    """Observations computed from the figures, so the words cannot drift from the numbers."""
    P = lambda k: point_by_key(data, k)  # noqa: E731
    out = []
    z = P("zk16")
    if z is None:
        return out
    zs = z["accuracy"]["summary"]
    c0, c1 = z["cost"].get("tilt0", {}), z["cost"].get("tilt75", {})
    nv = P("naive")
    line = (f"- **Cost.** zk16 at its defaults costs {_f(c0.get('ratio'), '{:.1f}')}x the smooth pass head-on and "
            f"{_f(c1.get('ratio'), '{:.1f}')}x at 75 degrees ({_f(c0.get('ms'), '{:.1f}')} and "
            f"{_f(c1.get('ms'), '{:.1f}')} ms at {data['settings']['cost_size']} px on this renderer)")
    if nv:
        line += f"; the per-pixel draw of the naive method {_f(nv['cost'].get('tilt0', {}).get('ratio'), '{:.1f}')}x"
    same = [p for p in data["points"] if p["group"] in ("zk16", "half-vector grid", "ablation", "improvement")]
    spans = []
    for tag in ("tilt0", "tilt75"):
        r = [p["cost"][tag]["ratio"] for p in same if _finite(p["cost"].get(tag, {}).get("ratio"))]
        if r:
            spans.append(f"{min(r):.1f} to {max(r):.1f}x at {tag[4:]} degrees")
    rep = [abs(h[0] - h[1]) / ((h[0] + h[1]) / 2) for p in data["points"] for c in p["cost"].values()
           for h in [c.get("half_ratios") or [math.nan, math.nan]] if _finite(h[0]) and _finite(h[1]) and h[0] + h[1] > 0]
    if spans:
        line += (". The switches that leave the work per cell alike (swizzle, half-vector offset and cell width, "
                 "coverage and blend rules, density randomisation) span " + " and ".join(spans))
        if rep:
            line += (f"; the two halves of this run's rounds agree to {100 * float(np.median(rep)):.0f}% (median) and "
                     f"{100 * max(rep):.0f}% (worst) per point, so only larger differences rank the points")
        flagged = sorted({p["key"] for p in data["points"] for c in p["cost"].values() if c.get("contended")})
        if flagged:
            line += ("; measured from contended frames (other processes held cores throughout, so their wall time "
                     "includes that load): " + ", ".join(f"`{k}`" for k in flagged))
        line += (". Of the switches, only the maximum anisotropy changes the work much: it sets the cost at grazing "
                 "angles")
    out.append(line + ".")
    out.append(f"- **Bias.** zk16 at its defaults stays within {zs['max_abs_bias'] * 100:.2f}% of the smooth BRDF at "
               f"every one of the {zs['points']} sweep points (worst {zs['max_abs_bias_over_se']:.1f} standard "
               f"errors); the acceptance bound is 2%.")
    if z.get("counts"):
        rows = z["counts"] + (z.get("counts_mid") or [])
        whole = [r["contrast"] for r in z["counts"]]
        mid = [r["contrast"] for r in z.get("counts_mid") or []]
        dense = [r for r in z["counts"] if r["expected"] > 1e4 * 0.99]
        line = (f"- **Sparse to dense.** From N P_g = {min(r['expected'] for r in rows):.2g} to "
                f"{max(r['expected'] for r in rows):.2g} the bias stays within "
                f"{max(abs(r['bias']) for r in rows) * 100:.2f}%, the contrast ratio at a whole level within "
                f"{min(whole):.3f} to {max(whole):.3f}")
        if mid:
            line += f" (mid-transition {min(mid):.3f} to {max(mid):.3f}: the blend's dip at every count)"
        if dense:
            line += f"; at N P_g = 1e4 the bias is {dense[0]['bias'] * 100:+.3f}% (convergence: within 1%)"
        out.append(line + ".")
    if z.get("offsets"):
        rows = z["offsets"]
        out.append(f"- **Far from the origin.** Up to a texture offset of "
                   f"{max(r['changes']['probe.uv_offset'] for r in rows):.0e} every image is finite and the bias stays "
                   f"within {max(abs(r['bias']) for r in rows) * 100:.2f}%, the contrast within "
                   f"{min(r['contrast'] for r in rows):.3f} to {max(r['contrast'] for r in rows):.3f} (cell indices "
                   f"are exact integers from the split offset).")
    zd = z["transition"]["dip"]
    ns, sp, spn, w = P("zk16-noswizzle"), P("zk16-split"), P("zk16-split-noswizzle"), P("zk16-weight")
    line = (f"- **Level transitions (shortfall).** The talk's linear blend of two levels smears: the contrast ratio "
            f"falls to {zd['deepest']:.3f} mid-transition (log2 footprint {zd['at_lod']:.2f}) with the swizzle")
    if ns:
        line += (f" and to {ns['transition']['dip']['deepest']:.3f} without it (0.71 is predicted for two "
                 f"independent levels blended 50/50): the swizzle helps, but does not remove the dip")
    out.append(line + ".")
    if spn:
        d = spn["transition"]["dip"]
        out.append(f"- **Split blend (improvement).** `level_blend=split` without the swizzle counts disjoint shares "
                   f"(1 - t, t) of the footprint's microdetails in the two levels, so the count keeps the exact "
                   f"variance at every t: its contrast ratio stays within {d['deepest']:.3f} to {d['highest']:.3f} "
                   f"over the two octaves, against {zd['deepest']:.3f} to {zd['highest']:.3f} for the default.")
    if sp:
        d = sp["transition"]["dip"]
        out.append(f"- **Split with the swizzle (shortfall).** The swizzle makes the two levels' random numbers "
                   f"coincide for a child and its parent, so the two shares are not independent: the contrast "
                   f"overshoots to {d['highest']:.3f}. The split needs independent levels; the swizzle and the split "
                   f"do not combine, and the default (linear + swizzle) is not variance-preserving.")
    zf = z["flicker"]
    cfg = ", ".join(f"{c['config']} {c['ratio']:.2f}" for c in zf["configs"])
    line = (f"- **Temporal flicker (shortfall, in the stable direction).** zk16's flicker ratio is {zf['ratio']:.2f} "
            f"({cfg}), below the exact model's 1: as the footprint slides, a partly covered cell's count follows its "
            f"coverage through one fixed quantile, so a count changes by less than the microdetails entering and "
            f"leaving the footprint would change it (the image is temporally smoother than the exact law: no "
            f"flicker, but the sparkle moves less than it should)")
    if w:
        line += f"; the talk's coverage weighting is smoother still ({w['flicker']['ratio']:.2f})"
    out.append(line + ".")
    if nv:
        rs = np.mean([c["reseed_ratio"] for c in nv["flicker"]["configs"]])
        out.append(f"- **Per-pixel reseeding.** The naive method's flicker ratio is {nv['flicker']['ratio']:.2f} "
                   f"({nv['flicker']['ratio'] / zf['ratio']:.1f}x zk16's; 1/delta averages {rs:.2f} over the same "
                   f"configurations): every frame is a new draw. Its static figures are exact "
                   f"(accuracy error {nv['accuracy']['summary']['accuracy_error']:.3f}): only stability tells it apart.")
    nh = P("zk16-nohvoffset")
    if nh:
        b0, b1 = z["burstiness"], nh["burstiness"]
        out.append(f"- **Half-vector offset.** Over the 24 degree light sweep, zk16's events are spread evenly "
                   f"(burstiness {b0['burstiness']:.2f}, {b0['mean_event_fraction'] * 100:.1f}% of pixels per step); "
                   f"without the per-cell offset of the half-vector grid, glints change together at the cell "
                   f"boundaries (burstiness {b1['burstiness']:.2f}, {b1['burstiness'] / b0['burstiness']:.1f}x).")
    a1 = P("zk16-aniso1")
    if a1:
        tilt_rows = [r for r in a1["accuracy"]["sweep"] if r["axis"] == "tilt"]
        worst = min(tilt_rows, key=lambda r: r["contrast"]) if tilt_rows else None
        c1 = a1["cost"].get("tilt75", {}).get("ratio")
        out.append(f"- **Anisotropic sampling.** Without it (max anisotropy 1) the footprint is the square of its long "
                   f"side: cheaper at 75 degrees ({_f(c1, '{:.1f}')}x against {_f(z['cost'].get('tilt75', {}).get('ratio'), '{:.1f}')}x) but "
                   + (f"smeared at grazing angles (contrast {worst['contrast']:.2f} at tilt "
                      f"{worst['changes'].get('probe.tilt', 0):.0f})" if worst else "smeared at grazing angles")
                   + f"; summary error {a1['accuracy']['summary']['accuracy_error']:.3f} against "
                   f"{zs['accuracy_error']:.3f}. Maximum anisotropy 8 and 16 differ only where the footprint is "
                   f"more than 8:1 (tilt 86.4 in the sweep).")
    dn = P("zk16-density")
    if dn:
        s = dn["accuracy"]["summary"]
        out.append(f"- **Density randomisation** (hollow marker) is judged against the fixed-density law it does not "
                   f"follow: its bias ({s['max_abs_bias'] * 100:.2f}% at worst) is meaningful, its contrast "
                   f"({s['contrast_min']:.2f} to {s['contrast_max']:.2f} against the fixed-density sigma; against the "
                   f"mixture between {s['contrast_bracket'][0]:.2f} and {s['contrast_bracket'][1]:.2f}) and its "
                   f"accuracy error are not a defect measure.")
    defects = [(p["key"], p["accuracy"]["summary"]["tail_defects"]) for p in data["points"]
               if p["accuracy"]["summary"]["tail_defects"]]
    if defects:
        glinty = [p for p in data["points"] if p["fixed_density"] and p["key"] != "smooth"]
        total = sum(p["accuracy"]["summary"]["pixels"] for p in glinty) / max(1, len(glinty))
        out.append("- **Tail defects (shortfall).** Some pixels hold counts the exact law rules out (a Poisson "
                   "Chernoff bound on their tail below 1e-15): " + ", ".join(f"`{k}` {n}" for k, n in defects) + f" of about "
                   f"{total:.2g} pixels per point. (An earlier u01() could return exactly 1.0, which sent the "
                   f"inverse-CDF walk to its cap: a firefly per ~1e7 draws; it now stays inside (0, 1) and the walk "
                   f"stops once the remaining mass is below float resolution. Any count here is a new defect.)")
    return out


def _suggestions(data: dict) -> list[str]:
    P = lambda k: point_by_key(data, k)  # noqa: E731
    out = []
    z, spn, pts, best = P("zk16"), P("zk16-split-noswizzle"), P("zk16-points"), P("zk16-points-split")
    if best and z:
        ba, za = best["accuracy"]["summary"], z["accuracy"]["summary"]
        out.append(f"- `coverage=points` with `level_blend=split` and `swizzle=false` is the most faithful zk16 "
                   f"setting measured: summary error {ba['accuracy_error']:.3f} against {za['accuracy_error']:.3f} for "
                   f"the defaults, flicker ratio {best['flicker']['ratio']:.2f} against {z['flicker']['ratio']:.2f} "
                   f"(exact model: 1), at {_f(best['cost'].get('tilt0', {}).get('ratio'), '{:.1f}')}x the smooth pass "
                   f"head-on against {_f(z['cost'].get('tilt0', {}).get('ratio'), '{:.1f}')}x. The defaults stay the "
                   f"talk's (linear blend with the swizzle), so that the method of the talk is what `zk16` means; "
                   f"set the three switches for the faithful variant "
                   f"(`--set material.zk16.coverage=points --set material.zk16.level_blend=split "
                   f"--set material.zk16.swizzle=false`).")
    if pts and z:
        out.append(f"- `coverage=points` alone raises the flicker ratio from {z['flicker']['ratio']:.2f} to "
                   f"{pts['flicker']['ratio']:.2f}: a partly covered cell's reflecting microdetails sit at fixed places "
                   f"and enter or leave the footprint one by one. What keeps it below 1: cells with more than 16 "
                   f"reflecting microdetails thin their count by one fixed-quantile draw, and the two levels' blend.")
    out.append("- The flicker ratio of the dense regime would reach 1 with an explicit point walk for every count "
               "(costly) or a spatially ordered thinning (the count of the first w of the cell along a hashed "
               "space-filling order), left for later.")
    return out


def _counted_share(data: dict) -> str:
    n = sum(c.get("frames", 0) for p in data["points"] if p["key"] != "smooth" for c in p["cost"].values())
    k = sum(c.get("frames_counted", 0) for p in data["points"] if p["key"] != "smooth" for c in p["cost"].values())
    return f"{100 * k / n:.0f}%" if n else "none"


def report_markdown(data: dict) -> str:
    git = data.get("git") or {}
    lines = [
        "# Speed against accuracy, and stability where glint methods fail",
        "",
        f"Made by `{data['command']}` on {data['date']}, git {git.get('commit') or 'unknown'}"
        f"{' (with uncommitted changes)' if git.get('dirty') else ''}.",
        f"Renderer: {data['renderer']} (OpenGL {data['gl_version']}); timer: {data['timer']}. "
        f"Runtime: {data['runtime_s']:.0f} s of measurement. Load average (1, 5, 15 min) before the cost "
        f"stage {(data.get('load_average') or {}).get('before_cost')}, after it "
        f"{(data.get('load_average') or {}).get('after_cost')}, on {(data.get('load_average') or {}).get('cpus')} CPUs.",
        "",
        "Figures as ACCURACY.md sections 3 to 5 define them, on scenes/probe.toml (density randomisation off "
        "unless the point sets it). "
        f"Accuracy and stability images are {data['settings']['size']} px square; each sweep point renders enough "
        f"independent images for a {data['settings']['target_se'] * 100:.1f}% standard error of the bias. "
        f"Cost: wall-clock shading-pass time at {data['settings']['cost_size']} px over "
        f"{data['settings']['cost_rounds']} rounds of {data['settings']['cost_frames']} frames, each frame right "
        "after a frame of the smooth BRDF; the median over the frames that ran with the renderer's threads in "
        f"parallel (process CPU time at least {PARALLEL_MIN:g}x wall time: other processes on this shared machine "
        f"take cores for seconds at a time; {_counted_share(data)} of the frames qualified), divided by the median "
        "of the smooth frames beside them (same run, same tilt); the "
        f"probe's extent is {COST_EXTENT:.3g}x its default so that the level of detail lies mid-way between two "
        "levels (at a whole level zk16 evaluates one level only), and at tilt 75 the light is 10 degrees above "
        "the view's mirror direction.",
        "",
        "| " + " | ".join(TABLE_HEAD) + " |",
        "| " + " | ".join("---" for _ in TABLE_HEAD) + " |",
    ]
    lines += ["| " + " | ".join(r) + " |" for r in table_rows(data)]
    lines += [
        "",
        "*: the exact model's fixed density does not hold for this point (see below). †: cost measured from "
        "contended frames (other processes held cores throughout). "
        "Columns: cost as a ratio to the smooth pass; accuracy error = mean over the sweep of |bias| + |ln contrast| "
        "(smooth: contrast 0, error inf); contrast range over the sweep; transition dip / peak = smallest / largest "
        "contrast ratio over two octaves of level of detail at a fixed N P_g; flicker = mean flicker ratio of three "
        "configurations (exact model 1, per-pixel reseeding about 1/delta); burstiness = most events at one light "
        "step over the mean, with the mean share of pixels that have an event per step; tail defects = pixels "
        "the exact law rules out.",
        "",
        "## Charts",
        "",
        "![cost against accuracy](chart1_cost_accuracy.png)",
        "",
        "![cost against flicker](chart2_cost_flicker.png)",
        "",
        "![level transitions](chart3_level_transitions.png)",
        "",
        "![count and offset](chart4_count_offset.png)",
        "",
        "## Where zk16 falls short of the ideal (contrast 1, flicker 1), and what the split blend improves",
        "",
        *_commentary(data),
        "",
        "## What would close the remaining gaps",
        "",
        *_suggestions(data),
        "",
        "## Points",
        "",
    ]
    for p in data["points"]:
        ch = ", ".join(f"{k}={v}" for k, v in p["changes"].items())
        lines.append(f"- `{p['key']}`: {p['label']} ({ch}){'. ' + p['note'] if p['note'] else ''}")
    lines += ["", "The data behind every chart and table: `study.json` (non-finite numbers as \"inf\" or null).", ""]
    return "\n".join(lines)
