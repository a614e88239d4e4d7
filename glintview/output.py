"""Writing results without ever leaving a half-written file where the user asked for one."""

from __future__ import annotations

import io
import os
import tempfile
from pathlib import Path

import numpy as np

from glintview.errors import BadInput

IMAGE_SUFFIXES = (".png", ".npy")


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    path = Path(path)
    if not path.parent.exists():
        raise BadInput(f"{path}: the folder {path.parent} does not exist")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, 0o666 & ~current_umask())  # mkstemp makes 0600; a user's file gets their umask
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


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
