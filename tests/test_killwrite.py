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


# The video and folder-of-frames writers cannot go through the atomic writer (ffmpeg writes a named file;
# a folder is many files): they write under a temporary name beside the target (glintview.output.temp_prefix)
# and rename it into place. A SIGKILL leaves that temporary; the next write to the same target removes it.
SEQUENCE_WRITER = """
import sys
from pathlib import Path

import numpy as np

from glintview.animate.encode import open_writer

w = open_writer(Path(sys.argv[1]), 10.0)
for i in range(100000):
    w.add(np.full((64, 64, 3), (7 * i) % 256, np.uint8))
    if i == 5:
        print("writing", flush=True)
"""


def _killed_mid_sequence(target: Path) -> None:
    import signal
    import subprocess
    import sys

    p = subprocess.Popen([sys.executable, "-c", SEQUENCE_WRITER, str(target)], stdout=subprocess.PIPE, text=True,
                         cwd=REPO)
    assert p.stdout.readline().strip() == "writing"
    p.send_signal(signal.SIGKILL)
    p.wait(timeout=30)


def _finish_one(target: Path) -> None:
    import numpy as np

    from glintview.animate.encode import open_writer

    w = open_writer(target, 10.0)
    for i in range(3):
        w.add(np.full((16, 16, 3), 40 * i, np.uint8))
    assert w.finish() == target


@pytest.mark.parametrize("name", ["clip.mp4", "frames"])
def test_a_killed_sequence_leaves_the_old_output_and_the_next_write_clears_its_temporary(tmp_path, name):
    import time

    target = tmp_path / name
    _finish_one(target)
    before = {p.name: p.read_bytes() for p in ([target] if target.is_file() else sorted(target.iterdir()))}
    _killed_mid_sequence(target)
    after = {p.name: p.read_bytes() for p in ([target] if target.is_file() else sorted(target.iterdir()))}
    assert after == before, "the old output must be untouched by a killed writer"
    left = [p for p in tmp_path.iterdir() if p.name != name]
    assert len(left) == 1 and left[0].name.startswith(f".{name}."), left  # its temporary, named by its pid
    time.sleep(0.5)  # a video's ffmpeg, orphaned, finishes the file it was given
    _finish_one(target)
    assert sorted(p.name for p in tmp_path.iterdir()) == [name], "the next write must clear the temporary"


def test_only_a_dead_writers_own_temporaries_are_removed(tmp_path):
    import subprocess
    import sys

    from glintview import output

    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                          text=True).stdout.strip()  # a pid whose process has ended
    target = tmp_path / "take"
    mine = tmp_path / f".take.{dead}.ab12cd34.tmp"  # a killed writer's temporary folder of "take"
    mine.mkdir()
    (mine / "0000.png").write_bytes(b"x")
    video = tmp_path / f".clip.mp4.{dead}.k3j_9a0z.tmp.mp4"  # a killed video writer's, ffmpeg's extension kept
    video.write_bytes(b"x")
    # another target's temporaries: "take.2"'s folder, written now by a live process (pid 1), looks like
    # ".take." + a dead pid "2" from "take"; a name of another shape; a user's own file
    other = tmp_path / ".take.2.1.ab12cd34.tmp"
    other.mkdir()
    odd = tmp_path / f".take.{dead}.notes.tmp"
    odd.write_bytes(b"mine")
    output.remove_stale_temporaries(target)
    output.remove_stale_temporaries(tmp_path / "clip.mp4")
    assert not mine.exists() and not video.exists()
    assert other.exists() and odd.exists()


def test_a_folder_of_frames_is_swapped_whole(tmp_path):
    import sys

    from glintview import output

    if sys.platform != "linux":
        pytest.skip("renameat2 is Linux's; elsewhere the folder is replaced by two renames")

    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    (a / "0000.png").write_bytes(b"new")
    (b / "0000.png").write_bytes(b"old")
    assert output.exchange(a, b)  # Linux: renameat2 RENAME_EXCHANGE (tmpfs and ext4 both have it)
    assert (b / "0000.png").read_bytes() == b"new" and (a / "0000.png").read_bytes() == b"old"
