"""Measuring the study's points: accuracy, stability and cost, and running the whole study."""

from __future__ import annotations

import datetime as _dt
import json
import math
import os
import statistics
import subprocess
import sys
import time
from dataclasses import asdict
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from glintview import ruler, stability
from glintview.errors import BadInput, WorkFailed
from glintview.probe import ndf_ratio, repeat_shift, repeats_for
from glintview.study.points import COST_EXTENT, PARALLEL_MIN, CHART4_KEYS, COST_TILTS, FLICKER_CONFIGS, LEVEL_BIASES, MID_TRANSITION, Settings, StudyPoint, _mirror_light, accuracy_sweep, count_sweep, offset_sweep, study_points
from glintview.study.results import _jsonable, load_data
from glintview.study.report import write_outputs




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
    return m, [ndf_ratio(session, scene.with_values({"probe.uv_offset": o + repeat_shift(scene.values) * r}), size) for r in range(reps)]


def measure_probe(session, scene, size: int, target_se: float, axis: str = "", changes: Mapping | None = None) -> dict:
    """One sweep point: the exact model's numbers and the figures of docs/accuracy.md section 3, with the
    contrast's block-jackknife standard error and the pixels the exact law rules out."""
    m, images = _images(session, scene, size, target_se)
    f = ruler.measure(images, m)
    c = stability.contrast_with_se(images, m.sigma)
    return {
        "axis": axis, "changes": dict(changes or {}), "N": m.N, "P_g": m.P_g, "expected": m.expected,
        "sigma_exact": m.sigma, "p_zero": m.p_zero, "repeats": len(images), "pixels": f.pixels,
        "bias": f.bias, "bias_se": f.bias_se, "contrast": f.contrast, "contrast_se": c.se,
        "zero_fraction_error": f.zero_fraction_error, "accuracy_error": f.accuracy_error, "finite": f.finite,
        "correlation_u": f.correlation_u, "correlation_v": f.correlation_v,
        "correlation_diagonal": f.correlation_diagonal, "correlation_se": f.correlation_se,
        "tail_defects": stability.tail_defects(images, m.expected),
        "lod": stability.continuous_lod(scene.values, size),
    }


def _corr(row: dict) -> float:
    """The largest |neighbour correlation| of a sweep row (u, v, diagonal)."""
    cs = [row.get(k) for k in ("correlation_u", "correlation_v", "correlation_diagonal")]
    cs = [abs(c) for c in cs if c is not None and math.isfinite(c)]
    return max(cs) if cs else 0.0


def level_invariance(session, scene, size: int, target_se: float, key: str, biases=LEVEL_BIASES) -> dict:
    """docs/accuracy.md section 4: the figures at level biases -2 .. +2 of one footprint (mid-way between levels).

    A method that models one fixed set of microdetails shows the same
    figures at every bias (only its cost moves); the summary gives the
    largest change of the contrast and of the neighbour correlation from
    bias 0, over the standard error of that change.
    """
    mid = scene.with_values({"probe.extent": scene.values["probe.extent"] * MID_TRANSITION})
    rows = [measure_probe(session, mid.with_values({key: b}), size, target_se, "level bias", {key: b}) for b in biases]
    zero = rows[list(biases).index(0.0)]
    dc = max(abs(r["contrast"] - zero["contrast"]) / max(math.hypot(r["contrast_se"], zero["contrast_se"]), 1e-12)
             for r in rows)
    dr = max(abs(_corr(r) - _corr(zero)) / (math.sqrt(2.0) * r["correlation_se"]) for r in rows)
    return {"key": key, "rows": rows, "contrast_change_over_se": float(dc), "correlation_change_over_se": float(dr),
            "contrast_range": [float(min(r["contrast"] for r in rows)), float(max(r["contrast"] for r in rows))]}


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
        # docs/accuracy.md section 4: 0 under the exact model (disjoint footprints)
        "max_abs_correlation": float(max(_corr(r) for r in rows)),
        "max_correlation_over_se": float(max((_corr(r) / r["correlation_se"] for r in rows
                                              if r.get("correlation_se") and r["correlation_se"] > 0), default=math.nan)),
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
    """The shading pass of the frame just drawn (after a ``timer.clear()``); None if the timer did not count it."""
    timer.collect(wait=True)
    s = timer.samples.get("shade")
    return s[-1] if s else None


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
    from glintview.timing import requested, timer_for

    if smooth_key not in {p.key for p in points}:
        raise WorkFailed("the study needs the smooth method (shaders/glints/smooth.glsl) as its cost reference")
    renderer = session.renderer
    saved = renderer.timer
    software = _software(session.ctx)
    # GLINTVIEW_TIMER=gpu forces the GPU timer on a software renderer too (its path, not its figures)
    timer = CostTimer(session.ctx) if software and requested() != "gpu" else timer_for(session.ctx)
    renderer.timer = timer
    size = (settings.cost_size, settings.cost_size)
    out: dict[str, dict] = {p.key: {} for p in points}
    parallel_possible = isinstance(timer, CostTimer) and (os.cpu_count() or 1) > 1  # it alone sees CPU time

    def frame(scene) -> tuple[float, float] | None:
        if not isinstance(timer, CostTimer):
            timer.clear()  # so that the shade sample after this frame is this frame's, or none (not counted)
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
        if hasattr(timer, "release"):
            timer.release()  # a GPU timer's query objects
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

    key = f"material.{v['material.method']}.level_bias"
    if key in {p.key for p in session.registry}:
        result["level_invariance"] = level_invariance(session, scene, size, settings.target_se, key)
        for _ in LEVEL_BIASES:
            tick("level bias")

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
    per = n_acc + n_tr + len(FLICKER_CONFIGS) + 1 + len(LEVEL_BIASES)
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
    out.mkdir(parents=True, exist_ok=True)
    if not only:
        # the stability figures as pictures: side-by-side videos and per-pixel flicker maps
        from glintview.animate.exhibits import METHODS, motion_exhibits

        if all(m in session.catalog.methods for m in METHODS):
            data["exhibits"] = [p.name for p in motion_exhibits(session, out, quick=settings.quick)]
    data["runtime_s"] = time.perf_counter() - t0
    # the charts and the report are made from the saved data, so that they can be re-made from it alike
    from glintview.output import atomic_write_bytes

    atomic_write_bytes(out / "study.json", (json.dumps(_jsonable(data), indent=1, allow_nan=False) + "\n").encode())
    saved = load_data(out / "study.json")
    write_outputs(saved, out)
    saved["runtime_s_with_outputs"] = time.perf_counter() - t0
    return saved
