"""Writing a sequence: a video (.mp4, .webm, .gif) or a folder of numbered frames (.png, or .exr).

Every writer works on a temporary name beside the target and renames it into
place when it finishes, so an output is either the whole sequence (or, after
Ctrl-C, the frames rendered so far, playable) or absent, never half-written.

* .mp4 (H.264) and .webm (VP9) go through imageio's ffmpeg plugin, whose
  encoder is the ffmpeg binary that the imageio-ffmpeg wheel ships; frames
  are streamed to it as they come. The yuv420p pixel format that ordinary
  players expect needs even sizes: an odd width or height is padded by one
  copied row or column.
* .gif is written by Pillow (an adaptive palette per frame) when the
  sequence ends; its frames are held in memory until then.
* a folder (a path without a suffix, or ending in /) gets 0000.png,
  0001.png, ...; with ``frame_format="exr"`` linear float RGB frames
  (the shading pass before tonemapping, no names burnt in) through the
  OpenEXR package (a dependency of glintview).
"""

from __future__ import annotations

import io
import os
import re
import shutil
import tempfile
from pathlib import Path

import numpy as np

from glintview.errors import BadInput
from glintview.output import atomic_write_bytes, current_umask, exchange, remove_stale_temporaries, temp_prefix

VIDEO_SUFFIXES = (".mp4", ".webm", ".gif")
FRAME_FORMATS = ("png", "exr")
_FFMPEG = {
    ".mp4": ("libx264", ["-crf", "18", "-preset", "medium", "-movflags", "+faststart"]),
    ".webm": ("libvpx-vp9", ["-crf", "32", "-b:v", "0", "-deadline", "good", "-cpu-used", "4", "-row-mt", "1"]),
}
_FRAME_FILE = re.compile(r"^\d+\.(png|exr)$")


def is_folder(path: Path, text: str | None = None) -> bool:
    return (text or str(path)).endswith(("/", os.sep)) or path.suffix == "" or path.is_dir()


def check_output(text: str, frame_format: str = "png", where: str = "-o") -> Path:
    """The output ``text`` names, checked before any rendering (BadInput names it and says what was expected)."""
    path = Path(text)
    if frame_format not in FRAME_FORMATS:
        raise BadInput(f"--frame-format: expected one of {', '.join(FRAME_FORMATS)}, got {frame_format!r}")
    if is_folder(path, text):
        if path.exists() and not path.is_dir():
            raise BadInput(f"{path}: exists and is not a folder")
        if path.is_dir():
            other = sorted(p.name for p in path.iterdir() if not _FRAME_FILE.match(p.name))
            if other:
                raise BadInput(f"{path}: the folder holds other files than numbered frames ({', '.join(other[:3])}"
                               f"{', ...' if len(other) > 3 else ''}); expected a new or empty folder, or one of "
                               f"frames written before (they are replaced)")
        if not path.parent.is_dir():
            raise BadInput(f"{path}: the folder {path.parent} does not exist")
        if frame_format == "exr":
            _openexr()
        return path
    if path.suffix.lower() not in VIDEO_SUFFIXES:
        raise BadInput(f"{where} {path}: expected a video ending in {', '.join(VIDEO_SUFFIXES)}, or a folder "
                       f"(a name without a suffix, or ending in /) for numbered .png or .exr frames")
    if frame_format != "png":
        raise BadInput(f"--frame-format {frame_format}: only for a folder of frames, not a {path.suffix} video")
    if not path.parent.is_dir():
        raise BadInput(f"{path}: the folder {path.parent} does not exist")
    if path.is_dir():
        raise BadInput(f"{path}: is a folder; expected a file name")
    return path


def _openexr():
    try:
        import OpenEXR
    except ImportError:
        raise BadInput("--frame-format exr: writing .exr needs the OpenEXR package "
                       "(pip install openexr; a dependency of glintview)") from None
    return OpenEXR


def even(rgb: np.ndarray) -> np.ndarray:
    """``rgb`` with a copied last row and column where its height or width is odd (yuv420p)."""
    h, w = rgb.shape[:2]
    if h % 2:
        rgb = np.concatenate([rgb, rgb[-1:]], axis=0)
    if w % 2:
        rgb = np.concatenate([rgb, rgb[:, -1:]], axis=1)
    return rgb


class Writer:
    """``add`` frames (uint8 RGB, top row first; and the float frame for .exr), then ``finish`` or ``abort``."""

    needs_hdr = False

    def __init__(self, path: Path, fps: float):
        self.path = path
        self.fps = fps
        self.frames = 0
        self.size: tuple[int, int] | None = None  # (width, height) of the frames added
        self.padded = False

    def add(self, rgb: np.ndarray, hdr: np.ndarray | None = None) -> None:
        h, w = rgb.shape[:2]
        if self.size is None:
            self.size = (w, h)
        elif self.size != (w, h):
            raise ValueError(f"frame {self.frames} is {w}x{h}; the sequence is {self.size[0]}x{self.size[1]}")
        self._add(np.ascontiguousarray(rgb, dtype=np.uint8), hdr)
        self.frames += 1

    def finish(self) -> Path | None:
        """Put the frames so far in place; None (and nothing written) when there are none."""
        if self.frames == 0:
            self.abort()
            return None
        self._finish()
        return self.path

    def abort(self) -> None:
        """Remove what was written; the target is left as it was."""

    def _add(self, rgb, hdr):
        raise NotImplementedError

    def _finish(self):
        raise NotImplementedError


class VideoWriter(Writer):
    def __init__(self, path: Path, fps: float):
        super().__init__(path, fps)
        suffix = path.suffix.lower()
        remove_stale_temporaries(path)  # a killed run's video (ffmpeg needs a name, so a kill leaves one)
        # ffmpeg picks the format by the extension: .NAME.PID.XXXX.tmp.mp4
        fd, tmp = tempfile.mkstemp(prefix=temp_prefix(path), suffix=f".tmp{path.suffix}", dir=path.parent)
        os.close(fd)
        self.tmp = Path(tmp)
        self._codec, self._params = _FFMPEG[suffix]
        self._writer = None

    def _add(self, rgb, hdr):
        if self._writer is None:
            import imageio.v2 as imageio

            self._writer = imageio.get_writer(
                self.tmp, format="FFMPEG", mode="I", fps=self.fps, codec=self._codec, quality=None,
                pixelformat="yuv420p", macro_block_size=1, ffmpeg_params=self._params, ffmpeg_log_level="error")
        padded = even(rgb)
        self.padded = self.padded or padded.shape != rgb.shape
        self._writer.append_data(padded)

    def _finish(self):
        self._writer.close()
        self._writer = None
        os.chmod(self.tmp, 0o666 & ~current_umask())
        os.replace(self.tmp, self.path)

    def abort(self):
        if self._writer is not None:
            try:
                self._writer.close()
            except Exception:
                pass
            self._writer = None
        self.tmp.unlink(missing_ok=True)


class GifWriter(Writer):
    def __init__(self, path: Path, fps: float):
        super().__init__(path, fps)
        self._frames: list[np.ndarray] = []

    def _add(self, rgb, hdr):
        self._frames.append(rgb.copy())

    def _finish(self):
        from PIL import Image

        images = [Image.fromarray(f).quantize(colors=256, method=Image.Quantize.MEDIANCUT) for f in self._frames]
        buf = io.BytesIO()
        images[0].save(buf, format="GIF", save_all=True, append_images=images[1:], loop=0,
                       duration=max(20, int(round(1000.0 / self.fps))), optimize=False)
        atomic_write_bytes(self.path, buf.getvalue())
        self._frames.clear()

    def abort(self):
        self._frames.clear()


class FolderWriter(Writer):
    def __init__(self, path: Path, fps: float, frame_format: str = "png", total: int | None = None):
        super().__init__(path, fps)
        self.format = frame_format
        self.needs_hdr = frame_format == "exr"
        self.digits = max(4, len(str(max((total or 1) - 1, 0))))
        remove_stale_temporaries(path)  # a killed run's folder of frames
        self.tmp = Path(tempfile.mkdtemp(prefix=temp_prefix(path), suffix=".tmp", dir=path.parent))

    def name(self, i: int) -> str:
        return f"{i:0{self.digits}d}.{self.format}"

    def _add(self, rgb, hdr):
        target = self.tmp / self.name(self.frames)
        if self.format == "png":
            from PIL import Image

            Image.fromarray(rgb).save(target, format="PNG")
            return
        if hdr is None:
            raise ValueError("an .exr frame needs the float image")
        openexr = _openexr()
        header = {"compression": openexr.ZIP_COMPRESSION, "type": openexr.scanlineimage}
        with openexr.File(header, {"RGB": np.ascontiguousarray(hdr[..., :3], dtype=np.float32)}) as f:
            f.write(str(target))

    def _finish(self):
        mode = 0o777 & ~current_umask()
        os.chmod(self.tmp, mode)
        for p in self.tmp.iterdir():
            os.chmod(p, 0o666 & ~current_umask())
        if self.path.exists() and exchange(self.tmp, self.path):
            # the new frames and the old swapped in one step: the folder is never missing; the old frames,
            # now under the temporary name, go (a kill here leaves them to the next write's clean-up)
            shutil.rmtree(self.tmp, ignore_errors=True)
            return
        old = None
        if self.path.exists():  # no renameat2: two renames, the folder missing for the instant between
            old = Path(tempfile.mkdtemp(prefix=temp_prefix(self.path), suffix=".tmp", dir=self.path.parent))
            os.rmdir(old)
            os.replace(self.path, old)
        os.replace(self.tmp, self.path)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)

    def abort(self):
        shutil.rmtree(self.tmp, ignore_errors=True)


def open_writer(path: Path, fps: float, frame_format: str = "png", total: int | None = None) -> Writer:
    """The writer for ``path`` (checked by :func:`check_output`)."""
    if is_folder(path):
        return FolderWriter(path, fps, frame_format, total)
    if path.suffix.lower() == ".gif":
        return GifWriter(path, fps)
    return VideoWriter(path, fps)
