"""``make soak``: the long reliability runs of issue 14, and docs/reliability.md from their results.

    python -m glintview.soak [--fuzz-sets 10000] [--seed 1] [-o docs/reliability.md]

Parts built so far: the parameter fuzz (glintview/soak/fuzz.py), the kill
test of the atomic writer (glintview/soak/killwrite.py), the hot-reload
soak (glintview/soak/reload.py) and the viewer soak (glintview/soak/viewer.py),
both under Xvfb. Each part prints a
progress line; the summary table goes to the report with the command, the
date, the machine and its load.
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import shlex
import sys
import time
from pathlib import Path

from glintview.output import atomic_write_bytes

NOT_BUILT = [
    "limits: a render larger than the device can allocate exits 1 with a clear error (the viewer's window resized "
    "to 1x1 and back is tested: tests/test_viewer_resize.py)",
    "in the corpus of bad input (tests/bad_input/, 73 cases, run by make test): bad meshes and maps (they come with "
    "the issue \"Look development on real assets\", not landed) and unreadable files (the tests run as root, "
    "where permissions do not stop a read; a folder given as the scene file stands in)",
    "writes: .mp4/.webm videos and folders of frames are written under a temporary name and renamed (ffmpeg "
    "needs a named file), but a SIGKILL leaves that temporary behind, uncleaned; the kill test covers the "
    "atomic writer (renders, presets, bench, study, screenshots, reports)",
]


def machine() -> str:
    model = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = ""
    try:
        kb = int(Path("/proc/meminfo").read_text().split()[1])
        mem = f", {kb / 2**20:.0f} GiB of memory"
    except (OSError, ValueError, IndexError):
        pass
    return f"{os.cpu_count()} CPU cores ({model or platform.processor() or 'unknown'}){mem}, {platform.system()}"


def load() -> float:
    try:
        return os.getloadavg()[0]
    except OSError:
        return float("nan")


def progress(line: str) -> None:
    tty = sys.stderr.isatty()
    sys.stderr.write(("\r\x1b[K" if tty else "") + line + ("" if tty else "\n"))
    sys.stderr.flush()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m glintview.soak", description="make soak: issue 14's long runs")
    ap.add_argument("--fuzz-sets", type=int, default=10000)
    ap.add_argument("--fuzz-size", type=int, default=16)
    ap.add_argument("--kills", type=int, default=200, help="SIGKILLs of a process writing a large file")
    ap.add_argument("--reload-saves", type=int, default=1000, help="shader saves in one viewer process (0: skip)")
    ap.add_argument("--viewer-rounds", type=int, default=2400,
                    help="rounds of the scripted viewer run (2400: about 20 minutes on llvmpipe, 2 cores; 0: skip)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--failures", default="out/soak-fuzz-failures.jsonl")
    ap.add_argument("-o", "--output", default="docs/reliability.md")
    args = ap.parse_args(argv)
    line = "python -m glintview.soak " + shlex.join(sys.argv[1:] if argv is None else argv)
    command = f"`make soak` (`{line.strip()}`)" if os.environ.get("MAKELEVEL") else f"`{line.strip()}`"
    started = datetime.datetime.now(datetime.timezone.utc)
    load0 = load()
    rows: list[tuple[str, str, str, str, str]] = []  # part, what, figure, goal, met
    details: list[str] = []

    from glintview.session import Session
    from glintview.soak import fuzz

    Path(args.failures).parent.mkdir(parents=True, exist_ok=True)
    with Session() as s:
        renderer = s.ctx.info.get("GL_RENDERER", "unknown")
        f = fuzz.run(s, args.fuzz_sets, args.seed, (args.fuzz_size, args.fuzz_size), args.failures, progress)
    sm = f.summary
    rows.append(("fuzz", f"{sm.sets} random parameter sets, {args.fuzz_size}x{args.fuzz_size}, seed {args.seed}, "
                 f"{sm.params} parameters each", f"{sm.failed} failed ({sm.seconds:.0f} s)",
                 "0 non-finite, 0 negative", "yes" if sm.failed == 0 else "**no**"))
    details.append(fuzz_details(sm, args.failures))
    progress("")

    from glintview.soak import killwrite

    k = killwrite.soak(args.kills, progress=progress)
    steps = len(killwrite.STEPS)
    rows.append(("kill during write", f"{k.kills} SIGKILLs of a process writing a {k.megabytes:.0f} MB file over "
                 f"an existing one through the atomic writer: {steps} at steps of the writer, {k.kills - steps} at "
                 f"random times over 1.5 times a write ({1000 * k.write_s:.0f} ms)",
                 f"{k.bad} partial files ({k.old} old, {k.new} complete new); {k.left} temporaries left by a kill "
                 f"(killed between link and rename, or without O_TMPFILE), {k.left_after_next} after the next write",
                 "old or complete new file; no temporary left", "yes" if k.bad == 0 and k.left_after_next == 0
                 else "**no**"))
    progress("")

    if args.reload_saves:
        from glintview.soak import reload

        r = reload.run(args.reload_saves, progress=progress)
        progress("")
        growth = r.rss_growth
        rows.append(("hot reload", f"{r.saves} saves in one viewer under Xvfb: a method file and an included file, "
                     f"valid and broken in turn, deletes and restores, include cycles ({r.seconds:.0f} s)",
                     f"exit {r.rc}; {r.events} rebuilds; {len(r.mismatched)} with the wrong outcome; "
                     f"{len(r.unlocated)} failures without file:line; GL objects {r.resources[0][2] if r.resources else '?'}"
                     f" after the first report, {r.resources[-1][2] if r.resources else '?'} after the last; resident "
                     f"memory {'+' if (growth or 0) >= 0 else ''}{100 * (growth or 0):.1f}%",
                     "0 crashes, every save's outcome, file:line, GL objects and memory equal",
                     "yes" if r.ok and abs(growth or 0) < 0.01 else ("GL objects yes; memory **no**" if r.ok else "**no**")))
        details.append(reload_details(r))

    if args.viewer_rounds:
        from glintview.soak import viewer

        v = viewer.run(args.viewer_rounds, progress=progress)
        progress("")
        g, m, w = v.rss_growth, v.gl_growth, v.worst_frame_ratio
        rows.append(("viewer", f"{v.rounds} scripted rounds ({v.seconds / 60:.1f} minutes) of slider moves and drags, "
                     f"method switches, A/B toggles, camera moves and preset saves and loads, snow scene",
                     f"exit {v.rc}; after round {v.warm_round}: resident memory {_pct(g)}, live GL objects {_pct(m)}; "
                     f"slowest frame {_x(w)} the median CPU time ({_ms(v.median_ms)} ms)",
                     "memory and GL objects under +1%, no frame over 10x the median",
                     "yes" if v.ok else "**no**"))
        details.append(viewer_details(v))

    ended = datetime.datetime.now(datetime.timezone.utc)
    text = report(command, started, ended, machine(), renderer, load0, load(), rows, details)
    # make mutate's section (glintview/soak/mutate.py) is its own: kept as it is
    from glintview.soak import mutate

    try:
        kept = mutate.kept_section(Path(args.output).read_text(encoding="utf-8"))
    except OSError:
        kept = None
    if kept:
        text = mutate.splice(text, kept)
    atomic_write_bytes(args.output, text.encode("utf-8"))
    print(f"soak: done in {(ended - started).total_seconds():.0f} s; {args.output}")
    for r in rows:
        print(f"  {r[0]}: {r[2]} (goal: {r[3]}; met: {r[4].strip('*')})")
    return 0 if all(r[4] == "yes" for r in rows) else 1


def _pct(x) -> str:
    return "?" if x is None else f"{'+' if x >= 0 else ''}{100 * x:.1f}%"


def _x(x) -> str:
    return "?" if x is None else f"{x:.1f}x"


def _ms(x) -> str:
    return "?" if x is None else f"{x:.2f}"


def viewer_details(v) -> str:
    lines = ["### Viewer: per report", "",
             "| round | frame | resident memory (KiB) | live GL objects | CPU ms per frame, median | max (last 1000 frames) |",
             "| --- | --- | --- | --- | --- | --- |"]
    lines += [f"| {r[0]} | {r[1]} | {r[2]} | {r[3]} | {_ms(r[4])} | {_ms(r[5])} |" for r in v.rows]
    lines += ["", f"The slowest frames after the warm-up (round {v.warm_round}; frames that wrote a report, the "
              f"measurement itself, left out), with the script actions done in them:", ""]
    lines += [f"- frame {fr}: {ms} ms: {', '.join(acts) or '(no action)'}" for fr, ms, acts in v.worst]
    if v.rc:
        lines += ["", "The viewer's last output:", "", "```", v.stderr.strip()[-1500:], "```"]
    return "\n".join(lines) + "\n"


def reload_details(r) -> str:
    lines = ["### Hot reload: resources per report", "",
             "| saves so far | resident memory (KiB) | live GL objects |", "| --- | --- | --- |"]
    lines += [f"| {n} | {rss} | {gl} |" for n, rss, gl in r.resources]
    if r.mismatched or r.unlocated:
        lines += ["", "Saves with the wrong outcome or no file:line (first 10):", ""]
        lines += [f"- save {i} ({what}): {detail}" for i, what, detail in (r.mismatched + r.unlocated)[:10]]
    return "\n".join(lines) + "\n"


def fuzz_details(sm, failures: str) -> str:
    def table(title, d):
        lines = [f"| {title} | sets | failed |", "| --- | --- | --- |"]
        lines += [f"| {k} | {v[0]} | {v[1]} |" for k, v in sorted(d.items())]
        return "\n".join(lines)

    return "\n\n".join([
        "### Fuzz: what the sets covered",
        f"{sm.values_drawn} number values drawn, {sm.at_endpoint} of them ({100 * sm.at_endpoint / max(sm.values_drawn, 1):.0f}%) "
        f"at an endpoint of their range or next to one. Failing sets (none if the file is empty) are in "
        f"`{failures}`; `python -m glintview.soak.fuzz --replay {failures}` renders them again.",
        table("method", sm.by_method), table("view", sm.by_view), table("scene", sm.by_scene),
        table("light", sm.by_light),
    ]) + "\n"


def report(command, started, ended, machine_line, renderer, load0, load1, rows, details) -> str:
    secs = (ended - started).total_seconds()
    out = [
        "# Reliability at scale (issue 14): measured",
        "",
        "Generated by `make soak` (glintview/soak/); do not edit by hand: run it again.",
        "",
        f"- command: {command}",
        f"- date: {started:%Y-%m-%d %H:%M} UTC, {secs / 60:.1f} minutes",
        f"- machine: {machine_line}; OpenGL renderer: {renderer}",
        f"- load average (1 min): {load0:.2f} at the start, {load1:.2f} at the end",
        "",
        "| part | what | result | goal | met |",
        "| --- | --- | --- | --- | --- |",
    ]
    out += [f"| {' | '.join(r)} |" for r in rows]
    out += ["", *details, "", "## Not built yet", "",
            "These parts of issue 14 are not built yet, or not in full; `make soak` does not run them:", ""]
    out += [f"- {x}" for x in NOT_BUILT]
    out += ["", "In `make test`: tests/test_fuzz.py (300 sets, seed 14, and a planted bug the fuzz must catch "
            "and replay), tests/test_killwrite.py (a writer SIGKILLed at each step of the write and at random "
            "times; every writer goes through the atomic one), tests/test_soak_reload.py (about 50 saves), tests/test_soak_viewer.py (a short scripted viewer run), "
            "tests/test_bad_input.py (the corpus of bad input, tests/bad_input/cases.toml), tests/test_soak_mutate.py (the mutant list matches the code; the harness on a toy tree).", ""]
    return "\n".join(out)


if __name__ == "__main__":
    sys.exit(main())
