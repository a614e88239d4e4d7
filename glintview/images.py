"""Image files read as data: maps (PNG, EXR) and environments (EXR, Radiance HDR).

:func:`read_image` returns float32 ``(H, W, C)``, top row first, C the
channels as stored (1 grey, 2 grey + alpha, 3 RGB, 4 RGBA; a palette PNG
gives RGB, or RGBA where it has transparency). PNG values are ``v / 255`` or
``v / 65535``; with ``color=True`` the colour channels (not alpha) are
decoded from sRGB to linear (IEC 61966-2-1), for colour maps (diffuse, f0),
and kept as they are with ``color=False``, for data (density, roughness).
EXR and HDR are linear already; ``color`` does not change them.

Every failure is :class:`~glintview.errors.BadInput` with one message:
``WHERE: FILE: what is wrong; what was expected``. An image is refused by
its header's size, before its pixels are decoded, above ``max_side``.

Mipmaps: :func:`mip_chain` makes exact box-filtered halvings (odd sizes by
area weights) for a caller that uploads its own levels; glintview's
environment background relies on GL's ``glGenerateMipmap`` instead.
"""

from __future__ import annotations

import contextlib
import os
import struct
import warnings
import zlib
from pathlib import Path

import numpy as np

from glintview import rgbe
from glintview.errors import BadInput

SUFFIXES = (".png", ".exr", ".hdr")
MAX_SIDE = 16384


def read_image(path, where: str, *, color: bool, nonnegative: bool = False, max_side: int = MAX_SIDE,
               suffixes: tuple[str, ...] = SUFFIXES) -> np.ndarray:
    """The image at ``path`` as float32 (H, W, C); ``where`` names what asked for it (a scene key)."""
    path = Path(path)
    name = f"{where}: {path}" if where else str(path)
    suffix = path.suffix.lower()
    if suffix not in suffixes:
        raise BadInput(f"{name}: unknown image type {path.suffix or '(no extension)'!r}; expected "
                       f"{', '.join(suffixes)}")
    if not path.exists():
        raise BadInput(f"{name}: no such file")
    if not path.is_file():
        raise BadInput(f"{name}: not a file")
    try:
        data = path.read_bytes()
    except OSError as e:
        raise BadInput(f"{name}: cannot read it ({e.strerror or e})") from None
    if not data:
        raise BadInput(f"{name}: the file is empty (0 bytes); expected a {suffix[1:].upper()} image")
    if suffix == ".png":
        img = _read_png(data, name, color, max_side)
    elif suffix == ".exr":
        img = _read_exr(path, name, max_side)
    else:
        try:
            img = rgbe.read(data, max_side)
        except rgbe.RgbeError as e:
            raise BadInput(f"{name}: {e}") from None
    if img.size == 0:
        raise BadInput(f"{name}: the image is empty (0 pixels)")
    if not np.all(np.isfinite(img)):
        bad = np.argwhere(~np.isfinite(img))[0]
        raise BadInput(f"{name}: NaN or infinite value at pixel (x={bad[1]}, y={bad[0]}); expected finite values")
    if nonnegative and np.any(img < 0):
        bad = np.argwhere(img < 0)[0]
        raise BadInput(f"{name}: negative value {img[tuple(bad)]:g} at pixel (x={bad[1]}, y={bad[0]}); "
                       f"expected values >= 0")
    return img


# ----------------------------------------------------------------------------- PNG

def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    """IEC 61966-2-1's decoding: c / 12.92 up to 0.04045, ((c + 0.055) / 1.055)^2.4 above."""
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def _read_png(data: bytes, name: str, color: bool, max_side: int) -> np.ndarray:
    import io

    from PIL import Image

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            im = Image.open(io.BytesIO(data), formats=["PNG"])
            w, h = im.size  # from IHDR: nothing decoded yet
            if max(w, h) > max_side:
                raise BadInput(f"{name}: the image is {w} x {h} pixels; at most {max_side} on a side is read")
            if w == 0 or h == 0:
                raise BadInput(f"{name}: the image is empty (0 pixels)")
            im.load()
    except BadInput:
        raise
    except Image.DecompressionBombError:
        raise BadInput(f"{name}: the image is too large to decode; at most {max_side} on a side is read") from None
    except (OSError, SyntaxError, ValueError, EOFError, zlib.error, struct.error) as e:
        raise BadInput(f"{name}: not a readable PNG (corrupt or truncated: {e})") from None
    depth, ctype = _png_depth_and_type(data)
    if depth == 16 and ctype in (2, 4, 6):
        # Pillow keeps only the high byte of 16-bit colour and grey+alpha: decode the low bytes too
        arr = _png16_color(data, im, name, ctype)
        scale, has_alpha = 65535.0, ctype in (4, 6)
    else:
        mode = im.mode
        if mode == "P" or mode == "PA":
            im = im.convert("RGBA" if ("transparency" in im.info or mode == "PA") else "RGB")
        elif mode == "1":
            im = im.convert("L")
        arr = np.asarray(im)
        if arr.ndim == 2:
            arr = arr[:, :, None]
        scale = 65535.0 if arr.dtype in (np.uint16, np.int32, np.uint32) and depth == 16 else 255.0
        has_alpha = im.mode in ("LA", "RGBA", "La", "RGBa")
    img = arr.astype(np.float64) / scale
    if color:
        n = img.shape[2] - (1 if has_alpha else 0)
        img[:, :, :n] = srgb_to_linear(img[:, :, :n])
    return img.astype(np.float32)


def _png_chunks(data: bytes):
    pos = 8
    while pos + 8 <= len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        yield kind, data[pos + 8:pos + 8 + length]
        pos += 12 + length


def _png_depth_and_type(data: bytes) -> tuple[int, int]:
    for kind, body in _png_chunks(data):
        if kind == b"IHDR":
            return body[8], body[9]
    return 8, 0


_ADAM7 = ((0, 0, 8, 8), (4, 0, 8, 8), (0, 4, 4, 8), (2, 0, 4, 4), (0, 2, 2, 4), (1, 0, 2, 2), (0, 1, 1, 2))


def _png16_color(data: bytes, im, name: str, ctype: int) -> np.ndarray:
    """16-bit colour or grey+alpha PNG as uint16 (H, W, C).

    Pillow decodes these to their high bytes only. PNG's filters (Sub, Up,
    Average, Paeth; PNG spec 1.2 section 6) act on each byte with the byte
    one pixel to the left and the one above, at the same position inside the
    pixel, so swapping the two bytes of every sample in the filtered stream
    commutes with unfiltering: Pillow's decode of the swapped stream gives the
    low bytes. The IDAT stream is inflated, swapped (numpy) and deflated again.
    """
    hi = np.asarray(im)
    ihdr = idat = None
    chunks = []
    for kind, body in _png_chunks(data):
        if kind == b"IHDR":
            ihdr = body
        elif kind == b"IDAT":
            chunks.append(body)
    idat = b"".join(chunks)
    w, h = struct.unpack(">II", ihdr[:8])
    interlace = ihdr[12]
    channels = {2: 3, 4: 2, 6: 4}[ctype]
    try:
        raw = np.frombuffer(zlib.decompress(idat), dtype=np.uint8).copy()
    except zlib.error as e:
        raise BadInput(f"{name}: not a readable PNG (corrupt image data: {e})") from None
    passes = _ADAM7 if interlace else ((0, 0, 1, 1),)
    pos = 0
    for x0, y0, dx, dy in passes:
        pw, ph = (w - x0 + dx - 1) // dx if w > x0 else 0, (h - y0 + dy - 1) // dy if h > y0 else 0
        if pw == 0 or ph == 0:
            continue
        stride = 1 + pw * channels * 2
        block = raw[pos:pos + ph * stride].reshape(ph, stride)
        body = block[:, 1:].reshape(ph, pw * channels, 2)
        body[:] = body[:, :, ::-1].copy()
        pos += ph * stride

    def chunk(kind: bytes, body: bytes) -> bytes:
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)

    swapped = data[:8] + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(raw.tobytes(), 1)) + chunk(b"IEND", b"")
    import io

    from PIL import Image

    lo = np.asarray(Image.open(io.BytesIO(swapped), formats=["PNG"]).convert(im.mode))
    if ctype == 4:  # Pillow gives grey + alpha as RGBA
        hi, lo = hi[:, :, [0, 3]], lo[:, :, [0, 3]]
    return hi.astype(np.uint16) * 256 + lo.astype(np.uint16)


# ----------------------------------------------------------------------------- EXR

@contextlib.contextmanager
def _quiet_stderr():
    """OpenEXR's C library prints its own complaint on stderr; ours is the one message the user gets."""
    try:
        saved = os.dup(2)
    except OSError:
        yield
        return
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


def _read_exr(path: Path, name: str, max_side: int) -> np.ndarray:
    import OpenEXR

    try:
        with _quiet_stderr():
            head = OpenEXR.File(str(path), header_only=True).header()
    except Exception as e:  # noqa: BLE001 (the bindings raise RuntimeError, ValueError, ...)
        raise BadInput(f"{name}: not a readable OpenEXR file (corrupt or truncated: {e})") from None
    lo, hi = head["dataWindow"]
    w, h = int(hi[0] - lo[0] + 1), int(hi[1] - lo[1] + 1)
    if w <= 0 or h <= 0:
        raise BadInput(f"{name}: the image is empty (0 pixels)")
    if max(w, h) > max_side:
        raise BadInput(f"{name}: the image is {w} x {h} pixels; at most {max_side} on a side is read")
    names = [c.name for c in head["channels"]]
    for c in head["channels"]:
        if c.xSampling != 1 or c.ySampling != 1:
            raise BadInput(f"{name}: channel {c.name} is subsampled; expected full-resolution channels")
    if {"R", "G", "B"} <= set(names):
        order = ["R", "G", "B"] + (["A"] if "A" in names else [])
    elif "Y" in names:
        order = ["Y"] + (["A"] if "A" in names else [])
    elif len(names) == 1:
        order = names
    else:
        raise BadInput(f"{name}: channels {', '.join(names)}; expected R, G, B (and A), or Y (and A), or one channel")
    try:
        with _quiet_stderr():
            chans = OpenEXR.File(str(path), separate_channels=True).channels()
        planes = [chans[n].pixels for n in order]
    except Exception as e:  # noqa: BLE001
        raise BadInput(f"{name}: not a readable OpenEXR file (corrupt or truncated: {e})") from None
    for n, p in zip(order, planes):
        if p.dtype not in (np.float16, np.float32):
            raise BadInput(f"{name}: channel {n} holds {p.dtype}; expected half or float channels")
        if p.shape != (h, w):
            raise BadInput(f"{name}: channel {n} is {p.shape[1]} x {p.shape[0]}, the image {w} x {h}: corrupt")
    return np.stack([p.astype(np.float32) for p in planes], axis=-1)


# ----------------------------------------------------------------------------- mipmaps

def area_weights(n_in: int, n_out: int) -> np.ndarray:
    """(n_out, n_in) matrix averaging the inputs each output texel covers, by overlap length."""
    edges_in = np.arange(n_in + 1) / n_in
    edges_out = np.arange(n_out + 1) / n_out
    lo = np.maximum(edges_out[:-1, None], edges_in[None, :-1])
    hi = np.minimum(edges_out[1:, None], edges_in[None, 1:])
    m = np.clip(hi - lo, 0.0, None)
    return m / m.sum(axis=1, keepdims=True)


def _separable(rows: np.ndarray, img: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """rows @ img @ cols.T per channel (two matrix products; an einsum of all three is a 4-deep loop)."""
    tmp = np.tensordot(rows, img, axes=(1, 0))  # (h, W, C)
    return np.tensordot(tmp, cols, axes=(1, 1)).transpose(0, 2, 1)  # (h, C, w) -> (h, w, C)


def mip_chain(image: np.ndarray) -> list[np.ndarray]:
    """Level 0 (the image) and its box-filtered halvings down to 1 x 1.

    Level k is ``max(1, floor(size / 2^k))`` a side, GL's own level sizes;
    each texel is the area-weighted mean of the texels of level k - 1 it
    covers (odd sizes: three texels with weights 1/2, 1, 1/2 over 2), so
    every level keeps the image's mean.
    """
    img = np.asarray(image, dtype=np.float32)
    if img.ndim == 2:
        img = img[:, :, None]
    levels = [img]
    while img.shape[0] > 1 or img.shape[1] > 1:
        h, w = max(1, img.shape[0] // 2), max(1, img.shape[1] // 2)
        rows, cols = area_weights(img.shape[0], h), area_weights(img.shape[1], w)
        img = _separable(rows, img.astype(np.float64), cols).astype(np.float32)
        levels.append(img)
    return levels
