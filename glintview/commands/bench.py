"""Time every pass of the renderer over the paper's scenes, cameras and methods (Zirr & Kaplanyan's table).

For each scene, camera and method: an untimed frame of the cells view (it
also compiles and uploads), warm-up frames, then N measured frames; per pass
(depth, shade, tonemap) the minimum, median and maximum in ms, with the timer
that produced them (GPU timer queries on a GPU, wall time bracketed by
ctx.finish() on a software rasterizer). The markdown table mirrors the
paper's; CSV and JSON carry every figure. Ctrl-C prints what was measured.
"""

from __future__ import annotations

import contextlib
import difflib
import math
import shlex
import sys
from pathlib import Path
from typing import Sequence

from glintview import bench, context, paths, timing
from glintview.errors import BadInput
from glintview.output import atomic_write_bytes
from glintview.registry import catalog as make_catalog
from glintview.scene import parse_size
from glintview.session import Session, scene_names

NAME = "bench"
HELP = "time each pass over the paper's scenes, cameras and methods; print the table"

SUFFIX_FORMATS = {".md": "md", ".markdown": "md", ".csv": "csv", ".json": "json"}


def configure(p):
    p.add_argument("scenes", nargs="*", metavar="SCENE",
                   help=f"scene files or names in scenes/ (default: {' '.join(bench.DEFAULT_SCENES)})")
    p.add_argument("--size", default="x".join(map(str, bench.DEFAULT_SIZE)), metavar="WxH",
                   help="WIDTHxHEIGHT (default 1920x1080, the paper's)")
    p.add_argument("--frames", type=int, metavar="N", help="measured frames per row (default: 3 on a software rasterizer, 100 on a GPU)")
    p.add_argument("--warmup", type=int, metavar="N", help="warm-up frames per row, not measured (default: 1 software, 10 GPU)")
    p.add_argument("--method", action="extend", nargs="+", metavar="NAME",
                   help=f"glint methods (default: {' '.join(bench.DEFAULT_METHODS)}); scenes may follow the names")
    p.add_argument("--camera", action="extend", nargs="+", metavar="NAME",
                   help="camera presets (default: isotropic and grazing, where a scene has them)")
    p.add_argument("--format", choices=bench.FORMATS, help="md (default), csv or json; -o FILE.csv/.json implies it")
    p.add_argument("-o", "--output", metavar="FILE", help="write to FILE (atomically) instead of standard output")
    p.add_argument("--max-anisotropy", type=float, default=bench.DEFAULT_MAX_ANISOTROPY, metavar="A",
                   help="material.max_anisotropy for every scene (default 16, the talk's)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a parameter in every scene, e.g. material.density=1e8 (repeatable)")
    p.add_argument("--timer", choices=timing.REQUESTS,
                   help="auto (default, or $GLINTVIEW_TIMER): GPU timer queries on a GPU, wall clock on a software "
                        "rasterizer; gpu or wall by request (gpu that cannot run is an error)")
    p.add_argument("--device", type=int, metavar="N",
                   help="EGL device to render on (default: $GLCONTEXT_DEVICE_INDEX, else 0); the report names it")
    p.add_argument("--warmup-time", type=float, metavar="S",
                   help="least warm-up seconds per row, besides --warmup frames (default: 0.5 on a GPU, 0 software)")


def _is_scene(word: str) -> bool:
    return word in scene_names() or word.endswith(".toml")


def split_scenes(words: list[str] | None, known: Sequence[str]) -> tuple[list[str] | None, list[str]]:
    """``--method zk16 snow``: the option's list swallows what follows it; give back the scenes.

    The words from the first one that is not in ``known`` but names a scene
    (in scenes/, or a .toml file) are scenes; an unknown word that is no
    scene stays, for the option's own error.
    """
    if not words:
        return words, []
    for i, w in enumerate(words):
        if w not in known and _is_scene(w):
            return words[:i] or None, list(words[i:])
    return words, []


@contextlib.contextmanager
def open_session(device: int | None = None):
    """The session the command measures in, on EGL device ``device`` (tests put one on their shared context here)."""
    ctx = context.headless(device)
    try:
        with Session(ctx=ctx) as s:
            yield s
    finally:
        ctx.release()


def _output_format(args) -> tuple[Path | None, str]:
    out = Path(args.output) if args.output else None
    fmt = args.format
    if out is not None:
        if not out.parent.exists():
            raise BadInput(f"{out}: the folder {out.parent} does not exist")
        if out.is_dir():
            raise BadInput(f"{out}: is a folder; expected a file name")
        fmt = fmt or SUFFIX_FORMATS.get(out.suffix.lower())
    return out, fmt or "md"


def _command_line(args, scenes, methods, cameras, size, frames, warmup) -> str:
    words = ["glintview", "bench", *scenes, "--size", f"{size[0]}x{size[1]}", "--frames", str(frames),
             "--warmup", str(warmup), "--method", *methods]
    if cameras:
        words += ["--camera", *cameras]
    if args.max_anisotropy != bench.DEFAULT_MAX_ANISOTROPY:
        words += ["--max-anisotropy", f"{args.max_anisotropy:g}"]
    for s in args.set:
        words += ["--set", s]
    request = args.timer or timing.requested()
    if request != "auto":
        words += ["--timer", request]
    if args.device is not None:
        words += ["--device", str(args.device)]
    if args.warmup_time is not None:
        words += ["--warmup-time", f"{args.warmup_time:g}"]
    return " ".join(shlex.quote(w) for w in words)


def run(args) -> int:
    size = parse_size(args.size)
    if args.frames is not None and args.frames < 1:
        raise BadInput(f"--frames {args.frames}: expected at least 1")
    if args.warmup is not None and args.warmup < 0:
        raise BadInput(f"--warmup {args.warmup}: expected 0 or more")
    if args.warmup_time is not None and not (math.isfinite(args.warmup_time) and args.warmup_time >= 0):
        raise BadInput(f"--warmup-time {args.warmup_time:g}: expected seconds, 0 or more")
    if args.device is not None and args.device < 0:
        raise BadInput(f"--device {args.device}: expected an EGL device index, 0 or more")
    request = args.timer or timing.requested()  # GLINTVIEW_TIMER checked here, before any GL work
    out, fmt = _output_format(args)
    # Everything the user named is checked before a context exists.
    catalog = make_catalog(paths.shaders_root())
    method_words, after_methods = split_scenes(args.method, catalog.method_names)
    cameras, after_cameras = split_scenes(args.camera, ())
    scenes = [*args.scenes, *after_methods, *after_cameras] or list(bench.DEFAULT_SCENES)
    methods = method_words or list(bench.DEFAULT_METHODS)
    for m in methods:
        near = difflib.get_close_matches(m, scene_names(), n=1, cutoff=0.6)
        if m not in catalog.methods and m not in catalog.broken and near:
            raise BadInput(f"--method {m}: neither a glint method ({', '.join(catalog.method_names)}) nor a scene; "
                           f"did you mean the scene {near[0]}?")
        catalog.check_method(m, "--method")
    overrides = {}
    for text in args.set:
        key, value = catalog.registry.parse_assignment(text)
        overrides[key] = value
    catalog.warn_inert(overrides, methods, select="--method {}")
    jobs = bench.plan(catalog, scenes, methods, cameras, overrides, args.max_anisotropy)

    with open_session(args.device) as s:
        d_frames, d_warmup = bench.default_frames(s.ctx)
        frames = args.frames if args.frames is not None else d_frames
        warmup = args.warmup if args.warmup is not None else d_warmup
        timer = timing.timer_for(s.ctx, request, history=max(timing.HISTORY, frames))
        warnings = bench.warnings_for(s.ctx, timer, context.device_request(args.device)[1])
        for w in warnings:
            print(f"glintview: warning: {w}", file=sys.stderr)
        try:
            report = bench.run(
                s, jobs, size, frames, warmup, timer=timer, progress=bench.Progress(),
                command=_command_line(args, scenes, methods, cameras, size, frames, warmup),
                warmup_s=args.warmup_time, warnings=warnings,
            )
        finally:
            if hasattr(timer, "release"):
                timer.release()

    text = bench.format_report(report, fmt)
    if out is not None:
        atomic_write_bytes(out, text.encode("utf-8"))
        print(f"wrote {out} ({len(report.rows)} rows, {fmt})", file=sys.stderr)
    else:
        sys.stdout.write(text)
        sys.stdout.flush()
    if not report.complete:
        print(f"glintview: interrupted: {len(report.rows)} of {report.planned} rows measured", file=sys.stderr)
        return 130
    return 0
