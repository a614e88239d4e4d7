"""The timing harness behind ``glintview bench``: the paper's table, per pass, on any GPU or none.

For each scene, camera and method (a *job*) the harness

1. renders the ``cells`` view once with no timer (this also compiles the
   method's program and uploads the mesh, so neither lands in a timed frame)
   and reads back the texture cells evaluated per pixel;
2. renders warm-up beauty frames with the timer, at least ``warmup`` of them
   and for at least ``warmup_s`` seconds (a GPU's clocks take a while to
   ramp up), then drops their samples;
3. renders ``frames`` beauty frames and keeps, per pass (``depth``,
   ``shade``, ``tonemap``: the renderer's ``timer.section`` names), every
   sample, reported as minimum, median and maximum in ms. Frames the timer
   could not count (a GPU timer's full query ring: ``untimed``; the first
   frame of a program: it compiles) are made up by extra frames.

The timer is :func:`glintview.timing.timer_for`'s: GPU timer queries in a
ring (read without stalling inside the measured loop) on a real GPU, wall
time between two ``ctx.finish()`` calls on a software rasterizer
(docs/platform.md). Every row names the timer that produced it.

Ctrl-C during a run ends it: :func:`run` returns the rows measured so far
with ``complete = False``, and the caller prints them.
"""

from __future__ import annotations

import csv
import datetime
import io
import json
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

from glintview import __version__, context, egl, timing
from glintview.errors import BadInput, WorkFailed
from glintview.renderer import PASSES, NullTimer
from glintview.registry import Catalog
from glintview.scene import Scene, load as load_scene
from glintview.session import resolve_scene_path

# ---------------------------------------------------------------- the paper

PAPER_SOURCE = (
    "docs/paper-table.csv: Zirr & Kaplanyan, i3D 2016 talk; GeForce GTX 980, 1920x1080, "
    "maximum anisotropy 16x"
)


@dataclass(frozen=True)
class PaperRow:
    name: str  # as the paper names the scene
    polys: int
    isotropic_ms: float
    grazing_ms: float

    def ms(self, camera: str) -> float | None:
        return {"isotropic": self.isotropic_ms, "grazing": self.grazing_ms}.get(camera)


# The rows of docs/paper-table.csv (tests/test_bench.py checks that the two agree).
PAPER: dict[str, PaperRow] = {
    "fullscreen": PaperRow("full-screen pass", 2, 0.9, 2.9),
    "snow": PaperRow("snow", 32_000, 2.5, 4.0),
    "dress": PaperRow("dress", 100_000, 1.4, 4.4),
    "car": PaperRow("car (grooves)", 570_000, 2.5, 3.9),
    "sponza": PaperRow("crytek sponza", 262_000, 3.0, 5.9),
}

DEFAULT_SCENES = ("fullscreen", "snow", "dress", "car", "sponza")
DEFAULT_METHODS = ("fpp", "zk16", "smooth")
DEFAULT_CAMERAS = ("isotropic", "grazing")
DEFAULT_SIZE = (1920, 1080)
# (measured frames, warm-up frames) per row when not given: a software
# rasterizer takes seconds per full-HD frame, a GPU milliseconds.
DEFAULT_FRAMES = {"software": (3, 1), "gpu": (100, 10)}
# least warm-up time per row: a GPU's clocks ramp up over a fraction of a second (ten frames are
# about 10 ms); a software rasterizer's one warm-up frame takes longer than this anyway
DEFAULT_WARMUP_S = {"software": 0.0, "gpu": 0.5}
DEFAULT_MAX_ANISOTROPY = 16.0
REFERENCE_METHOD = "smooth"  # the BRDF the glints converge to: the "zk16/smooth" column
TABLE_PASS = "shade"  # the pass whose median is the table's "ms"
FORMATS = ("md", "csv", "json")


# ---------------------------------------------------------------- data


@dataclass(frozen=True)
class Job:
    """One row to measure: a scene (with the bench's overrides applied), a camera, a method."""

    scene: Scene
    camera: str
    method: str

    @property
    def label(self) -> str:
        return f"{self.scene.name} {self.camera} {self.method}"


@dataclass
class PassStats:
    samples_ms: list[float]

    @property
    def min(self) -> float:
        return min(self.samples_ms)

    @property
    def median(self) -> float:
        return statistics.median(self.samples_ms)

    @property
    def max(self) -> float:
        return max(self.samples_ms)

    def as_dict(self) -> dict:
        return {"min_ms": self.min, "median_ms": self.median, "max_ms": self.max,
                "samples": len(self.samples_ms), "samples_ms": list(self.samples_ms)}


@dataclass
class Row:
    scene: str
    camera: str
    method: str
    polys: int
    timer: str
    size: tuple[int, int]
    frames: int
    warmup: int
    passes: dict[str, PassStats]
    cells_mean: float  # texture cells per covered pixel (cells view)
    cells_max: float
    coverage: float  # fraction of the image the mesh covers
    warmup_s: float = 0.0  # seconds the warm-up frames took
    untimed: int = 0  # passes of the measured frames that found the query ring full (made up by extra frames)
    points_mean: float = 0.0  # microdetails placed per covered pixel (points view): the other unit of work

    @property
    def paper(self) -> PaperRow | None:
        return PAPER.get(self.scene)

    def median(self, pass_name: str = TABLE_PASS) -> float | None:
        stats = self.passes.get(pass_name)
        return stats.median if stats else None

    @property
    def total_median_ms(self) -> float:
        return sum(s.median for s in self.passes.values())


@dataclass
class Report:
    meta: dict
    rows: list[Row] = field(default_factory=list)
    planned: int = 0
    complete: bool = True

    def find(self, scene: str, camera: str, method: str) -> Row | None:
        for r in self.rows:
            if (r.scene, r.camera, r.method) == (scene, camera, method):
                return r
        return None

    def scenes(self) -> list[str]:
        return list(dict.fromkeys(r.scene for r in self.rows))

    def methods(self) -> list[str]:
        return list(dict.fromkeys(r.method for r in self.rows))

    def cameras(self, scene: str) -> list[str]:
        return list(dict.fromkeys(r.camera for r in self.rows if r.scene == scene))

    def vs_reference(self, row: Row) -> float | None:
        """The row's table pass over the reference method's (smooth), same scene and camera."""
        ref = self.find(row.scene, row.camera, REFERENCE_METHOD)
        return _ratio(row.median(), ref.median() if ref else None)

    def vs_isotropic(self, row: Row) -> float | None:
        """The row's table pass over the isotropic camera's, same scene and method."""
        iso = self.find(row.scene, "isotropic", row.method)
        return _ratio(row.median(), iso.median() if iso else None)


def _ratio(a, b):
    return a / b if a is not None and b else None


# ---------------------------------------------------------------- planning


def plan(
    catalog: Catalog,
    scenes: Sequence[str] = DEFAULT_SCENES,
    methods: Sequence[str] = DEFAULT_METHODS,
    cameras: Sequence[str] | None = None,
    overrides: dict | None = None,
    max_anisotropy: float | None = DEFAULT_MAX_ANISOTROPY,
) -> list[Job]:
    """Every job of a run, checked before any GL work; BadInput names an unknown scene, method or camera.

    ``cameras``: None means ``isotropic`` and ``grazing`` where a scene has
    them (else all of its cameras). ``overrides``: parameter values for every
    scene; ``max_anisotropy`` (the talk's 16 unless None: each scene's own)
    is applied unless ``overrides`` sets it.
    """
    overrides = dict(overrides or {})
    if max_anisotropy is not None and "material.max_anisotropy" not in overrides:
        overrides["material.max_anisotropy"] = catalog.registry["material.max_anisotropy"].parse(
            max_anisotropy, "--max-anisotropy")
    for m in methods:
        if m not in catalog.methods:
            raise BadInput(f"--method {m}: no such glint method; expected one of {', '.join(catalog.methods)}")
    methods = list(dict.fromkeys(methods))
    jobs = []
    for name in dict.fromkeys(scenes):
        base = load_scene(resolve_scene_path(name), catalog.registry)
        if base.is_probe:
            raise BadInput(f"{base.label}: a probe scene has no isotropic/grazing cameras; bench a mesh scene")
        if cameras:
            names = list(dict.fromkeys(cameras))
            for c in names:
                base.camera(c)  # BadInput naming the scene and the camera
        else:
            names = [c for c in DEFAULT_CAMERAS if c in base.cameras] or list(base.cameras)
        for cam in names:
            for m in methods:
                changes = dict(overrides)
                changes.update({"material.method": m, "render.view": "beauty"})
                jobs.append(Job(scene=base.with_values(changes), camera=cam, method=m))
    if not jobs:
        raise BadInput("nothing to measure: give at least one scene and one method")
    return jobs


# ---------------------------------------------------------------- metadata


def git_commit(repo: Path | None = None) -> tuple[str | None, bool | None]:
    """(commit hash, whether tracked files differ from it); (None, None) outside a git checkout."""
    repo = repo or Path(__file__).resolve().parent.parent
    try:
        head = subprocess.run(["git", "-C", str(repo), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10)
        if head.returncode != 0:
            return None, None
        status = subprocess.run(["git", "-C", str(repo), "status", "--porcelain", "--untracked-files=no"],
                                capture_output=True, text=True, timeout=10)
        dirty = bool(status.stdout.strip()) if status.returncode == 0 else None
        return head.stdout.strip() or None, dirty
    except (OSError, subprocess.SubprocessError):
        return None, None


def metadata(ctx, size, frames: int, warmup: int, timer_kind: str, command: str | None = None,
             max_anisotropy: float | None = None, warmup_s: float = 0.0, warnings: Sequence[str] = ()) -> dict:
    gl = context.info(ctx)
    commit, dirty = git_commit()
    return {
        "tool": f"glintview {__version__} bench",
        "command": command,
        "renderer": gl.renderer,
        "gl_version": gl.version,
        "vendor": gl.vendor,
        "software_renderer": gl.is_software,
        "egl": egl.current(),  # vendor, version and device of the EGL display (None in a window)
        "timer": timer_kind,
        "warnings": list(warnings),
        "width": int(size[0]),
        "height": int(size[1]),
        "frames": int(frames),
        "warmup": int(warmup),
        "warmup_s": float(warmup_s),
        "max_anisotropy": max_anisotropy,
        "date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
        "git_commit": commit,
        "git_dirty": dirty,
        "table_pass": TABLE_PASS,
        "reference_method": REFERENCE_METHOD,
        "paper_source": PAPER_SOURCE,
    }


# ---------------------------------------------------------------- progress


class Progress:
    """One status line on stderr: rewritten per frame on a terminal, one line per row otherwise."""

    def __init__(self, stream=None, tty: bool | None = None):
        self.stream = stream if stream is not None else sys.stderr
        self.tty = self.stream.isatty() if tty is None else tty
        self.t0 = time.perf_counter()
        self._row_t0 = self.t0
        self._head = ""

    def _elapsed(self, since: float) -> str:
        s = int(time.perf_counter() - since)
        return f"{s // 60}m{s % 60:02d}s" if s >= 60 else f"{s}s"

    def start_row(self, index: int, total: int, job: Job) -> None:
        width = len(str(total))
        self._head = f"[{index + 1:>{width}}/{total}] {job.label}"
        self._row_t0 = time.perf_counter()
        self._status("cells view")

    def frame(self, phase: str, i: int, n: int | None = None) -> None:
        self._status(f"{phase} {i}/{n}" if n else f"{phase} {i}")

    def _status(self, what: str) -> None:
        if self.tty:
            self.stream.write(f"\r\x1b[K{self._head}: {what}  ({self._elapsed(self.t0)} in all)")
            self.stream.flush()

    def end_row(self, row: Row) -> None:
        med = row.median()
        what = f"{TABLE_PASS} {_ms(med)} ms median of {len(row.passes[TABLE_PASS].samples_ms)}" if med else "no samples"
        untimed = f", {row.untimed} passes untimed (ring full)" if row.untimed else ""
        line = (f"{self._head}: {what}, cells {row.cells_mean:.1f}{untimed} ({row.timer}; "
                f"{self._elapsed(self._row_t0)})")
        if self.tty:
            self.stream.write(f"\r\x1b[K{line}\n")
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def finish(self, report: Report) -> None:
        state = "done" if report.complete else "interrupted"
        if self.tty:
            self.stream.write("\r\x1b[K")
        self.stream.write(f"bench {state}: {len(report.rows)} of {report.planned} rows in {self._elapsed(self.t0)}\n")
        self.stream.flush()


# ---------------------------------------------------------------- measuring


def _check_gl(ctx, what: str) -> None:
    err = ctx.error
    if err != "GL_NO_ERROR":
        raise WorkFailed(f"{what}: OpenGL error {err}")


def cells_figures(renderer) -> tuple[float, float, float, float]:
    """(mean cells, max cells, shaded fraction, mean points) over shaded pixels, from the cells view in ``renderer.hdr``.

    Shaded: drawn and lit (the cells view's G channel), the pixels where
    the timed beauty frames evaluate the glint method; the cells view's B
    channel holds the points placed (shaders/shade.frag).
    """
    hdr = renderer.read_hdr()
    covered = (hdr[..., 3] > 0.0) & (hdr[..., 1] > 0.0)
    if not covered.any():
        return 0.0, 0.0, float(covered.mean()), 0.0
    cells, points = hdr[..., 0][covered], hdr[..., 2][covered]
    return float(cells.mean()), float(cells.max()), float(covered.mean()), float(points.mean())


def measure(session, job: Job, size: tuple[int, int], frames: int, warmup: int, timer,
            progress: Progress | None = None, warmup_s: float = 0.0) -> Row:
    """One row: the cells view (untimed), warm-up frames, then ``frames`` timed frames."""
    history = getattr(timer, "history", None)
    if history is not None and frames > history:
        raise BadInput(f"--frames {frames}: more than the timer keeps ({history} samples per pass)")
    r = session.renderer
    saved = r.timer
    try:
        # Untimed: compiles the program, uploads the mesh, and measures the cells.
        r.timer = NullTimer()
        r.render(job.scene.with_values({"render.view": "cells"}), job.camera, size)
        cells_mean, cells_max, coverage, points_mean = cells_figures(r)
        r.timer = timer
        # Warm-up: at least `warmup` frames and `warmup_s` seconds (a GPU's clocks ramp up).
        t0, done = time.perf_counter(), 0
        while done < warmup or time.perf_counter() - t0 < warmup_s:
            done += 1
            if progress:
                progress.frame("warm-up", done, warmup if warmup_s <= 0 else None)
            r.render(job.scene, job.camera, size)
            timer.collect(wait=False)
        timer.clear()  # waits for the warm-up's results in flight, then drops them
        warm_s = time.perf_counter() - t0
        untimed0 = getattr(timer, "untimed", 0)
        for i in range(frames):
            if progress:
                progress.frame("frame", i + 1, frames)
            r.render(job.scene, job.camera, size)
            timer.collect(wait=False)  # never waits: a GPU keeps running ahead
        timer.collect(wait=True)
        untimed = getattr(timer, "untimed", 0) - untimed0
        # Frames the timer did not count (ring full; the first frame of a program when
        # there was no warm-up): top up to the requested count, one frame at a time.
        wanted = [p for p in PASSES if p in timer.samples] or [TABLE_PASS]
        extra = 0
        while extra < frames + 8 and any(len(timer.samples.get(p, ())) < frames for p in wanted):
            r.render(job.scene, job.camera, size)
            timer.collect(wait=True)
            extra += 1
        short = {p: len(timer.samples.get(p, ())) for p in wanted if len(timer.samples.get(p, ())) < frames}
        if short:
            raise WorkFailed(f"{job.label}: the timer ({timer.kind}) counted only "
                             + ", ".join(f"{n} {p}" for p, n in short.items())
                             + f" of {frames} frames after {extra} extra frames")
        order = list(PASSES) + sorted(p for p in timer.samples if p not in PASSES)
        passes = {p: PassStats(list(timer.samples[p])[-frames:]) for p in order if timer.samples.get(p)}
        timer.clear()
    finally:
        r.timer = saved
    _check_gl(session.ctx, job.label)
    if TABLE_PASS not in passes:
        raise WorkFailed(f"{job.label}: the timer recorded no {TABLE_PASS!r} pass")
    return Row(
        scene=job.scene.name, camera=job.camera, method=job.method, polys=job.scene.mesh().triangle_count,
        timer=timer.kind, size=tuple(size), frames=frames, warmup=done, passes=passes,
        cells_mean=cells_mean, cells_max=cells_max, coverage=coverage, warmup_s=warm_s, untimed=untimed,
        points_mean=points_mean,
    )


def default_frames(ctx) -> tuple[int, int]:
    """(frames, warm-up frames) for this renderer: few on a software rasterizer, many on a GPU."""
    return DEFAULT_FRAMES["software" if context.info(ctx).is_software else "gpu"]


def default_warmup_s(ctx) -> float:
    """Least warm-up seconds per row for this renderer."""
    return DEFAULT_WARMUP_S["software" if context.info(ctx).is_software else "gpu"]


def warnings_for(ctx, timer, device_named: str = "") -> list[str]:
    """What the reader of the table must know about where it was measured: a GPU expected but a software
    rasterizer used, a timer that is not the one asked for, or one that does not measure rasterisation."""
    gl = context.info(ctx)
    out = []
    if getattr(timer, "warning", None):
        out.append(timer.warning)
    if gl.is_software:
        why = ([device_named] if device_named else []) + context.gpu_hints()
        if why:
            shown = egl.current()
            devices = "; ".join(shown["devices"]) if shown and shown.get("devices") else "unknown"
            out.append(f"a GPU was expected ({', '.join(why)}) but the renderer is {gl.renderer} (EGL devices: "
                       f"{devices}): is the GPU's EGL vendor file (NVIDIA: 10_nvidia.json) on "
                       f"__EGL_VENDOR_LIBRARY_FILENAMES or in /usr/share/glvnd/egl_vendor.d?")
        if timer.kind == timing.GPU_ON_SOFTWARE:
            out.append("GPU timer queries on a software rasterizer do not measure rasterisation "
                       "(docs/platform.md: 30 to 250 times low): these figures test the GPU path, they are not timings")
    return out


def run(session, jobs: Sequence[Job], size: tuple[int, int] = DEFAULT_SIZE, frames: int | None = None,
        warmup: int | None = None, timer=None, progress: Progress | None = None,
        command: str | None = None, warmup_s: float | None = None, warnings: Sequence[str] | None = None) -> Report:
    """Measure every job; Ctrl-C ends the run early with what was measured (``complete = False``).

    ``frames``, ``warmup``, ``warmup_s``: None for :func:`default_frames` and
    :func:`default_warmup_s`; ``timer``: None for
    :func:`glintview.timing.timer_for` (released at the end); ``warnings``:
    None for :func:`warnings_for` (the report carries them).
    """
    d_frames, d_warmup = default_frames(session.ctx)
    frames = d_frames if frames is None else frames
    warmup = d_warmup if warmup is None else warmup
    warmup_s = default_warmup_s(session.ctx) if warmup_s is None else warmup_s
    if frames < 1 or warmup < 0 or not warmup_s >= 0:
        raise BadInput("--frames must be at least 1, --warmup and --warmup-time at least 0")
    own_timer = timer is None
    timer = timer or timing.timer_for(session.ctx, history=max(timing.HISTORY, frames))
    warnings = warnings_for(session.ctx, timer) if warnings is None else list(warnings)
    anisotropies = {j.scene.values["material.max_anisotropy"] for j in jobs}
    report = Report(meta=metadata(session.ctx, size, frames, warmup, timer.kind, command,
                                  anisotropies.pop() if len(anisotropies) == 1 else None, warmup_s, warnings),
                    planned=len(jobs))
    try:
        for i, job in enumerate(jobs):
            if progress:
                progress.start_row(i, len(jobs), job)
            row = measure(session, job, size, frames, warmup, timer, progress, warmup_s)
            report.rows.append(row)
            if progress:
                progress.end_row(row)
    except KeyboardInterrupt:
        report.complete = False
    finally:
        if own_timer and hasattr(timer, "release"):
            try:
                timer.release()
            except Exception:  # a context in a bad state after Ctrl-C: the queries go with it
                pass
    report.meta["complete"] = report.complete
    report.meta["untimed"] = sum(r.untimed for r in report.rows)
    if progress:
        progress.finish(report)
    return report


# ---------------------------------------------------------------- output


def _ms(x) -> str:
    if x is None:
        return "–"
    if x >= 100:
        return f"{x:.0f}"
    if x >= 10:
        return f"{x:.1f}"
    return f"{x:.2f}"


def _x(x) -> str:
    return "–" if x is None else f"{x:.2f}"


def _pair(a, b, fmt) -> str:
    return f"{fmt(a)} / {fmt(b)}"


def _cells(row: Row | None, which: str):
    return None if row is None else getattr(row, which)


def _f1(x) -> str:
    return "–" if x is None else f"{x:.1f}"


def _paper_ms(x) -> str:
    return "–" if x is None else f"{x:g}"


def glint_methods(report: Report) -> list[str]:
    """The methods that get a table of their own: every one but the reference, or the reference alone."""
    ms = report.methods()
    return [m for m in ms if m != REFERENCE_METHOD] or ms


def to_markdown(report: Report) -> str:
    m = report.meta
    out = ["# glintview bench", ""]
    commit = m.get("git_commit")
    commit_text = "unknown (not a git checkout)" if not commit else commit[:12] + (
        " (with uncommitted changes)" if m.get("git_dirty") else "")
    kind = "software rasterizer" if m.get("software_renderer") else "GPU"
    aniso = f", max anisotropy {m['max_anisotropy']:g}" if m.get("max_anisotropy") else ""
    warm = f" (and at least {m['warmup_s']:g} s)" if m.get("warmup_s") else ""
    out += [
        f"- renderer: {m['renderer']} ({kind}); {m['gl_version']}",
    ]
    if m.get("egl"):
        e = m["egl"]
        device = e["device"]["index"] if e.get("device") else "?"
        listed = "; ".join(e["devices"]) if e.get("devices") else "?"
        out.append(f"- EGL: {e.get('vendor')} {e.get('version')}, device {device} (devices: {listed})")
    out += [
        f"- timer: {m['timer']}",
        f"- size: {m['width']}x{m['height']}, {m['frames']} frames after {m['warmup']} warm-up{warm}{aniso}",
        f"- date: {m['date']}; commit: {commit_text}",
    ]
    if m.get("untimed"):
        out.append(f"- untimed: {m['untimed']} passes found the query ring full (made up by extra frames)")
    for w in m.get("warnings", ()):
        out.append(f"- **warning**: {w}")
    if m.get("command"):
        out.append(f"- command: `{m['command']}`")
    if not report.complete:
        out.append(f"- **interrupted**: {len(report.rows)} of {report.planned} rows measured")
    out.append("")
    if not report.rows:
        return "\n".join(out + ["No row was measured.", ""])

    for method in glint_methods(report):
        ref = REFERENCE_METHOD if method != REFERENCE_METHOD and REFERENCE_METHOD in report.methods() else None
        ratio_head = f"{method}/{ref}" if ref else "vs smooth"
        if len(glint_methods(report)) > 1:
            out += [f"## {method}", ""]
        out.append(f"| Scene | Polys | Isotropic ms | Grazing ms | grazing/isotropic | {ratio_head} | cells mean | "
                   f"cells max | points mean | paper isotropic ms | paper grazing ms |")
        out.append("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
        for scene in report.scenes():
            iso = report.find(scene, "isotropic", method)
            gra = report.find(scene, "grazing", method)
            any_row = next((r for r in report.rows if r.scene == scene and r.method == method), None)
            if any_row is None:
                continue
            paper = any_row.paper
            iso_ms, gra_ms = (iso.median() if iso else None), (gra.median() if gra else None)
            vs = (_pair(report.vs_reference(iso) if iso else None, report.vs_reference(gra) if gra else None, _x)
                  if ref else "–")
            out.append(" | ".join([
                f"| {scene}", f"{any_row.polys:,}", _ms(iso_ms), _ms(gra_ms), _x(_ratio(gra_ms, iso_ms)), vs,
                _pair(_cells(iso, "cells_mean"), _cells(gra, "cells_mean"), _f1),
                _pair(_cells(iso, "cells_max"), _cells(gra, "cells_max"), lambda v: "–" if v is None else f"{v:.0f}"),
                _pair(_cells(iso, "points_mean"), _cells(gra, "points_mean"), _f1),
                _paper_ms(paper.isotropic_ms if paper else None), _paper_ms(paper.grazing_ms if paper else None),
            ]) + " |")
        out.append("")
    shown = ", ".join(glint_methods(report))
    out += [
        f"ms: the median over {m['frames']} frames of the **{TABLE_PASS} pass** alone for the glint method "
        f"({shown}), timed by {m['timer']}; the depth pre-pass and the tonemap pass are in the table below. "
        f"grazing/isotropic: the ratio of those medians. {shown}/{REFERENCE_METHOD}: the same pass over that of "
        f"the smooth BRDF the glints converge to, isotropic / grazing camera. cells: texture grid cells evaluated "
        f"per pixel the scene covers (the `cells` view, rendered once per row outside the timed frames), "
        f"isotropic / grazing; points: microdetails placed and tested per pixel (the `points` view), the other "
        f"unit of a method's work. Paper: the talk's figures ({PAPER_SOURCE}), on a GPU; compare ratios, not "
        f"milliseconds, with a software rasterizer.",
        "",
        "## Every pass",
        "",
        "| Scene | Camera | Method | " + " | ".join(f"{p} ms (min / median / max)" for p in _pass_names(report))
        + " | cells mean | coverage | timer |",
        "|---|---|---|" + "---:|" * len(_pass_names(report)) + "---:|---:|---|",
    ]
    for r in report.rows:
        cols = []
        for p in _pass_names(report):
            s = r.passes.get(p)
            cols.append("–" if s is None else f"{_ms(s.min)} / {_ms(s.median)} / {_ms(s.max)}")
        out.append(f"| {r.scene} | {r.camera} | {r.method} | " + " | ".join(cols)
                   + f" | {r.cells_mean:.1f} | {r.coverage:.2f} | {r.timer} |")
    out.append("")
    return "\n".join(out)


def _pass_names(report: Report) -> list[str]:
    names = [p for p in PASSES if any(p in r.passes for r in report.rows)]
    for r in report.rows:
        names += [p for p in r.passes if p not in names]
    return names or list(PASSES)


def row_dict(report: Report, r: Row) -> dict:
    paper = r.paper
    return {
        "scene": r.scene, "camera": r.camera, "method": r.method, "polys": r.polys,
        "paper_scene": paper.name if paper else None, "paper_polys": paper.polys if paper else None,
        "paper_ms": paper.ms(r.camera) if paper else None,
        "timer": r.timer, "width": r.size[0], "height": r.size[1], "frames": r.frames, "warmup": r.warmup,
        "warmup_s": r.warmup_s, "untimed": r.untimed,
        "passes": {p: s.as_dict() for p, s in r.passes.items()},
        "table_ms": r.median(), "total_median_ms": r.total_median_ms,
        "vs_reference": report.vs_reference(r), "vs_isotropic": report.vs_isotropic(r),
        "cells_mean": r.cells_mean, "cells_max": r.cells_max, "coverage": r.coverage, "points_mean": r.points_mean,
    }


def to_json(report: Report) -> str:
    doc = {
        "meta": report.meta,
        "complete": report.complete,
        "planned_rows": report.planned,
        "rows": [row_dict(report, r) for r in report.rows],
        "paper": {"source": PAPER_SOURCE, "rows": {k: vars(v) for k, v in PAPER.items()}},
    }
    return json.dumps(doc, indent=1) + "\n"


def from_json(text: str) -> Report:
    """The report a :func:`to_json` text holds (a run brought back from another machine, re-formatted here)."""
    doc = json.loads(text)
    rows = [Row(scene=d["scene"], camera=d["camera"], method=d["method"], polys=d["polys"], timer=d["timer"],
                size=(d["width"], d["height"]), frames=d["frames"], warmup=d["warmup"],
                passes={p: PassStats(list(s["samples_ms"])) for p, s in d["passes"].items()},
                cells_mean=d["cells_mean"], cells_max=d["cells_max"], coverage=d["coverage"],
                warmup_s=d.get("warmup_s", 0.0), untimed=d.get("untimed", 0), points_mean=d.get("points_mean", 0.0))
            for d in doc["rows"]]
    return Report(meta=doc["meta"], rows=rows, planned=doc["planned_rows"], complete=doc["complete"])


def to_csv(report: Report) -> str:
    passes = _pass_names(report)
    head = ["scene", "camera", "method", "polys", "paper_polys", "paper_ms", "timer", "width", "height", "frames",
            "warmup", "warmup_s", "untimed"]
    for p in passes:
        head += [f"{p}_min_ms", f"{p}_median_ms", f"{p}_max_ms", f"{p}_samples"]
    head += ["total_median_ms", "vs_reference", "vs_isotropic", "cells_mean", "cells_max", "coverage", "points_mean",
             "renderer", "gl_version", "date", "git_commit", "complete"]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(head)
    m = report.meta
    for r in report.rows:
        d = row_dict(report, r)
        line = [d[k] for k in head[:13]]
        for p in passes:
            s = r.passes.get(p)
            line += [s.min, s.median, s.max, len(s.samples_ms)] if s else ["", "", "", 0]
        line += [d["total_median_ms"], d["vs_reference"], d["vs_isotropic"], d["cells_mean"], d["cells_max"],
                 d["coverage"], d["points_mean"], m["renderer"], m["gl_version"], m["date"], m["git_commit"], report.complete]
        w.writerow(["" if v is None else v for v in line])
    return buf.getvalue()


def format_report(report: Report, fmt: str) -> str:
    if fmt not in FORMATS:
        raise BadInput(f"--format {fmt}: expected one of {', '.join(FORMATS)}")
    return {"md": to_markdown, "csv": to_csv, "json": to_json}[fmt](report)
