"""The parameter fuzz: random parameter sets over every declared parameter of every method.

Each set draws every parameter of the session's registry (core and every
method's own switches) uniform in its declared range (in log space for
``scale=log``), with each endpoint and a point next to each endpoint
over-weighted (ENDPOINT, NEAR), a method, a view, a scene (the probe or a
shipped mesh scene with one of its camera presets), a light type (directional
or point; half the elevations and point-light heights are below the
horizon). ``material.micro_roughness`` is drawn below ``material.roughness``
on each axis (the declared constraint), its upper end just below alpha_g.

Every set is rendered at a small size in one process, and the shading pass's
float image must hold no NaN or Inf (any view) and no negative value in the
views that cannot be negative (all but ``level``). A failing set, with what
failed, is appended to a JSON-lines file that is rewritten atomically after
each failure; ``--replay FILE`` renders the sets of such a file again.

    python -m glintview.soak.fuzz --sets 10000 --seed 1 --failures out/fuzz-failures.jsonl
    python -m glintview.soak.fuzz --replay out/fuzz-failures.jsonl
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from glintview.output import atomic_write_bytes

ENDPOINT = 0.10  # probability of each endpoint of a number's range
NEAR = 0.05  # probability of a point next to each endpoint
NEAR_STEP = 1e-3  # "next to": this share of the range in from the endpoint (slider space: log for scale=log)
PROBE_SHARE = 0.4  # share of the sets rendered on the probe; the rest on the mesh scenes
NONNEGATIVE_VIEWS = ("beauty", "ndf-ratio", "cells", "expected", "anisotropy", "points")
# keys the fuzz draws itself (not from their range alone)
_SPECIAL = {"material.method", "render.view", "material.micro_roughness"}


def _unit(rng: np.random.Generator) -> float:
    """A position in [0, 1]: an endpoint, a point next to one, or uniform."""
    r = rng.random()
    if r < ENDPOINT:
        return 0.0
    if r < 2 * ENDPOINT:
        return 1.0
    if r < 2 * ENDPOINT + NEAR:
        return NEAR_STEP
    if r < 2 * ENDPOINT + 2 * NEAR:
        return 1.0 - NEAR_STEP
    return float(rng.random())


def _number(rng, lo: float, hi: float, log: bool) -> float:
    t = _unit(rng)
    if t == 0.0:
        return lo
    if t == 1.0:
        return hi
    if log and lo > 0:
        return float(math.exp(math.log(lo) + t * (math.log(hi) - math.log(lo))))
    return float(lo + t * (hi - lo))


def _slider(p, x: float) -> float:
    """Where ``x`` sits in ``p``'s range, 0 to 1 (log space for scale=log)."""
    if p.scale == "log" and p.lo > 0:
        return (math.log(max(x, p.lo)) - math.log(p.lo)) / (math.log(p.hi) - math.log(p.lo))
    return (x - p.lo) / (p.hi - p.lo)


def draw_param(rng, p):
    """One value of parameter ``p`` (a glintview.params.Param), in its declared range."""
    if p.kind == "bool":
        return bool(rng.random() < 0.5)
    if p.kind == "choice":
        return p.choices[int(rng.integers(len(p.choices)))]
    if p.lo is None or p.hi is None:
        return list(p.default) if isinstance(p.default, tuple) else p.default
    log = p.scale == "log"
    if p.kind == "int":
        t = _unit(rng)
        lo, hi = int(math.ceil(p.lo)), int(math.floor(p.hi))
        if t in (0.0, 1.0):
            return lo if t == 0.0 else hi
        if t in (NEAR_STEP, 1.0 - NEAR_STEP):
            return min(lo + 1, hi) if t == NEAR_STEP else max(hi - 1, lo)
        return int(rng.integers(lo, hi + 1))
    if p.kind == "float":
        return _number(rng, p.lo, p.hi, log)
    n = 2 if p.kind == "vec2" else 3
    return [_number(rng, p.lo, p.hi, log) for _ in range(n)]


def micro_below(rng, p, roughness) -> list[float]:
    """alpha_l per axis, in [lo, alpha_g) (log scale): the constraint's upper end just below alpha_g."""
    out = []
    for g in roughness:
        hi = min(p.hi, g * (1.0 - 1e-6))
        out.append(_number(rng, p.lo, hi, p.scale == "log"))
    return out


@dataclass
class Case:
    index: int
    scene: str
    camera: str | None
    values: dict
    size: tuple[int, int]

    def as_json(self, problems: list[str]) -> dict:
        return {"index": self.index, "scene": self.scene, "camera": self.camera, "size": list(self.size),
                "values": self.values, "problems": problems}


def mesh_scene_names() -> list[str]:
    from glintview.session import scene_names

    return [n for n in scene_names() if n != "probe"]


def draw_case(rng, index: int, registry, methods: list[str], cameras: dict[str, list[str]],
              size: tuple[int, int]) -> Case:
    """One random set: every parameter of ``registry``, a method, a view, a scene and camera."""
    values = {}
    for p in registry:
        if p.key not in _SPECIAL:
            values[p.key] = draw_param(rng, p)
    values["material.micro_roughness"] = micro_below(rng, registry["material.micro_roughness"],
                                                     values["material.roughness"])
    values["material.method"] = methods[int(rng.integers(len(methods)))]
    views = registry["render.view"].choices
    values["render.view"] = views[int(rng.integers(len(views)))]
    meshes = [n for n in cameras if n != "probe"]
    if rng.random() < PROBE_SHARE or not meshes:
        scene, camera = "probe", None
    else:
        scene = meshes[int(rng.integers(len(meshes)))]
        presets = cameras[scene]
        camera = presets[int(rng.integers(len(presets)))]
    return Case(index, scene, camera, values, size)


def check_image(img: np.ndarray, view: str) -> list[str]:
    """What is wrong with a shading-pass image (H, W, 4): non-finite anywhere, negative where it cannot be."""
    problems = []
    bad = ~np.isfinite(img)
    if bad.any():
        problems.append(f"{int(bad.any(axis=-1).sum())} pixels non-finite "
                        f"({int(np.isnan(img).sum())} NaN, {int(np.isinf(img).sum())} Inf values)")
    if view in NONNEGATIVE_VIEWS:
        rgb = np.where(np.isfinite(img[..., :3]), img[..., :3], 0.0)
        neg = (rgb < 0).any(axis=-1)
        if neg.any():
            problems.append(f"{int(neg.sum())} pixels negative in a view that cannot be (min {float(rgb.min()):g})")
    return problems


@dataclass
class Summary:
    sets: int = 0
    failed: int = 0
    seconds: float = 0.0
    by_method: dict = field(default_factory=dict)  # method -> [sets, failed]
    by_view: dict = field(default_factory=dict)
    by_scene: dict = field(default_factory=dict)
    by_light: dict = field(default_factory=dict)  # "directional above/below", "point above/below"
    at_endpoint: int = 0  # parameter values drawn at an endpoint (or next to one)
    values_drawn: int = 0
    params: int = 0  # parameters in the registry

    def count(self, table: dict, key: str, failed: bool) -> None:
        row = table.setdefault(key, [0, 0])
        row[0] += 1
        row[1] += int(failed)

    def as_json(self) -> dict:
        return dict(self.__dict__)


class Fuzz:
    """Renders cases on one session; collects failures into ``failures_path`` (JSON lines, atomic)."""

    def __init__(self, session, failures_path: str | Path | None = None):
        self.session = session
        self.failures_path = Path(failures_path) if failures_path else None
        self.failures: list[dict] = []
        self._scenes = {}
        self.summary = Summary(params=len(list(session.registry)))
        if self.failures_path is not None:
            self._write()  # an empty file: this run found nothing (yet)

    def scene(self, name: str):
        if name not in self._scenes:
            self._scenes[name] = self.session.load_scene(name)
        return self._scenes[name]

    def cameras(self, names: list[str]) -> dict[str, list[str]]:
        out = {"probe": [None]}
        for n in names:
            out[n] = list(self.scene(n).cameras)
        return out

    def run_case(self, case: Case) -> list[str]:
        ctx = self.session.ctx
        try:
            scene = self.scene(case.scene).with_values(case.values, f"fuzz set {case.index}")
            self.session.renderer.render(scene, case.camera, tuple(case.size))
            img = self.session.renderer.read_hdr()
        except Exception as e:  # a set in range that cannot be rendered is a failure too
            problems = [f"{type(e).__name__}: {e}"]
        else:
            problems = check_image(img, case.values["render.view"])
        err = ctx.error
        if err != "GL_NO_ERROR":
            problems.append(f"GL error {err}")
        self._tally(case, bool(problems))
        if problems:
            self.failures.append(case.as_json(problems))
            if self.failures_path is not None:
                self._write()
        return problems

    def _tally(self, case: Case, failed: bool) -> None:
        s, v = self.summary, case.values
        s.sets += 1
        s.failed += int(failed)
        s.count(s.by_method, v["material.method"], failed)
        s.count(s.by_view, v["render.view"], failed)
        s.count(s.by_scene, case.scene, failed)
        below = (v["light.elevation"] < 0) if v["light.type"] == "directional" else (v["light.position"][2] < 0)
        s.count(s.by_light, f"{v['light.type']} {'below' if below else 'above'} the horizon", failed)
        reg = self.session.registry
        for key, value in v.items():
            p = reg[key]
            if p.lo is None or p.hi is None or p.kind in ("bool", "choice"):
                continue
            for x in (value if isinstance(value, list) else [value]):
                s.values_drawn += 1
                t = _slider(p, x)
                if t <= 1.5 * NEAR_STEP or t >= 1.0 - 1.5 * NEAR_STEP:
                    s.at_endpoint += 1

    def _write(self) -> None:
        text = "".join(json.dumps(f, allow_nan=True) + "\n" for f in self.failures)
        atomic_write_bytes(self.failures_path, text.encode("utf-8"))


def run(session, sets: int, seed: int, size=(16, 16), failures_path=None, progress=None,
        methods: list[str] | None = None) -> Fuzz:
    """Draw and render ``sets`` random sets from ``seed``; the Fuzz holds the failures and the summary.

    ``methods``: the methods drawn from (default: every method of the session's catalog).
    """
    fuzz = Fuzz(session, failures_path)
    rng = np.random.default_rng(seed)
    methods = list(methods or session.catalog.method_names)
    cameras = fuzz.cameras(mesh_scene_names())
    t0 = time.perf_counter()
    for i in range(sets):
        case = draw_case(rng, i, session.registry, methods, cameras, size)
        fuzz.run_case(case)
        if progress is not None and (i + 1) % 50 == 0 or (progress is not None and i + 1 == sets):
            el = time.perf_counter() - t0
            progress(f"fuzz: {i + 1}/{sets} sets, {fuzz.summary.failed} failed, {el:.0f} s, "
                     f"about {el / (i + 1) * (sets - i - 1):.0f} s left")
    fuzz.summary.seconds = time.perf_counter() - t0
    return fuzz


def replay(session, path: str | Path) -> list[tuple[dict, list[str]]]:
    """Render every set of a failures file again; (the set, its problems now) for each."""
    fuzz = Fuzz(session)
    out = []
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        if not line.strip():
            continue
        rec = json.loads(line)
        case = Case(rec.get("index", -1), rec["scene"], rec.get("camera"), rec["values"], tuple(rec["size"]))
        out.append((rec, fuzz.run_case(case)))
    return out


def _progress(line: str) -> None:
    end = "\n" if not sys.stderr.isatty() else ""
    sys.stderr.write(("\r\x1b[K" if sys.stderr.isatty() else "") + line + end)
    sys.stderr.flush()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m glintview.soak.fuzz", description=__doc__.split("\n\n")[0])
    ap.add_argument("--sets", type=int, default=300)
    ap.add_argument("--seed", type=int, default=14)
    ap.add_argument("--size", type=int, default=16, help="square render size in pixels")
    ap.add_argument("--failures", default="out/fuzz-failures.jsonl", help="JSON-lines file of failing sets")
    ap.add_argument("--replay", metavar="FILE", help="render the sets of a failures file again")
    ap.add_argument("--json", metavar="FILE", help="write the summary as JSON")
    args = ap.parse_args(argv)
    from glintview.session import Session

    with Session() as s:
        if args.replay:
            results = replay(s, args.replay)
            still = [r for r, p in results if p]
            for rec, problems in results:
                print(f"set {rec.get('index')}: {rec['values']['material.method']} {rec['values']['render.view']} "
                      f"{rec['scene']}: {'; '.join(problems) if problems else 'passes now'}")
            print(f"replay: {len(still)} of {len(results)} sets still fail")
            return 1 if still else 0
        Path(args.failures).parent.mkdir(parents=True, exist_ok=True)
        fuzz = run(s, args.sets, args.seed, (args.size, args.size), args.failures, progress=_progress)
        sm = fuzz.summary
        print(f"fuzz: {sm.sets} sets, {sm.failed} failed, {sm.seconds:.1f} s; failures in {args.failures}")
        if args.json:
            atomic_write_bytes(args.json, json.dumps(sm.as_json(), indent=1).encode("utf-8"))
        return 1 if sm.failed else 0


if __name__ == "__main__":
    sys.exit(main())
