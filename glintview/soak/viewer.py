"""The viewer soak: one scripted viewer run under Xvfb of slider drags, method switches, A/B toggles,
camera moves and preset saves, round after round.

Each round: three sliders moved (density, roughness, light elevation), one
slider dragged with real mouse events, the method switched (every method in
turn), the A/B split toggled (side B edited while it is on), the camera
orbited, panned, zoomed, dragged, reset or switched to a preset, and a
preset saved (and every tenth round loaded back). The viewer reports every
REPORT_EVERY rounds: resident memory, live GL objects, and its own CPU time
per frame (the Python and UI work outside GL, over its last 1000 frames).

Checked after the warm-up (every method on both sides, and the first fifth of the rounds): resident
memory and live GL objects grow under 1% from the first report after the
warm-up to the last, and no frame's CPU time is over 10 times the median.

    python -m glintview.soak.viewer --rounds 600
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

REPORT_EVERY = 5  # rounds
SLIDERS = ("material.density", "material.roughness", "light.elevation")


def plan(rounds: int, methods: list[str]) -> list[dict]:
    actions: list[dict] = [{"do": "wait_frames", "n": 3}]
    for r in range(rounds):
        for i, key in enumerate(SLIDERS):
            actions.append({"do": "slider", "key": key, "position": round((0.13 + 0.37 * r + 0.29 * i) % 1.0, 4)})
            actions.append({"do": "wait_frames", "n": 1})
        actions.append({"do": "drag", "key": "light.azimuth", "position": round((0.71 * r) % 1.0, 4)})
        actions.append({"do": "set", "key": "material.method", "value": methods[r % len(methods)]})
        on = r % 2 == 1
        actions.append({"do": "compare", "on": on})
        if on:
            actions.append({"do": "set", "key": "material.method", "value": methods[(r + 1) % len(methods)],
                            "side": "B"})
        move = r % 6
        actions.append([{"do": "orbit", "dx": 40, "dy": 5}, {"do": "pan", "dx": 10, "dy": -6},
                        {"do": "zoom", "steps": 1 if r % 12 < 6 else -1}, {"do": "reset"},
                        {"do": "camera", "preset": "grazing" if r % 12 < 6 else "isotropic"},
                        {"do": "drag_view", "dx": 30, "dy": 0, "frames": 4}][move])
        actions.append({"do": "save_preset", "path": f"presets/p{r % 4}.toml"})
        if r % 10 == 9:
            actions.append({"do": "load_preset", "path": f"presets/p{(r - 1) % 4}.toml"})
        actions.append({"do": "wait_frames", "n": 2})
        if (r + 1) % REPORT_EVERY == 0 or r + 1 == rounds:
            actions.append({"do": "wait_idle", "timeout": 120})
            actions.append({"do": "report", "path": f"report-{r + 1:05d}.json"})
    actions.append({"do": "quit"})
    return actions


@dataclass
class Result:
    rounds: int
    seconds: float
    rc: int
    warm_round: int
    rows: list = field(default_factory=list)  # (round, frame, rss_kb, gl objects, cpu median ms, cpu max ms)
    worst: list = field(default_factory=list)  # the slowest frames after the warm-up, with their actions
    frame_ms: list = field(default_factory=list)  # CPU ms of every frame after the warm-up (reports left out)
    stderr: str = ""

    def _warm(self):
        return [r for r in self.rows if r[0] >= self.warm_round] or self.rows[-1:]

    @property
    def rss_growth(self):
        w = self._warm()
        return w[-1][2] / w[0][2] - 1.0 if len(w) > 1 and w[0][2] else None

    @property
    def gl_growth(self):
        w = self._warm()
        return w[-1][3] / w[0][3] - 1.0 if len(w) > 1 and w[0][3] else None

    @property
    def median_ms(self):
        import statistics

        return statistics.median(self.frame_ms) if self.frame_ms else None

    @property
    def worst_frame_ratio(self):
        return max(self.frame_ms) / self.median_ms if self.frame_ms and self.median_ms else None

    @property
    def ok(self) -> bool:
        return (self.rc == 0 and self.rss_growth is not None and self.rss_growth < 0.01
                and self.gl_growth is not None and self.gl_growth < 0.01 and (self.worst_frame_ratio or 0) <= 10)


def run(rounds: int, folder=None, progress=None, size: str = "480x320", warm: int | None = None) -> Result:
    """``warm``: the rounds of the warm-up (default: every method on both sides, and a fifth of the run)."""
    xvfb = shutil.which("xvfb-run")
    if xvfb is None:
        raise RuntimeError("xvfb-run is not installed (Debian packages xvfb and xauth)")
    from glintview import paths
    from glintview.registry import catalog

    methods = catalog(paths.shaders_root()).method_names
    # warm-up: every method on both sides, and a fifth of the run (program variants a slider reaches, caches)
    warm = max(len(methods) * 2, rounds // 5) if warm is None else warm
    warm = -(-warm // REPORT_EVERY) * REPORT_EVERY
    with tempfile.TemporaryDirectory(dir=folder) as d:
        d = Path(d)
        (d / "presets").mkdir()
        (d / "script.json").write_text(json.dumps(plan(rounds, methods)))
        cmd = [xvfb, "-a", "-s", "-screen 0 1024x768x24", sys.executable, "-m", "glintview", "--debug", "view",
               "snow", "--size", size, "--panel-width", "220", "--render-scale", "0.5", "--no-continuous",
               "--script", "script.json", "--timeout", str(max(300, 20 * rounds))]
        t0 = time.perf_counter()
        p = subprocess.Popen(cmd, cwd=d, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        while p.poll() is None:
            time.sleep(2.0)
            if progress is not None:
                n = len(list(d.glob("report-*.json")))
                progress(f"viewer: {n * REPORT_EVERY} of {rounds} rounds, {time.perf_counter() - t0:.0f} s")
        _, err = p.communicate()
        res = Result(rounds, time.perf_counter() - t0, p.returncode, warm, stderr=err[-2000:])
        frames: dict[int, float] = {}
        log: list[str] = []
        for f in sorted(d.glob("report-*.json")):
            rep = json.loads(f.read_text())
            last = rep.get("cpu_ms_last") or []
            frames.update({rep["frame"] - len(last) + i: ms for i, ms in enumerate(last)})
            log = rep.get("script_log") or log
            rs = rep.get("resources") or {}
            cpu = (rep.get("cpu") or {}).get("cpu_ms") or {}
            res.rows.append((int(f.stem.split("-")[1]), rep.get("frame"), rs.get("rss_kb"),
                             (rs.get("gl_objects") or {}).get("total"), cpu.get("median"), cpu.get("max")))
        res.worst, res.frame_ms = worst_frames(frames, log, res.rows, warm)
        return res


def worst_frames(frames: dict[int, float], log: list[str], rows, warm: int, n: int = 8):
    """The slowest frames after the warm-up, (frame, ms, the script actions done in it), and the CPU times
    of every frame after the warm-up except those that wrote a report (the measurement itself)."""
    start = next((r[1] for r in rows if r[0] >= warm), 0) or 0
    done: dict[int, list[str]] = {}
    for line in log:
        head, _, what = line.partition(": ")
        if head.startswith("frame "):
            done.setdefault(int(head.split()[1]), []).append(what.replace(" done", ""))
    kept = {fr: ms for fr, ms in frames.items() if fr >= start and "report" not in done.get(fr, [])}
    late = sorted(((ms, fr) for fr, ms in kept.items()), reverse=True)[:n]
    return [(fr, round(ms, 2), done.get(fr, [])) for ms, fr in late], list(kept.values())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m glintview.soak.viewer", description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=100)
    args = ap.parse_args(argv)
    r = run(args.rounds, progress=lambda s: print(s, file=sys.stderr))
    for row in r.rows:
        print(row)
    for w in r.worst:
        print("slow frame", w)
    print(f"{r.rounds} rounds in {r.seconds:.0f} s, exit {r.rc}; after round {r.warm_round}: memory "
          f"{r.rss_growth}, GL objects {r.gl_growth}, worst frame / median {r.worst_frame_ratio} (median {r.median_ms} ms over {len(r.frame_ms)} frames); ok {r.ok}")
    if r.rc:
        print(r.stderr, file=sys.stderr)
    return 0 if r.ok else 1


if __name__ == "__main__":
    sys.exit(main())
