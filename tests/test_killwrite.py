"""Writes that survive a kill (issue 14): a writer SIGKILLed mid-write leaves the old file or the complete new one.

``make soak`` kills 200 writers at random times (glintview/soak/killwrite.py, docs/reliability.md).
"""

import re
from pathlib import Path

import pytest

from glintview.soak import killwrite

from conftest import REPO


@pytest.mark.parametrize("step", sorted(killwrite.STEPS))
def test_killed_at_a_step_of_the_writer_the_old_file_is_intact(tmp_path, step):
    o = killwrite.kill_once(tmp_path, 4.0, step)
    assert o.killed, "the writer finished before it was killed"
    assert o.state == "old", o
    # O_TMPFILE: nothing has a name before the link; after it, or without O_TMPFILE, one temporary (at most)
    assert o.left == (0 if step in ("before-fsync", "before-link") else 1), o
    assert o.left_after_next == 0, "the next write must clear a killed writer's temporary"


def test_killed_at_random_times_during_a_large_write(tmp_path):
    mb = 32.0
    write_s = killwrite.write_full(tmp_path / "render.npy", mb)
    outcomes = [killwrite.kill_once(tmp_path, mb, None, write_s * f) for f in (0.0, 0.2, 0.4, 0.6, 0.8, 1.0, 1.3)]
    assert [o.state for o in outcomes if o.state == "bad"] == [], outcomes
    assert sum(o.left_after_next for o in outcomes) == 0
    assert any(o.killed for o in outcomes)


# Every file glintview writes for a user goes through glintview.output.atomic_write_bytes. These write
# otherwise, each for a reason: scratch folders of their own (check, instructions, profile), the texture
# cache (its own temporary + rename), the video writer (ffmpeg writes a named temporary, renamed when done),
# the folder-of-frames writer (a temporary folder, renamed), and the viewer script's editor-like saves.
ALLOWED = {"output.py", "textures.py", "profile.py", "instructions.py", "commands/check.py", "animate/encode.py",
           "viewer/script.py"}
RAW = re.compile(r"\.write_text\(|\.write_bytes\(|open\([^)]*['\"][wa]b?['\"]|savefig\((?!buf)|np\.save\((?!buf|f,)"
                 r"|os\.replace\(|\.save\((?!buf)[^)]*format=")


def test_every_user_file_goes_through_the_atomic_writer():
    pkg = REPO / "glintview"
    raw = []
    for p in sorted(pkg.rglob("*.py")):
        rel = p.relative_to(pkg).as_posix()
        if rel in ALLOWED or rel.startswith("soak/"):
            continue
        for n, line in enumerate(p.read_text().splitlines(), 1):
            if RAW.search(line) and "devnull" not in line:
                raw.append(f"glintview/{rel}:{n}: {line.strip()}")
    assert raw == [], "writes that bypass glintview.output.atomic_write_bytes:\n" + "\n".join(raw)
