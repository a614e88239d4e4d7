"""The viewer soak: one scripted viewer run under Xvfb of slider drags, method switches, A/B toggles,
camera moves and preset saves, round after round.

Each round: three sliders moved (density, roughness, light elevation), one
slider dragged with real mouse events, the method switched (every method in
turn), the A/B split toggled (side B edited while it is on), the camera
orbited, panned, zoomed, dragged, reset or switched to a preset, and a
preset saved (and every tenth round loaded back). The viewer reports every
REPORT_EVERY rounds: resident memory, live GL objects, and its own CPU time
per frame (the Python and UI work outside GL, over its last 1000 frames).

Checked after the warm-up (every method on both sides, and the first fifth of the rounds, or of the
time): resident memory and live GL objects grow under 1% over the reports after the warm-up, by a line
through the means of each whole cycle of the script's reports (CYCLE rounds), its one-sided 95% bound
under 1% (glintview/soak/trend.py; a run too short for five whole cycles is judged by its first and
last reports at the same point of the cycle, which are printed beside the line for every run); and no
frame's CPU time is over 10 times the median beyond the few that the machine's own stalls make: a
probe process (glintview/soak/noise.py) times fixed work in its thread time beside the viewer and counts
its stalls long enough to lift a median frame over the line; the frames over the line, in the seconds the
frames measured, are set against the probe's stalls, in the seconds it measured over the same stretch,
and more frames than one rate for both gives 1% of the time fail the run (noise.frames_allowed, the exact
test for two Poisson counts).

A run by time (``minutes``; ``make soak``: 20) plans more rounds than it
can do and closes the viewer by SIGTERM when the time is up (the viewer
closes as by its window's close button, exit 0); its report is per period
(a minute) of the run. Each report also carries the collector's pauses per
frame (a slow frame is told from a collection), resident memory by mapping,
glibc's heaps and Python's objects (glintview/soak/live.py).

    python -m glintview.soak.viewer --rounds 600
    python -m glintview.soak.viewer --minutes 20
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

REPORT_EVERY = 5  # rounds
SLIDERS = ("material.density", "material.roughness")
# The light moves between LIGHT_STOPS positions (elevation and azimuth together), as a user's light comes
# back to where it was: the snow scene's sky is made per sun direction and cached on disk (a few MB
# each, glintview/environment/cache.py), so a light at a new place every round would write a new file
# every round (the soak's own cache folder: docs/reliability.md).
LIGHT_STOPS = 6  # with the scene's own light, 7 skies: within the 8 the cache keeps in memory and the GPU keeps
# The script's cycle: its choices that change what the viewer shows come back to where they were every
# CYCLE rounds (the light's stop every 2 * LIGHT_STOPS rounds, the A/B split every 2, the camera's moves
# every 12, the presets every 4 and 10). Memory is judged by a line through the means of whole cycles of
# reports (each visits every state equally often: glintview/soak/trend.py), and two reports at the same
# point of it are printed beside. The reports (every REPORT_EVERY rounds) find the A/B split on at every
# other one, and resident memory then read about 6 MB higher (300 against 294 MB, rounds 100 to 200 of
# `--rounds 1150` at commit 08b402e): what holds it is not known (both sides share one set of render
# targets, glintview/viewer/compare.py), but first and last reports in different states measured that
# swing, not growth. Left out: the method in turn (every program is made in the warm-up) and the
# sliders' positions (values, no memory).
CYCLE = math.lcm(2 * LIGHT_STOPS, 2, 12, 4, 10)


def plan(rounds: int, methods: list[str]) -> list[dict]:
    """The script: each round's user actions, one a frame (a hand clicks or drags one thing at a time; a
    frame that did seven actions at once measured 7 to 8 times the median frame, a pace no user reaches),
    and a report every REPORT_EVERY rounds."""
    actions: list[dict] = [{"do": "wait_frames", "n": 3}]
    for r in range(rounds):
        user: list[dict] = []
        for i, key in enumerate(SLIDERS):
            user.append({"do": "slider", "key": key, "position": round((0.13 + 0.37 * r + 0.29 * i) % 1.0, 4)})
        # a new position every other round, all LIGHT_STOPS in turn (``(r * 3) % 6``, the former formula,
        # visited two); their skies fit the renderer's GPU cache (Renderer.MAX_ENVIRONMENTS)
        stop = (r // 2) % LIGHT_STOPS
        user.append({"do": "slider", "key": "light.elevation", "position": round((stop + 0.5) / LIGHT_STOPS, 4)})
        user.append({"do": "slider", "key": "light.azimuth", "position": round((stop + 0.25) / LIGHT_STOPS, 4)})
        user.append({"do": "drag", "key": "material.density", "position": round((0.71 * r) % 1.0, 4)})
        user.append({"do": "set", "key": "material.method", "value": methods[r % len(methods)]})
        on = r % 2 == 1
        user.append({"do": "compare", "on": on})
        if on:
            user.append({"do": "set", "key": "material.method", "value": methods[(r + 1) % len(methods)],
                         "side": "B"})
        move = r % 6
        user.append([{"do": "orbit", "dx": 40, "dy": 5}, {"do": "pan", "dx": 10, "dy": -6},
                     {"do": "zoom", "steps": 1 if r % 12 < 6 else -1}, {"do": "reset"},
                     {"do": "camera", "preset": "grazing" if r % 12 < 6 else "isotropic"},
                     {"do": "drag_view", "dx": 30, "dy": 0, "frames": 4}][move])
        user.append({"do": "save_preset", "path": f"presets/p{r % 4}.toml"})
        if r % 10 == 9:
            user.append({"do": "load_preset", "path": f"presets/p{(r - 1) % 4}.toml"})
        for a in user:
            actions += [a, {"do": "wait_frames", "n": 1}]
        actions.append({"do": "wait_frames", "n": 1})
        if (r + 1) % REPORT_EVERY == 0 or r + 1 == rounds:
            actions.append({"do": "wait_idle", "timeout": 120})
            actions.append({"do": "report", "path": f"report-{r + 1:05d}.json"})
    actions.append({"do": "quit"})
    return actions


@dataclass
class Result:
    rounds: int  # rounds done (the last report's)
    seconds: float
    rc: int
    warm_round: int
    rows: list = field(default_factory=list)  # (round, frame, rss_kb, gl objects, cpu median ms, cpu max ms, seconds)
    # the slowest frames after the warm-up by the thread's CPU time and by the wall clock:
    # (frame, wall ms, thread CPU ms, the collector's ms, actions)
    worst: list = field(default_factory=list)
    worst_wall: list = field(default_factory=list)
    frame_ms: list = field(default_factory=list)  # thread CPU ms of every frame after the warm-up (reports left out)
    wall_ms: list = field(default_factory=list)  # the same frames' spans by the wall clock
    stderr: str = ""
    planned: int = 0  # rounds in the script
    minutes: float | None = None  # the run's length by time, if it was one
    stopped: bool = False  # ended by SIGTERM at the time limit (not by the script's end)
    details: list = field(default_factory=list)  # each report's resources (memory by mapping, heaps, Python's)
    gc: dict = field(default_factory=dict)  # the collector's pauses over the whole run (the last report)
    gc_in_slow: float = 0.0  # of the frames over 10x the median after the warm-up, the share a collection was in
    cache_kb: int = 0  # the run's cache folder at its end
    phases: dict = field(default_factory=dict)  # frame -> the thread's ms by phase, for each report's slowest
    probe: object = None  # the machine's stalls over the run (glintview/soak/noise.py), if it ran
    mono0: float = 0.0  # the run's start on CLOCK_MONOTONIC (the probe's clock); rows' seconds count from it
    # the panel's parts after the warm-up, by name: frames drawn, thread ms in all, slowest ms (Panel.take_totals)
    panel_parts: dict = field(default_factory=dict)

    def costliest_parts(self, n: int = 6) -> list[tuple[str, float, float, int]]:
        """The panel's ``n`` parts that took the most thread time after the warm-up: (name, mean ms per frame
        drawn, slowest ms, frames drawn), the costliest first."""
        rows = [(name, t["ms"] / t["frames"], t["max_ms"], t["frames"]) for name, t in self.panel_parts.items()
                if t["frames"]]
        return sorted(rows, key=lambda r: r[1] * r[3], reverse=True)[:n]

    def _warm(self):
        return [r for r in self.rows if r[0] >= self.warm_round] or self.rows[-1:]

    def compared(self):
        """The first and the last report after the warm-up at the same point of the script's cycle (CYCLE
        rounds), so that both find the viewer in the same state; where fewer than two reports after the
        warm-up fall on that point (a run under about two cycles past it), the first and the last report
        after the warm-up, whatever their states."""
        w = self._warm()
        same = [r for r in w if r[0] % CYCLE == 0]
        if len(same) > 1:
            return same[0], same[-1]
        return (w[0], w[-1]) if len(w) > 1 else None

    def _growth(self, column: int, rows=None):
        pair = rows or self.compared()
        if not pair or not pair[0][column] or pair[1][column] is None:
            return None
        return pair[1][column] / pair[0][column] - 1.0

    def trend(self, column: int):
        """The growth of a column over the reports after the warm-up by a line through the means of each
        whole CYCLE of them (glintview/soak/trend.py), or None for a run too short for one."""
        from glintview.soak import trend

        w, labels = self._cycle_rows(column)
        return trend.fit([r[6] for r in w], [float(r[column]) for r in w], CYCLE // REPORT_EVERY, labels=labels)

    def _cycle_rows(self, column: int):
        """The reports after the warm-up with a value in ``column``, on the report stride, and each one's cycle
        by its round (rounds CYCLE * k + 1 to CYCLE * (k + 1)): a cycle missing a report, or the warm-up's
        part of one, is no block (trend.fit keeps those of CYCLE // REPORT_EVERY reports)."""
        w = [r for r in self._warm() if r[column] is not None and r[0] % REPORT_EVERY == 0]
        return w, [(r[0] - 1) // CYCLE for r in w]

    def whole_cycles(self, column: int) -> int:
        """The cycles after the warm-up with every report's value in ``column``: the line's points."""
        from glintview.soak import trend

        return len(trend.whole_blocks(self._cycle_rows(column)[1], CYCLE // REPORT_EVERY))

    @property
    def rss_trend(self):
        return self.trend(2)

    @property
    def gl_trend(self):
        return self.trend(3)

    def _flat(self, trend, growth) -> bool:
        """Growth under 1%: by the fitted line's upper bound where the run is long enough for one, else
        (a short run) by the compared reports."""
        if trend is not None:
            return trend.upper < 0.01
        return growth is not None and growth < 0.01

    @property
    def memory_ok(self) -> bool:
        return self._flat(self.rss_trend, self.rss_growth)

    @property
    def gl_ok(self) -> bool:
        return self._flat(self.gl_trend, self.gl_growth)

    @property
    def rss_growth(self):
        """Resident memory from the first to the last compared report (``compared``)."""
        return self._growth(2)

    @property
    def gl_growth(self):
        return self._growth(3)

    @property
    def rss_growth_any(self):
        """Resident memory from the first report after the warm-up to the last, whatever their point of the
        cycle: what the A/B split's second image (on at every other report) adds or not."""
        w = self._warm()
        return self._growth(2, (w[0], w[-1])) if len(w) > 1 else None

    @property
    def rss_range(self):
        """The least and most resident memory (KiB) over the reports after the warm-up."""
        values = [r[2] for r in self._warm() if r[2]]
        return (min(values), max(values)) if values else None

    @property
    def median_ms(self):
        """The median frame's CPU time (the viewer thread's, outside GL work)."""
        import statistics

        return statistics.median(self.frame_ms) if self.frame_ms else None

    @property
    def worst_frame_ratio(self):
        return max(self.frame_ms) / self.median_ms if self.frame_ms and self.median_ms else None

    @property
    def median_wall_ms(self):
        import statistics

        return statistics.median(self.wall_ms) if self.wall_ms else None

    @property
    def worst_wall_ratio(self):
        return max(self.wall_ms) / self.median_wall_ms if self.wall_ms and self.median_wall_ms else None

    @property
    def slow_frames(self) -> int:
        """Frames after the warm-up over SLOW times the median CPU time."""
        m = self.median_ms
        return sum(1 for ms in self.frame_ms if ms > SLOW * m) if m else 0

    @property
    def judged(self) -> tuple[float, float]:
        """The stretch the frames judged come from, on CLOCK_MONOTONIC: from the warm-up's last report (the
        first report at or after ``warm_round``, or the run's start where none is, as ``worst_frames``
        takes it) to the last report (the frames after it are in no report). The probe's stalls are
        counted over the same stretch."""
        row = next((r for r in self.rows if r[0] >= self.warm_round), None)
        return self.mono0 + (row[6] if row else 0.0), self.mono0 + (self.rows[-1][6] if self.rows else 0.0)

    def _probe_judgement(self) -> tuple[str | None, tuple[int, float] | None]:
        """(why the probe explains no frame, None) or (None, (its stalls longer than (SLOW - 1) median frames
        over the judged stretch, the seconds it measured then)). (SLOW - 1) medians is what lifts a median
        frame over the line; a frame doing more work needs less, so this undercounts and the judgement errs
        strict. The probe explains nothing if it did not run, if there are no frames, or if it did not sample
        the whole stretch (noise.covers) or measured no work in it."""
        from glintview.soak import noise

        if self.probe is None:
            return "the machine's probe did not run", None
        m = self.median_ms
        if not m:
            return "no frames to judge after the warm-up", None
        since, until = self.judged
        if not noise.covers(self.probe, since, until):
            return "the machine's probe did not sample the whole stretch judged", None
        k, measured_s = noise.stalls(self.probe, (SLOW - 1) * m, since, until)
        if measured_s <= 0:
            return "the machine's probe measured no work in the stretch judged", None
        return None, (k, measured_s)

    @property
    def probe_problem(self) -> str | None:
        return self._probe_judgement()[0]

    def _stalls(self) -> tuple[int, float] | None:
        return self._probe_judgement()[1]

    def tail(self, excess_ms=(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0)) -> list[tuple[float, int, int, float]]:
        """The frames' excess over their median against the probe's stalls, threshold by threshold, over the
        judged stretch: (excess ms, frames over it, the probe's stalls over it, the chance of that many frames
        or more beside those stalls at one rate). Where the frames' own work or hitches add to the machine's,
        the frames' count runs ahead of the probe's and the chance is small; where the machine's stalls
        alone make them, the two counts keep their share of the measured time. [] where the probe explains
        nothing (``probe_problem``)."""
        from glintview.soak import noise

        if self._stalls() is None:
            return []
        since, until = self.judged
        q = self.frames_share
        excess = np.asarray(self.frame_ms) - self.median_ms
        out = []
        for x in excess_ms:
            kf = int(np.count_nonzero(excess > x))
            kp = noise.stalls(self.probe, x, since, until)[0]
            out.append((x, kf, kp, noise.binomial_tail(kf, kf + kp, q)))
        return out

    @property
    def frames_s(self) -> float:
        """The seconds of CPU time the judged frames measured."""
        return sum(self.frame_ms) / 1e3

    @property
    def frames_share(self) -> float | None:
        """The frames' share of the time measured by the frames and the probe together: a frame's chance of
        being the one of two events at one rate (noise.frames_allowed). None where the probe explains nothing."""
        s = self._stalls()
        return None if s is None else self.frames_s / (self.frames_s + s[1])

    @property
    def machine_stalls(self) -> int | None:
        s = self._stalls()
        return None if s is None else s[0]

    @property
    def probe_s(self) -> float | None:
        s = self._stalls()
        return None if s is None else s[1]

    @property
    def machine_rate(self) -> float | None:
        """The probe's stalls longer than (SLOW - 1) median frames, per second of its measured time."""
        s = self._stalls()
        return None if s is None else s[0] / s[1]

    @property
    def machine_expected(self) -> float | None:
        """The frames over the line the machine's stalls make at the probe's rate: that rate times the
        seconds the frames measured (the estimate; the judgement, ``slow_allowed``, also counts its error)."""
        rate = self.machine_rate
        return None if rate is None else rate * self.frames_s

    @property
    def slow_allowed(self) -> int:
        """The most frames over the line the machine explains: more, beside the probe's stalls over the same
        stretch, would come from one rate less than 1% of the time (noise.frames_allowed); 0 without a probe
        that sampled the stretch."""
        from glintview.soak import noise

        s = self._stalls()
        return 0 if s is None else noise.frames_allowed(s[0], self.frames_s, s[1])

    @property
    def frames_ok(self) -> bool:
        """No frame over SLOW times the median CPU time, beyond the few the machine's stalls explain."""
        return (self.worst_frame_ratio or 0) <= SLOW or self.slow_frames <= self.slow_allowed

    @property
    def ok(self) -> bool:
        return self.rc == 0 and self.memory_ok and self.gl_ok and self.frames_ok

    def machine_near(self, frame: int) -> dict | None:
        """The probe around a frame of ``phases``: its slowest fixed work within 10 ms of the frame, and the
        share of its samples over 4x its median within a second (the machine's congestion then)."""
        ph = self.phases.get(frame)
        if self.probe is None or not ph or not ph.get("start"):
            return None
        t = ph["start"]
        length = max(ph.get("end", 0.0) - t, ph["ms"] / 1e3)  # the frame's span by the clock, GL work included
        near = self.probe.at(t, length, margin_s=0.010)
        return {**near, "busy": self.probe.busy_share(t - 1.0, t + length + 1.0)}

    def machine_busy(self, lo_s: float, hi_s: float) -> float | None:
        """The probe's share of samples over 4x its median between two of the rows' seconds."""
        if self.probe is None:
            return None
        return self.probe.busy_share(self.mono0 + lo_s, self.mono0 + hi_s)

    def periods(self, every_s: float = 60.0) -> list:
        """The rows at the end of each period of ``every_s`` seconds (and the last row)."""
        out, mark = [], every_s
        for i, r in enumerate(self.rows):
            if r[6] >= mark or i == len(self.rows) - 1:
                out.append((i, r))
                while mark <= r[6]:
                    mark += every_s
        return out


SLOW = 10.0  # the goal: no frame over this many times the median CPU time
ROUNDS_PER_MINUTE = 400  # a run by time plans this many rounds a minute (llvmpipe, 2 cores: about 175 done)


def _children(pid: int) -> list[int]:
    try:
        with open(f"/proc/{pid}/task/{pid}/children", encoding="ascii") as f:
            return [int(x) for x in f.read().split()]
    except OSError:
        return []


def _stop(probe: subprocess.Popen) -> None:
    """SIGTERM: the probe writes what it measured and ends; killed if it does not within a minute."""
    import signal

    if probe.poll() is None:
        probe.send_signal(signal.SIGTERM)
    try:
        probe.wait(timeout=60)
    except subprocess.TimeoutExpired:
        probe.kill()
        probe.wait()


def viewer_pid(root: int) -> int | None:
    """The viewer's own process under xvfb-run (whose child runs it): the descendant running glintview."""
    todo = [root]
    while todo:
        pid = todo.pop()
        try:
            cmd = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
        except OSError:
            cmd = []
        # the interpreter running ``-m glintview ... view`` (xvfb-run's own shell has the same arguments)
        if cmd and Path(os.fsdecode(cmd[0])).name.startswith("python") and b"glintview" in cmd and b"view" in cmd:
            return pid
        todo += _children(pid)
    return None


def run(rounds: int, folder=None, progress=None, size: str = "480x320", warm: int | None = None,
        minutes: float | None = None, plain_heap: bool = False) -> Result:
    """``rounds`` of the script, or with ``minutes`` a run of that length (the script planned long enough,
    the viewer closed by SIGTERM when the time is up; ``rounds`` then only sets the least planned).
    ``warm``: the rounds of the warm-up (default: every method on both sides, and a fifth of the run,
    by rounds or, with ``minutes``, by time). ``plain_heap``: the viewer without its heap settings
    (glintview/viewer/app.py), to measure what they do."""
    import os
    import signal

    xvfb = shutil.which("xvfb-run")
    if xvfb is None:
        raise RuntimeError("xvfb-run is not installed (Debian packages xvfb and xauth)")
    from glintview import paths
    from glintview.registry import catalog

    methods = catalog(paths.shaders_root()).method_names
    planned = max(rounds, int(ROUNDS_PER_MINUTE * minutes)) if minutes else rounds
    limit_s = 60.0 * minutes if minutes else None
    with tempfile.TemporaryDirectory(dir=folder) as d:
        d = Path(d)
        (d / "presets").mkdir()
        (d / "script.json").write_text(json.dumps(plan(planned, methods)))
        timeout = max(300, 20 * planned) if not minutes else int(limit_s + 600)
        cmd = [xvfb, "-a", "-s", "-screen 0 1024x768x24", sys.executable, "-m", "glintview", "--debug", "view",
               "snow", "--size", size, "--panel-width", "220", "--render-scale", "0.5", "--no-continuous",
               "--script", "script.json", "--timeout", str(timeout)]
        # the machine's stalls, measured beside the viewer by fixed work timed the same way
        probe_file = d / "noise.npz"
        probe = subprocess.Popen([sys.executable, "-m", "glintview.soak.noise", "--seconds", str(timeout + 60),
                                  "-o", str(probe_file), "--quiet"], stdout=subprocess.DEVNULL,
                                 stderr=subprocess.DEVNULL)
        try:
            t0, wall0, mono0 = time.perf_counter(), time.time(), time.monotonic()
            # the run's own cache folder (skies, method textures): made in the warm-up, gone with the run
            env = {**os.environ, "GLINTVIEW_CACHE_DIR": str(d / "cache")}
            if plain_heap:
                env["GLINTVIEW_VIEWER_PLAIN_HEAP"] = "1"
            p = subprocess.Popen(cmd, cwd=d, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
            # drain the pipes as the run goes (a long run's output must not fill them and stall the viewer)
            import threading

            outs: dict[str, str] = {}
            readers = [threading.Thread(target=lambda k, f: outs.__setitem__(k, f.read()), args=(k, f), daemon=True)
                       for k, f in (("out", p.stdout), ("err", p.stderr))]
            for t in readers:
                t.start()
            stopped = False
            while p.poll() is None:
                time.sleep(2.0)
                elapsed = time.perf_counter() - t0
                if limit_s is not None and elapsed >= limit_s and not stopped:
                    pid = viewer_pid(p.pid)
                    if pid is not None:
                        try:
                            os.kill(pid, signal.SIGTERM)  # the viewer closes as by its window's close button
                        except ProcessLookupError:
                            pass  # it ended on its own in between
                        stopped = True
                if progress is not None:
                    n = len(list(d.glob("report-*.json")))
                    progress(f"viewer: {n * REPORT_EVERY} of {planned if not minutes else '(by time)'} rounds, "
                             f"{elapsed:.0f} s" + (f" of {limit_s:.0f}" if limit_s else ""))
            for t in readers:
                t.join(timeout=30)
        finally:  # the probe ends with the viewer, whatever ended it
            _stop(probe)
        cache_kb = sum(f.stat().st_size for f in (d / "cache").rglob("*") if f.is_file()) // 1024 \
            if (d / "cache").exists() else 0
        err = outs.get("err", "")
        from glintview.soak import noise

        res = Result(0, time.perf_counter() - t0, p.returncode, 0, stderr=err[-2000:], planned=planned,
                     minutes=minutes, stopped=stopped, cache_kb=cache_kb,
                     probe=noise.Probe(probe_file) if probe_file.exists() else None, mono0=mono0)
        frames: dict[int, float] = {}
        threads: dict[int, float] = {}
        gcs: dict[int, float] = {}
        log: list[str] = []
        parts: list[tuple[int, dict]] = []  # (round, the panel's parts since the report before)
        for f in sorted(d.glob("report-*.json")):
            rep = json.loads(f.read_text())
            last = rep.get("cpu_ms_last") or []
            first = rep["frame"] - len(last)
            frames.update({first + i: ms for i, ms in enumerate(last)})
            q = rep.get("thread_ms_last") or []
            threads.update({rep["frame"] - len(q) + i: ms for i, ms in enumerate(q)})
            g = rep.get("gc_ms_last") or []
            gcs.update({rep["frame"] - len(g) + i: ms for i, ms in enumerate(g)})
            log += rep.get("script_log") or []  # each report holds the log since the previous one
            rs = rep.get("resources") or {}
            cpu = (rep.get("cpu") or {}).get("cpu_ms") or {}
            res.rows.append((int(f.stem.split("-")[1]), rep.get("frame"), rs.get("rss_kb"),
                             (rs.get("gl_objects") or {}).get("total"), cpu.get("median"), cpu.get("max"),
                             f.stat().st_mtime - wall0))
            res.details.append(rs)
            res.gc = rep.get("gc") or res.gc
            res.phases.update({x["frame"]: x for x in rep.get("slow_phases") or []})
            parts.append((res.rows[-1][0], rep.get("panel_parts") or {}))
        res.rounds = res.rows[-1][0] if res.rows else 0
        if warm is None:
            warm = max(len(methods) * 2, res.rounds // 5)
            if minutes:  # a fifth of the time
                warm = max(len(methods) * 2, next((r[0] for r in res.rows if r[6] >= limit_s / 5), warm))
        res.warm_round = -(-warm // REPORT_EVERY) * REPORT_EVERY
        res.panel_parts = add_parts(p for rnd, p in parts if rnd > res.warm_round)
        res.worst, kept = worst_frames(threads, log, res.rows, res.warm_round, gcs=gcs, walls=frames)
        res.worst_wall, _ = worst_frames(frames, log, res.rows, res.warm_round, gcs=gcs, walls=frames,
                                         threads=threads)
        res.frame_ms = [threads[fr] for fr in kept]
        res.wall_ms = [frames[fr] for fr in kept if fr in frames]
        median_wall = res.median_wall_ms  # once: a property that sorts every frame
        if res.wall_ms and median_wall:
            slow = [fr for fr in kept if frames.get(fr, 0) > 10 * median_wall]
            res.gc_in_slow = sum(1 for fr in slow if gcs.get(fr, 0) > 0) / len(slow) if slow else 0.0
        return res


def worst_frames(frames: dict[int, float], log: list[str], rows, warm: int, n: int = 8, gcs=None, walls=None,
                 threads=None):
    """The slowest frames by ``frames`` (ms per frame) after the warm-up, as (frame, wall ms, thread CPU ms,
    the collector's ms, the script actions done in it), and the frames after the warm-up except those that
    wrote a report (the measurement itself)."""
    gcs, walls, threads = gcs or {}, walls or {}, threads or frames
    start = next((r[1] for r in rows if r[0] >= warm), 0) or 0
    done: dict[int, list[str]] = {}
    for line in log:
        head, _, what = line.partition(": ")
        if head.startswith("frame "):
            done.setdefault(int(head.split()[1]), []).append(what.replace(" done", ""))
    kept = [fr for fr in sorted(frames) if fr >= start and "report" not in done.get(fr, [])]
    late = sorted(kept, key=lambda fr: frames[fr], reverse=True)[:n]
    return [(fr, round(walls.get(fr, frames[fr]), 2), round(threads.get(fr, frames[fr]), 2),
             round(gcs.get(fr, 0.0), 2), done.get(fr, [])) for fr in late], kept


def trims_text(r: Result) -> str:
    """glibc's free memory given back (glintview/viewer/app.py TRIM_EVERY_S) by the run's end: how often, at
    what cost ("" where the viewer did not trim)."""
    t = (r.details[-1] if r.details else {}).get("heap_trims")
    if not t:
        return ""
    return (f"the heap trimmed {t['count']} times ({t['ms']:.1f} ms of the viewer thread's time in all, the "
            f"longest {t['max_ms']:.2f} ms); ")


def add_parts(shares) -> dict:
    """The panel's parts of several reports added up (each report holds its share since the one before)."""
    out: dict[str, dict] = {}
    for share in shares:
        for name, t in share.items():
            o = out.setdefault(name, {"frames": 0, "ms": 0.0, "max_ms": 0.0})
            o["frames"] += t["frames"]
            o["ms"] += t["ms"]
            o["max_ms"] = max(o["max_ms"], t["max_ms"])
    return out


def main(argv=None) -> int:
    from glintview.soak import trend

    ap = argparse.ArgumentParser(prog="python -m glintview.soak.viewer", description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=100)
    ap.add_argument("--minutes", type=float, default=None, help="a run by time (the rounds then planned to fill it)")
    ap.add_argument("--plain-heap", action="store_true",
                    help="the viewer without gc.freeze and its glibc settings (to measure what they do)")
    args = ap.parse_args(argv)
    r = run(args.rounds, progress=lambda s: print(s, file=sys.stderr), minutes=args.minutes, plain_heap=args.plain_heap)
    last = None
    for row, detail in zip(r.rows, r.details):
        print(row)
        objects = (detail.get("gl_objects"), detail.get("held"))
        if objects != last:  # what the GL objects are, and what the caches hold, where either changed
            print("  GL objects", objects[0], "held", objects[1])
        last = objects
    for w in r.worst:
        print("slow frame", w, r.phases.get(w[0], {}))
    for w in r.worst_wall:
        print("slow frame by the wall clock", w)
    print("the panel's costliest parts after the warm-up (mean ms per frame drawn, slowest ms, frames):",
          "; ".join(f"{name} {mean:.3f}, {top:.2f}, {n}" for name, mean, top, n in r.costliest_parts()))
    if trims_text(r):
        print(trims_text(r))
    print("gc", r.gc, "share of frames over 10x the median wall time with a collection in them", r.gc_in_slow)
    if r.probe_problem is not None:
        print(f"machine: {r.probe_problem}")
    else:
        print(f"machine: fixed work slowest {r.probe.worst_ratio:.1f}x its median ({r.probe.median:.3f} ms); "
              f"{r.slow_frames} frames over {SLOW:g}x the median in {r.frames_s:.1f} s, {r.machine_stalls} stalls "
              f"as long in the probe's {r.probe_s:.1f} s ({r.machine_expected:.2f} frames expected), "
              f"{r.slow_allowed} allowed")
        for x, kf, kp, pv in r.tail():
            print(f"  excess over {x:g} ms: {kf} frames ({kf / r.frames_s:.3f}/s), {kp} of the probe's stalls "
                  f"({kp / r.probe_s:.3f}/s), chance at one rate {pv:.2g}")
    for name, t in (("memory", r.rss_trend), ("GL objects", r.gl_trend)):
        if t is not None:  # the line the judgement rests on (glintview/soak/trend.py)
            print(f"{name}: {trend.describe(t)}; points " + ", ".join(f"({x:.0f} s, {y:.0f})" for x, y in t.points))
    print(f"{r.rounds} rounds in {r.seconds:.0f} s, exit {r.rc}; after round {r.warm_round}: memory "
          f"{r.rss_growth}, GL objects {r.gl_growth}, worst frame / median {r.worst_frame_ratio} (median {r.median_ms} ms "
          f"over {len(r.frame_ms)} frames; wall clock {r.worst_wall_ratio}, median {r.median_wall_ms}); ok {r.ok}")
    if r.rc:
        print(r.stderr, file=sys.stderr)
    return 0 if r.ok else 1


if __name__ == "__main__":
    sys.exit(main())
