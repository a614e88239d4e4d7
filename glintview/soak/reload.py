"""The hot-reload soak: one viewer process under Xvfb, hundreds of shader saves, valid and broken in turn.

A scripted viewer run (glintview/viewer/script.py) on a scratch copy of the
shader tree, the smooth method selected (the cheapest to compile, so the
saves, not the compiler, dominate). Each cycle saves, in turn:

1. ``glints/smooth.glsl`` broken (a line that is not GLSL), then valid (the
   original with a factor that alternates, so the image changes);
2. ``lib/beckmann.glsl`` (included by every shading program) broken, then valid.

Every ``SPECIAL_EVERY`` cycles the included file is also deleted and
restored, and an include cycle is introduced (``lib/material.glsl`` and
``lib/beckmann.glsl`` including each other) and removed. The viewer writes
a report (reload events, problems, live GL objects, resident memory) every
``REPORT_EVERY`` cycles. Checked: the process exits 0; each save is one
rebuild of the shading program whose outcome (ok or failed) is the save's;
each failed one names the saved file with a line (``shaders/FILE:LINE``);
the live GL objects after the last cycle equal those after the first report,
and resident memory is reported alongside.

    python -m glintview.soak.reload --saves 1000
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

REPORT_EVERY = 40  # saves between reports, at most (the viewer keeps its last 50 reload events)
SPECIAL_EVERY = 25  # cycles between a delete/restore and an include cycle
SHADER, INCLUDE, OTHER = "glints/smooth.glsl", "lib/beckmann.glsl", "lib/material.glsl"
ANCHOR = "beckmann_D(g.wm, g.alpha_g)"
BROKEN = "\nthis line is not glsl;\n"
WARM_FRACTION = 10  # the first tenth of the saves is the warm-up of the memory figure


@dataclass
class Save:
    file: str
    valid: bool
    what: str


def plan(saves: int, shaders: Path, special_every: int = SPECIAL_EVERY) -> tuple[list[dict], list[Save]]:
    """The script's actions and the saves it makes, in order (about ``saves`` of them)."""
    shader = (shaders / SHADER).read_text()
    include = (shaders / INCLUDE).read_text()
    other = (shaders / OTHER).read_text()
    assert ANCHOR in shader, f"{SHADER}: the soak edits {ANCHOR!r}: update ANCHOR"
    actions: list[dict] = [{"do": "wait_frames", "n": 3}]
    made: list[Save] = []

    def save(file, text, valid, what):
        actions.append({"do": "edit", "file": file, "text": text})
        actions.append({"do": "wait_reload", "timeout": 60})
        made.append(Save(file, valid, what))

    cycle, reported = 0, 0
    while len(made) < saves:
        factor = "0.75" if cycle % 2 else "1.0"
        save(SHADER, shader + BROKEN, False, "shader broken")
        save(SHADER, shader.replace(ANCHOR, f"{ANCHOR} * {factor}", 1), True, "shader valid")
        save(INCLUDE, include + BROKEN, False, "include broken")
        save(INCLUDE, include + f"\n// save of cycle {cycle}\nfloat soak_cycle() {{ return {cycle}.0; }}\n", True,
             "include valid")
        cycle += 1
        if cycle % special_every == 0:
            actions.append({"do": "delete", "file": INCLUDE})
            actions.append({"do": "wait_frames", "n": 5})  # the last good program keeps serving
            save(INCLUDE, include, True, "include restored after a delete")
            save(OTHER, other + f'\n#include "{INCLUDE}"\n', True, "material includes beckmann")
            save(INCLUDE, include + f'\n#include "{OTHER}"\n', False, "include cycle")
            save(INCLUDE, include, True, "include cycle removed")
            save(OTHER, other, True, "material restored")
        if len(made) - reported >= REPORT_EVERY - 9 or len(made) >= saves:  # a cycle adds up to 9 saves
            reported = len(made)
            actions.append({"do": "wait_frames", "n": 2})
            actions.append({"do": "report", "path": f"report-{len(made):05d}.json"})
    actions.append({"do": "quit"})
    return actions, made


@dataclass
class Result:
    saves: int
    seconds: float
    rc: int
    events: int
    mismatched: list = field(default_factory=list)  # saves whose rebuild outcome was not the save's
    unlocated: list = field(default_factory=list)  # failed rebuilds naming no file:line of the saved file
    resources: list = field(default_factory=list)  # (saves so far, rss_kb, gl objects total)
    stderr: str = ""
    details: list = field(default_factory=list)  # each report's "resources": memory by kind, heaps, Python's

    @property
    def ok(self) -> bool:
        gl = [r[2] for r in self.resources]
        return (self.rc == 0 and not self.mismatched and not self.unlocated and self.events == self.saves
                and bool(gl) and gl[0] == gl[-1])

    @property
    def rss_growth(self) -> float | None:
        """Resident memory after the last save over that after the first report, minus 1."""
        rss = [r[1] for r in self.resources if r[1]]
        return rss[-1] / rss[0] - 1.0 if len(rss) > 1 else None

    @property
    def warm_index(self) -> int:
        """The first report after the warm-up: a tenth of the saves (the first programs, caches, arenas)."""
        return next((i for i, r in enumerate(self.resources) if r[0] >= self.saves // WARM_FRACTION), 0)

    @property
    def rss_growth_warm(self) -> float | None:
        """Resident memory after the last save over that after the warm-up, minus 1."""
        rss = [r[1] for r in self.resources[self.warm_index:] if r[1]]
        return rss[-1] / rss[0] - 1.0 if len(rss) > 1 else None


def run(saves: int, size: str = "400x300", folder: str | Path | None = None, progress=None,
        special_every: int = SPECIAL_EVERY, plain_heap: bool = False) -> Result:
    """``plain_heap``: the viewer without its heap settings (glintview/viewer/app.py), to measure them."""
    xvfb = shutil.which("xvfb-run")
    if xvfb is None:
        raise RuntimeError("xvfb-run is not installed (Debian packages xvfb and xauth)")
    from glintview import paths

    with tempfile.TemporaryDirectory(dir=folder) as d:
        d = Path(d)
        shaders = d / "shaders"
        shutil.copytree(paths.shaders_root(), shaders)
        actions, made = plan(saves, shaders, special_every)
        (d / "script.json").write_text(json.dumps(actions))
        cmd = [xvfb, "-a", "-s", "-screen 0 1024x768x24", sys.executable, "-m", "glintview", "--debug", "view",
               "probe", "--size", size, "--panel-width", "200", "--render-scale", "0.5", "--no-continuous",
               "--set", "material.method=smooth", "--shaders", str(shaders), "--script", "script.json",
               "--timeout", str(max(120, 3 * len(made)))]
        t0 = time.perf_counter()
        env = {**os.environ, "GLINTVIEW_CACHE_DIR": str(d / "cache")}
        if plain_heap:
            env["GLINTVIEW_VIEWER_PLAIN_HEAP"] = "1"
        p = subprocess.Popen(cmd, cwd=d, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        while p.poll() is None:
            time.sleep(1.0)
            if progress is not None:
                n = len(list(d.glob("report-*.json")))
                progress(f"hot reload: {n} of {sum(a['do'] == 'report' for a in actions)} reports, {len(made)} saves, "
                         f"{time.perf_counter() - t0:.0f} s")
        out, err = p.communicate()
        seconds = time.perf_counter() - t0
        return _check(d, made, p.returncode, seconds, err)


def _check(d: Path, made: list[Save], rc: int, seconds: float, stderr: str) -> Result:
    events: dict[tuple, dict] = {}
    resources = []
    details = []
    edits = []
    for f in sorted(d.glob("report-*.json")):
        rep = json.loads(f.read_text())
        for e in rep["reloads"]:
            if "glints/smooth.glsl" in e["program"]:
                events[(e["when"], e["program"])] = e
        edits += rep.get("script_edits") or []  # each report holds the edits since the previous one
        res = rep.get("resources") or {}
        resources.append((int(f.stem.split("-")[1]), res.get("rss_kb"), (res.get("gl_objects") or {}).get("total")))
        details.append(res)
    ordered = sorted(events.values(), key=lambda e: e["when"])
    saves = [e for e in edits if e[2] == "edit"]
    r = Result(saves=len(made), seconds=seconds, rc=rc, events=len(ordered), resources=resources,
               stderr=stderr[-2000:], details=details)
    # each save's rebuilds: the events between it and the next save
    times = [e[0] for e in saves] + [float("inf")]
    for i, s in enumerate(made):
        if i >= len(saves):
            r.mismatched.append((i, s.what, "never saved"))
            continue
        mine = [e for e in ordered if times[i] <= e["when"] < times[i + 1]]
        if len(mine) != 1 or bool(mine[0]["ok"]) != s.valid:
            r.mismatched.append((i, s.what, [(e["ok"], (e["error"] or "")[:200]) for e in mine]))
        elif not s.valid and not re.search(rf"shaders/(?:{re.escape(s.file)}|{re.escape(OTHER)}):\d+",
                                           mine[0]["error"] or ""):
            r.unlocated.append((i, s.what, (mine[0]["error"] or "")[:300]))
    return r


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m glintview.soak.reload", description=__doc__.split("\n\n")[0])
    ap.add_argument("--saves", type=int, default=1000)
    ap.add_argument("--special-every", type=int, default=SPECIAL_EVERY)
    ap.add_argument("--plain-heap", action="store_true",
                    help="the viewer without gc.freeze and its glibc settings (to measure what they do)")
    args = ap.parse_args(argv)
    r = run(args.saves, progress=lambda s: print(s, file=sys.stderr), special_every=args.special_every,
            plain_heap=args.plain_heap)
    print(json.dumps({k: v for k, v in r.__dict__.items() if k not in ("stderr", "details")}, indent=1))
    for (n, rss, gl), d in zip(r.resources, r.details):
        m, py = d.get("malloc_kb") or {}, d.get("python") or {}
        print(f"saves {n}: rss {rss} KiB, GL {gl}, glibc in use {m.get('in_use')} free {m.get('free')} KiB, "
              f"Python blocks {py.get('blocks')}")
    print(f"resident memory {r.rss_growth} from the first report, {r.rss_growth_warm} after the warm-up")
    print(f"{r.saves} saves in {r.seconds:.0f} s: {r.events} rebuilds, {len(r.mismatched)} with the wrong outcome, "
          f"{len(r.unlocated)} failures without file:line; ok: {r.ok}")
    if r.rc:
        print(r.stderr, file=sys.stderr)
    return 0 if r.ok else 1


if __name__ == "__main__":
    sys.exit(main())
