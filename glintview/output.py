"""Writing results without ever leaving a half-written file where the user asked for one."""

from __future__ import annotations

import io
import os
import tempfile
from pathlib import Path

import numpy as np

from glintview.errors import BadInput

IMAGE_SUFFIXES = (".png", ".npy", ".exr")


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` so that, whenever the process dies, ``path`` holds its old or its new content.

    The bytes go to a file beside ``path``, flushed to the disk (fsync), then
    renamed over ``path``. Where Linux offers ``O_TMPFILE`` that file has no
    name until it is complete, so a process killed while writing (even by
    SIGKILL) leaves nothing behind; it is given a temporary name only for
    the instant between the link and the rename. A temporary name carries
    the writer's process id (``.NAME.PID.XXXX.tmp``), and the next write to
    ``path`` removes those of processes that no longer run.
    """
    path = Path(path)
    if not path.parent.exists():
        raise BadInput(f"{path}: the folder {path.parent} does not exist")
    remove_stale_temporaries(path)
    if _write_unnamed(path, data):
        return path
    fd, tmp = tempfile.mkstemp(prefix=temp_prefix(path), suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~current_umask())  # mkstemp makes 0600; a user's file gets their umask
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def _write_unnamed(path: Path, data: bytes) -> bool:
    """O_TMPFILE: write an unnamed file in ``path``'s folder, link it under a temporary name, rename it.

    False where the system or the file system cannot (then nothing was created).
    """
    flag = getattr(os, "O_TMPFILE", None)
    if flag is None:
        return False
    try:
        fd = os.open(path.parent, flag | os.O_WRONLY, 0o666)  # the mode is masked by the umask
    except OSError:
        return False
    tmp = None
    try:
        folder = os.open(path.parent, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        os.close(fd)
        return False
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
            for _ in range(8):
                name = path.parent / f"{temp_prefix(path)}{os.urandom(4).hex()}.tmp"
                try:
                    # a directory descriptor makes Python call linkat(AT_SYMLINK_FOLLOW): link() would
                    # link the /proc symlink itself (EXDEV)
                    os.link(f"/proc/self/fd/{f.fileno()}", name, src_dir_fd=folder, follow_symlinks=True)
                except FileExistsError:
                    continue
                except OSError:
                    return False  # no /proc, or linkat refused: the unnamed file goes with its descriptor
                tmp = name
                break
            else:
                return False
        os.replace(tmp, path)
        return True
    except BaseException:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)
        raise
    finally:
        os.close(folder)


def temp_prefix(path: Path) -> str:
    """The start of every temporary name beside ``path`` (``.NAME.PID.``): a writer that cannot use
    :func:`atomic_write_bytes` (ffmpeg's video, a folder of frames) names its temporary with it, ending in
    ``.tmp`` (or ``.tmp`` and the target's suffix, for a writer that needs the extension), so that
    :func:`remove_stale_temporaries` finds it after a kill."""
    return f".{path.name}.{os.getpid()}."


def remove_stale_temporaries(path: Path) -> None:
    """Temporary files and folders of earlier writes to ``path`` whose process is gone (killed mid-write):
    ``.NAME.PID.*.tmp`` and ``.NAME.PID.*.tmp`` + ``path``'s suffix."""
    import re

    # exactly PID.RANDOM.tmp[SUFFIX] after ".NAME." (mkstemp's and mkdtemp's 8 characters, or 8 hex digits):
    # the temporary of another target whose name starts with NAME and a dot (".take.2.PID.x.tmp" of a folder
    # "take.2", seen from "take") has more fields and is not this target's
    shape = re.compile(r"(\d+)\.[a-z0-9_]{8}\.tmp" + (f"(?:{re.escape(path.suffix)})?" if path.suffix else "") + "$")
    try:
        names = list(path.parent.glob(f".{glob_escape(path.name)}.*.tmp*"))
    except OSError:
        return
    for p in names:
        m = shape.fullmatch(p.name[len(path.name) + 2:])
        # a pid of this machine's process namespace: a writer in another one (a container, another NFS
        # client) looks dead from here; glintview's outputs are a user's own folders, written from one machine
        if m is None or int(m.group(1)) == os.getpid() or _alive(int(m.group(1))):
            continue
        try:
            if p.is_dir() and not p.is_symlink():
                import shutil

                shutil.rmtree(p)
            else:
                p.unlink()
        except OSError:
            pass


def exchange(a: Path, b: Path) -> bool:
    """Swap the names ``a`` and ``b`` in one step (Linux renameat2 RENAME_EXCHANGE): a folder replaced
    this way is never missing. False where the system or the file system cannot (nothing changed)."""
    import ctypes

    from glintview.libc import function

    # glibc 2.28 and later; None without the call, or without a C library to load by None (Windows)
    renameat2 = function("renameat2", ctypes.c_int, ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                         ctypes.c_uint)
    if renameat2 is None:
        return False
    at_fdcwd, rename_exchange = -100, 2
    return renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0


def glob_escape(name: str) -> str:
    import glob

    return glob.escape(name)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True  # someone else's process: alive
    return True


def current_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def check_image_path(path: str | os.PathLike) -> Path:
    path = Path(path)
    if path.suffix.lower() not in IMAGE_SUFFIXES:
        raise BadInput(f"{path}: expected an output ending in {' or '.join(IMAGE_SUFFIXES)}")
    if not path.parent.exists():
        raise BadInput(f"{path}: the folder {path.parent} does not exist")
    return path


def write_png(path, rgb: np.ndarray) -> Path:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(rgb)).save(buf, format="PNG")
    return atomic_write_bytes(path, buf.getvalue())


def write_npy(path, array: np.ndarray) -> Path:
    buf = io.BytesIO()
    np.save(buf, np.ascontiguousarray(array, dtype=np.float32))
    return atomic_write_bytes(path, buf.getvalue())


def exr_bytes(channels: dict[str, np.ndarray]) -> bytes:
    """An OpenEXR file (ZIP-compressed scanlines) of float32 ``channels`` (name -> (H, W), top row first).

    OpenEXR writes to a file name only, so the file is made in a private
    temporary folder and its bytes returned: the caller writes them
    atomically where the user asked.
    """
    import OpenEXR

    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    data = {name: np.ascontiguousarray(a, dtype=np.float32) for name, a in channels.items()}
    with tempfile.TemporaryDirectory(prefix="glintview-exr-") as tmp:
        target = os.path.join(tmp, "image.exr")
        with OpenEXR.File(header, data) as f:
            f.write(target)
        with open(target, "rb") as f:
            return f.read()


def write_exr(path, channels: dict[str, np.ndarray]) -> Path:
    return atomic_write_bytes(path, exr_bytes(channels))


def view_channels(view: str, hdr: np.ndarray) -> dict[str, np.ndarray]:
    """The EXR channels of a render: the beauty view's linear R, G, B and A (1 where a surface was
    shaded, 0 on the background); a measurement view's value as one float32 channel named after
    the view, with ``lit`` (1 where the beauty view shades the pixel) and, for the cells view,
    ``points`` (the shading pass's G and B: shaders/shade.frag)."""
    if view == "beauty":
        return {"R": hdr[..., 0], "G": hdr[..., 1], "B": hdr[..., 2], "A": (hdr[..., 3] > 0).astype(np.float32)}
    out = {view: hdr[..., 0], "lit": hdr[..., 1]}
    if view == "cells":
        out["points"] = hdr[..., 2]
    return out
