"""Recording what the viewer shows: the scene image, frame after frame, into a video or a folder of frames.

Shift+R (R alone resets the camera) or the panel's *record* button starts
and stops it; the panel shows the progress (frames, time, and time left when
a frame count is set). While recording, every viewer frame is rendered at
the viewport's full size (no reduced-resolution drag frames) and becomes one
frame of the output: the camera motion or the slider being dragged is
recorded as it happens, at the viewer's own frame rate, played back at
``fps``. The A/B split is recorded with its names burnt in. Saving is
glintview animate's (glintview/animate/encode.py): a temporary name renamed
into place, so closing the window, or Ctrl-C in the terminal, finishes the
file with the frames so far. No GL here; the viewer hands in the images.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from glintview.animate import burn, encode
from glintview.animate.progress import FrameProgress
from glintview.errors import BadInput

DEFAULT_FPS = 24.0


class Recorder:
    def __init__(self, scene_name: str):
        self.path_text = f"out/{scene_name}-recording.mp4"
        self.target = 0  # frames to record; 0: until stopped
        self.fps = DEFAULT_FPS
        self.writer = None
        self.progress: FrameProgress | None = None
        self.message: tuple[str, bool] | None = None  # (text, ok)
        self.last: Path | None = None  # the file the last recording wrote
        self._goal = 0  # the frame count of the recording under way (0: until stopped)

    @property
    def active(self) -> bool:
        return self.writer is not None

    def start(self, path: str | None = None, frames: int | None = None, fps: float | None = None) -> None:
        """Begin recording into ``path`` (default: the panel's); BadInput for a path that cannot be written."""
        text = path or self.path_text
        target = self.target if frames is None else int(frames)
        fps = float(fps or self.fps)
        if target < 0 or not 1.0 <= fps <= 240.0:
            raise BadInput(f"record: expected frames >= 0 and fps in [1, 240], got {target} and {fps:g}")
        p = Path(text)
        if p.parent == Path("out") and not p.parent.exists():
            p.parent.mkdir()
        out = encode.check_output(text)
        self.writer = encode.open_writer(out, fps, "png", target or None)
        self._goal = target
        self.progress = FrameProgress(target or None, enabled=False, label="recorded")
        self.message = (f"recording into {out}", True)

    def add(self, image: np.ndarray, labels: tuple[str, str] | None = None) -> None:
        """One frame (uint8 RGB, top row first); stops by itself at the target count or on a size change."""
        if not self.active:
            return
        if labels is not None:
            image = burn.label(burn.label(image, labels[0], "top-left"), labels[1], "top-right")
        h, w = image.shape[:2]
        if self.writer.size is not None and self.writer.size != (w, h):
            self.stop(f"the view changed size to {w}x{h}")
            return
        self.writer.add(image)
        self.progress.update(self.writer.frames)
        if self._goal and self.writer.frames >= self._goal:
            self.stop()

    def stop(self, why: str | None = None) -> Path | None:
        """Finish the file with the frames so far; returns it (None when no frame was recorded)."""
        if not self.active:
            return None
        writer, self.writer = self.writer, None
        n = writer.frames
        try:
            path = writer.finish()
        except Exception as e:  # an encoder failure must not end the viewer
            writer.abort()
            self.message = (f"recording failed: {type(e).__name__}: {e}", False)
            return None
        self.last = path
        stopped = f" (stopped: {why})" if why else ""
        if path is None:
            self.message = (f"nothing recorded{stopped}", False)
        else:
            w, h = writer.size
            self.message = (f"wrote {path} ({n} frames, {w}x{h}, {writer.fps:g} fps){stopped}", why is None)
        return path

    def toggle(self) -> None:
        if self.active:
            self.stop()
            return
        try:
            self.start()
        except BadInput as e:
            self.message = (str(e), False)

    def status(self) -> str:
        if self.active:
            return f"recording: {self.progress.line()}"
        return self.message[0] if self.message else "Shift+R or the button records the view"


def draw(viewer) -> None:
    """The panel's "Record" section."""
    from imgui_bundle import imgui

    r = viewer.recorder
    imgui.text("video (.mp4, .webm, .gif) or frames folder")
    imgui.set_next_item_width(-1)
    _, r.path_text = imgui.input_text("##record_path", r.path_text)
    imgui.set_next_item_width(120)
    _, r.target = imgui.input_int("frames (0: until stopped)", r.target)
    r.target = max(0, r.target)
    imgui.set_next_item_width(120)
    _, r.fps = imgui.input_float("fps", r.fps, 1.0, 10.0, "%.0f")
    r.fps = min(240.0, max(1.0, r.fps))
    if imgui.button("stop recording" if r.active else "record"):
        r.toggle()
    if imgui.is_item_hovered():
        imgui.set_tooltip("Shift+R; every frame at the viewport's full size")
    imgui.push_text_wrap_pos(0.0)
    ok = r.active or (r.message is None or r.message[1])
    colour = imgui.ImVec4(0.45, 0.9, 0.5, 1.0) if ok else imgui.ImVec4(1.0, 0.45, 0.4, 1.0)
    imgui.text_colored(colour, r.status())
    imgui.pop_text_wrap_pos()
