"""The render loop of a sequence: each frame of a motion, for each panel, composed, burnt, written.

Ctrl-C ends the loop between frames: the writer then finishes the file
with the frames rendered so far (a playable video), and the result says it
was interrupted. During the loop Ctrl-C only asks for the stop (a SIGINT
handler sets a flag the loop reads before each frame): a KeyboardInterrupt
raised wherever the signal lands was not safe. Inside the encoder's write
(imageio-ffmpeg's frame generator) it kills ffmpeg, and the video had no
index (no moov atom: unplayable, 1 run in 6 of tests/test_animate_cli.py's
Ctrl-C test); inside a finaliser it is swallowed, and the Ctrl-C was lost
(the whole sequence rendered, exit 0). Any other failure removes the
temporary output: nothing half-written is left where the user asked.
"""

from __future__ import annotations

import signal
import threading
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from glintview.animate import burn, panels as panels_mod
from glintview.animate.motion import CAMERA, Motion
from glintview.animate.panels import Panel
from glintview.scene import Scene


@dataclass
class Result:
    path: Path | None  # None: interrupted before the first frame, nothing written
    frames: int
    total: int
    interrupted: bool
    size: tuple[int, int] | None  # of the written frames
    padded: bool = False  # a row or column added for the video's pixel format
    ndf: list[np.ndarray] = field(default_factory=list)  # per panel (F, H, W): X = D~ / D_g, when asked for


def frame_scene(scene: Scene, step) -> tuple[Scene, str | None]:
    """``scene`` at one step of a motion, and the camera to render it with (None: the scene's choice)."""
    if step.changes:
        scene = scene.with_values(dict(step.changes))
    if step.camera is not None:
        scene = replace(scene, cameras={**scene.cameras, CAMERA: step.camera})
        return scene, CAMERA
    return scene, None


class StopRequest:
    """SIGINT sets ``requested`` while the context is open (in the main thread, unless SIGINT is ignored,
    as in a shell's background job); the previous handler is restored at its close."""

    def __init__(self):
        self.requested = False
        self._previous = None

    def _handle(self, signum, frame) -> None:
        self.requested = True

    def __enter__(self) -> StopRequest:
        if threading.current_thread() is threading.main_thread() and \
                signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
            self._previous = signal.signal(signal.SIGINT, self._handle)
        return self

    def __exit__(self, *exc) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)
            self._previous = None


def render_sequence(session, panels: list[Panel], motion: Motion, size: tuple[int, int], writer,
                    camera: str | None = None, layout: str = "side", counter: bool = False, progress=None,
                    ndf: bool = False) -> Result:
    """Render ``motion`` for every panel into ``writer``; ``ndf``: also keep each panel's X = D~ / D_g frames
    (the probe's measurement view, for the flicker map)."""
    from glintview.probe import ndf_ratio

    renderer = session.renderer
    names = [p.name for p in panels]
    kept: list[list[np.ndarray]] = [[] for _ in panels]
    interrupted = False
    done = 0
    try:
        try:
            with StopRequest() as stop:
                for i in range(motion.frames):
                    if stop.requested:
                        interrupted = True
                        break
                    step = motion.step(i)
                    ldr, hdr, xs = [], [], []
                    for p in panels:
                        scene, cam = frame_scene(p.scene, step)
                        renderer.render(scene, cam if cam else camera, size)
                        ldr.append(renderer.read_ldr())
                        if writer.needs_hdr:
                            hdr.append(renderer.read_hdr()[..., :3])
                        if ndf:
                            xs.append(ndf_ratio(session, scene, size[0]))
                    image = panels_mod.compose(panels_mod.named(ldr, names, layout), layout)
                    if counter:
                        image = burn.counter(image, i)
                    writer.add(image, panels_mod.compose(hdr, layout) if hdr else None)
                    for k, x in zip(kept, xs):
                        k.append(x)
                    done = i + 1
                    if progress is not None:
                        progress.update(done)
        except KeyboardInterrupt:  # where no handler could be set (not the main thread)
            interrupted = True
        finally:
            if progress is not None:
                progress.close()
        path = writer.finish()
    except BaseException:
        writer.abort()
        raise
    return Result(path=path, frames=done, total=motion.frames, interrupted=interrupted, size=writer.size,
                  padded=writer.padded, ndf=[np.stack(k) for k in kept if len(k) == done and done > 0])
