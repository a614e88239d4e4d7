"""Writes that survive a kill: a process writing a large file over an existing one is SIGKILLed mid-write.

The writer is a child process (``python -m glintview.soak.killwrite --child``)
that writes ``megabytes`` of ``N`` through glintview.output.atomic_write_bytes
(the writer of every render output, preset, bench and study file) over a file
of ``O``. It is killed either at a random time during the write, or at a
named step of the writer (it kills itself there: STEPS). Afterwards the file
must be the old one or the complete new one, never a mixture or a short file;
a temporary file left in the folder is counted, and must be gone after the
next write to the same path.

    python -m glintview.soak.killwrite --kills 200
"""

from __future__ import annotations

import argparse
import os
import random
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

# the writer's steps at which the child kills itself (SIGKILL), by what it patches
STEPS = {
    "before-fsync": "os.fsync",  # every byte written, nothing flushed or named yet
    "before-link": "os.link",  # the unnamed file complete, before it gets a temporary name
    "before-rename": "os.replace",  # linked under the temporary name, not yet renamed over the file
    "fallback-before-fsync": "os.fsync",  # the same without O_TMPFILE (a named temporary from the start)
    "fallback-before-rename": "os.replace",
}


def child(path: str, megabytes: float, step: str | None) -> None:
    from glintview import output

    data = b"N" * int(megabytes * 2**20)
    if step is not None:
        if step.startswith("fallback-"):
            output._write_unnamed = lambda p, d: False
        module, name = STEPS[step].split(".")
        real = getattr(os, name)

        def die(*a, **k):
            os.kill(os.getpid(), signal.SIGKILL)
            return real(*a, **k)

        setattr(os, name, die)
    sys.stdout.write("ready\n")
    sys.stdout.flush()
    t0 = time.perf_counter()
    output.atomic_write_bytes(path, data)
    sys.stdout.write(f"done {time.perf_counter() - t0:.6f}\n")
    sys.stdout.flush()


def _spawn(path: Path, megabytes: float, step: str | None = None) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "glintview.soak.killwrite", "--child", str(path), "--megabytes", str(megabytes)]
    if step:
        cmd += ["--step", step]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True)


def leftovers(path: Path) -> list[Path]:
    return sorted(p for p in path.parent.iterdir() if p.name.startswith(f".{path.name}.") and p.name != path.name)


def state(path: Path, old_size: int, new_size: int) -> str:
    """``old``, ``new`` or ``bad`` (missing, short, or a mixture)."""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        return "bad"
    if len(data) == old_size and data.count(b"O") == old_size:
        return "old"
    if len(data) == new_size and data.count(b"N") == new_size:
        return "new"
    return "bad"


@dataclass
class Outcome:
    how: str  # a step name, or "random after X ms"
    state: str  # old, new, bad
    left: int  # temporary files left beside the file after the kill
    left_after_next: int  # ... after the next (complete) write to the same path
    killed: bool  # the child died of SIGKILL (not finished first)


def write_full(path: Path, megabytes: float) -> float:
    """One complete write; its duration in seconds (as the child measured it)."""
    p = _spawn(path, megabytes)
    out, _ = p.communicate(timeout=120)
    assert p.returncode == 0, out
    return float(out.split("done")[1])


def kill_once(folder: Path, megabytes: float, step: str | None = None, delay: float = 0.0,
              old_mb: float = 1.0) -> Outcome:
    """Put an old file of ``O`` in ``folder``, start a writer of ``N`` over it, kill it; what is left."""
    path = folder / "render.npy"
    for p in leftovers(path):
        p.unlink()
    old = b"O" * int(old_mb * 2**20)
    path.write_bytes(old)
    new_size = int(megabytes * 2**20)
    p = _spawn(path, megabytes, step)
    assert p.stdout.readline().strip() == "ready"
    if step is None:
        time.sleep(delay)
        p.send_signal(signal.SIGKILL)
    p.wait(timeout=120)
    p.stdout.close()
    killed = p.returncode == -signal.SIGKILL
    st = state(path, len(old), new_size)
    left = len(leftovers(path))
    # the next write to the same path clears what a killed writer left
    from glintview.output import atomic_write_bytes

    atomic_write_bytes(path, b"O")
    after = len(leftovers(path))
    how = step or f"random after {1000 * delay:.1f} ms"
    return Outcome(how, st, left, after, killed)


@dataclass
class SoakResult:
    kills: int
    megabytes: float
    write_s: float
    old: int
    new: int
    bad: int
    left: int
    left_after_next: int
    outcomes: list


def soak(kills: int, megabytes: float = 64.0, folder: str | Path | None = None, seed: int = 1,
         progress=None) -> SoakResult:
    """Each of STEPS once, then ``kills`` kills at random times over the write's duration."""
    import tempfile

    rng = random.Random(seed)
    with tempfile.TemporaryDirectory(dir=folder) as d:
        d = Path(d)
        write_s = write_full(d / "render.npy", megabytes)
        outcomes = [kill_once(d, megabytes, step) for step in STEPS]
        for i in range(kills):
            # the child prints "ready" just before the write: kill over 1.5 times the write's length
            outcomes.append(kill_once(d, megabytes, None, rng.uniform(0.0, 1.5 * write_s)))
            if progress is not None and ((i + 1) % 20 == 0 or i + 1 == kills):
                progress(f"kill during write: {i + 1}/{kills} kills, "
                         f"{sum(o.state == 'bad' for o in outcomes)} partial files")
    return SoakResult(
        kills=len(outcomes), megabytes=megabytes, write_s=write_s,
        old=sum(o.state == "old" for o in outcomes), new=sum(o.state == "new" for o in outcomes),
        bad=sum(o.state == "bad" for o in outcomes), left=sum(o.left for o in outcomes),
        left_after_next=sum(o.left_after_next for o in outcomes), outcomes=outcomes)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m glintview.soak.killwrite", description=__doc__.split("\n\n")[0])
    ap.add_argument("--child", metavar="PATH", help=argparse.SUPPRESS)
    ap.add_argument("--step", choices=sorted(STEPS), help=argparse.SUPPRESS)
    ap.add_argument("--megabytes", type=float, default=64.0)
    ap.add_argument("--kills", type=int, default=200)
    args = ap.parse_args(argv)
    if args.child:
        child(args.child, args.megabytes, args.step)
        return 0
    r = soak(args.kills, args.megabytes, progress=lambda s: print(s, file=sys.stderr))
    print(f"{r.kills} kills writing {r.megabytes:g} MB (a full write takes {1000 * r.write_s:.0f} ms): "
          f"{r.old} old, {r.new} new, {r.bad} partial; {r.left} temporaries left after a kill, "
          f"{r.left_after_next} after the next write")
    return 1 if r.bad or r.left_after_next else 0


if __name__ == "__main__":
    sys.exit(main())
