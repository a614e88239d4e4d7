"""Radiance RGBE (``.hdr``) images: our own reader, since nothing on the stack reads them.

The format, as Greg Ward's Radiance defines it (Radiance's ``src/common/color.c``
and ``header.c``; G. Ward, "Real Pixels", Graphics Gems II, 1991; the file
format page of the Radiance reference manual):

* a text header: a first line starting ``#?`` (``#?RADIANCE``, ``#?RGBE``),
  then ``NAME=value`` lines and ``#`` comments, ended by an empty line.
  ``FORMAT=32-bit_rle_rgbe`` (the default when absent; ``32-bit_rle_xyze`` is
  CIE XYZ, refused here), ``EXPOSURE=f`` (a factor already applied to every
  pixel: the radiance is the stored value divided by the product of all
  EXPOSURE lines), ``COLORCORR=r g b`` (the same per channel);
* a resolution line, ``-Y H +X W`` for the usual top-to-bottom, left-to-right
  order; the first axis is the slow one (the scanlines), a ``+Y`` runs
  bottom-up, a ``-X`` right-to-left, and ``+X W -Y H`` (X first) stores columns;
* the scanlines, each either flat (4 bytes a pixel: R, G, B mantissas and a
  shared exponent E), with Radiance's old run-length pixels (1, 1, 1, n):
  repeat the previous pixel n << shift times, shift growing by 8 for each
  consecutive run pixel; or "new" run-length encoded: for widths 8 to 32767,
  the bytes 2, 2, W >> 8, W & 255, then the four components one after the
  other, each as runs: a count byte c > 128 is followed by one byte repeated
  c - 128 times, 0 < c <= 128 by c literal bytes.
* a pixel decodes (``colr_color``) to ``(m + 0.5) * 2^(E - 136)`` per channel,
  and to 0 where E = 0.
"""

from __future__ import annotations

import numpy as np

HEADER_LIMIT = 1 << 16  # bytes of text header before we call the file corrupt


class RgbeError(ValueError):
    """What is wrong with the file (the caller adds the file's name)."""


def read_header(data: bytes, max_side: int) -> tuple[dict, tuple, int]:
    """The header values, the resolution (axis order, flips, n1, n2) and where the pixels start."""
    if not data.startswith(b"#?"):
        raise RgbeError("not a Radiance HDR file (expected a first line starting '#?', e.g. #?RADIANCE)")
    end = data.find(b"\n\n", 0, HEADER_LIMIT)
    if end < 0:
        raise RgbeError("the header has no end (an empty line) in its first 64 KiB: corrupt or truncated")
    info = {"format": "32-bit_rle_rgbe", "exposure": 1.0, "colorcorr": np.ones(3)}
    for line in data[:end].split(b"\n")[1:]:
        text = line.decode("latin-1").strip()
        if not text or text.startswith("#"):
            continue
        key, sep, value = text.partition("=")
        key = key.strip().upper()
        try:
            if key == "FORMAT":
                info["format"] = value.strip()
            elif key == "EXPOSURE":
                info["exposure"] *= float(value)
            elif key == "COLORCORR":
                info["colorcorr"] = info["colorcorr"] * np.array([float(v) for v in value.split()[:3]])
        except ValueError:
            raise RgbeError(f"header line {text!r}: expected a number") from None
    if info["format"] != "32-bit_rle_rgbe":
        raise RgbeError(f"FORMAT={info['format']}: only 32-bit_rle_rgbe (RGB) is read, not XYZ or others")
    if not (info["exposure"] > 0 and np.all(info["colorcorr"] > 0)):
        raise RgbeError("EXPOSURE and COLORCORR must be positive")
    line_end = data.find(b"\n", end + 2)
    if line_end < 0:
        raise RgbeError("no resolution line after the header: truncated")
    tokens = data[end + 2:line_end].decode("latin-1").split()
    if (len(tokens) != 4 or tokens[0] not in ("-Y", "+Y", "-X", "+X") or tokens[2] not in ("-Y", "+Y", "-X", "+X")
            or tokens[0][1] == tokens[2][1] or not tokens[1].isdigit() or not tokens[3].isdigit()):
        raise RgbeError(f"resolution line {' '.join(tokens)!r}: expected e.g. '-Y 512 +X 1024'")
    n1, n2 = int(tokens[1]), int(tokens[3])
    if n1 == 0 or n2 == 0:
        raise RgbeError(f"the image is empty ({' '.join(tokens)}): 0 pixels")
    if max(n1, n2) > max_side:
        raise RgbeError(f"the image is {n2} x {n1} pixels; at most {max_side} on a side is read")
    return info, (tokens[0], tokens[2], n1, n2), line_end + 1


def _scanline_rle(data: bytes, pos: int, n: int, out: np.ndarray) -> int:
    """One new-style RLE scanline of n pixels into out (n, 4) uint8; returns the position after it."""
    size = len(data)
    for c in range(4):
        row = bytearray(n)
        x = 0
        while x < n:
            if pos >= size:
                raise RgbeError("the pixel data ends early: truncated")
            count = data[pos]
            pos += 1
            if count > 128:
                count -= 128
                if x + count > n or pos >= size:
                    raise RgbeError("a run overruns its scanline: corrupt")
                row[x:x + count] = bytes((data[pos],)) * count
                pos += 1
            else:
                if count == 0 or x + count > n:
                    raise RgbeError("a run of 0 or past the scanline's end: corrupt")
                if pos + count > size:
                    raise RgbeError("the pixel data ends early: truncated")
                row[x:x + count] = data[pos:pos + count]
                pos += count
            x += count
        out[:, c] = np.frombuffer(bytes(row), dtype=np.uint8)
    return pos


def _scanline_flat(data: bytes, pos: int, n: int, out: np.ndarray) -> int:
    """A flat scanline with Radiance's old run pixels (1, 1, 1, count)."""
    x, shift = 0, 0
    while x < n:
        if pos + 4 > len(data):
            raise RgbeError("the pixel data ends early: truncated")
        p = data[pos:pos + 4]
        pos += 4
        if p[0] == 1 and p[1] == 1 and p[2] == 1:
            count = p[3] << shift
            if x == 0 or x + count > n:
                raise RgbeError("an old-style run with no pixel before it or past the scanline's end: corrupt")
            out[x:x + count] = out[x - 1]
            x += count
            shift += 8
        else:
            out[x] = np.frombuffer(p, dtype=np.uint8)
            x += 1
            shift = 0
    return pos


def decode_pixels(data: bytes, pos: int, n1: int, n2: int) -> np.ndarray:
    """The (n1, n2, 4) RGBE bytes: n1 scanlines of n2 pixels."""
    flat = np.frombuffer(data, dtype=np.uint8, count=min(len(data) - pos, n1 * n2 * 4), offset=pos)
    new_rle = 8 <= n2 <= 0x7FFF and len(data) >= pos + 4 and data[pos] == 2 and data[pos + 1] == 2 \
        and data[pos + 2] < 128
    if not new_rle and flat.size == n1 * n2 * 4:
        px = flat.reshape(n1, n2, 4)
        if not np.any((px[:, :, 0] == 1) & (px[:, :, 1] == 1) & (px[:, :, 2] == 1)):
            return px  # the whole file flat, with no old run pixels: no loop
    out = np.empty((n1, n2, 4), dtype=np.uint8)
    for y in range(n1):
        if pos + 4 <= len(data) and 8 <= n2 <= 0x7FFF and data[pos] == 2 and data[pos + 1] == 2 \
                and data[pos + 2] < 128:
            width = (data[pos + 2] << 8) | data[pos + 3]
            if width != n2:
                raise RgbeError(f"scanline {y} says it is {width} pixels wide, the image {n2}: corrupt")
            pos = _scanline_rle(data, pos + 4, n2, out[y])
        else:
            pos = _scanline_flat(data, pos, n2, out[y])
    return out


def to_float(rgbe: np.ndarray) -> np.ndarray:
    """Radiance's colr_color: (m + 0.5) * 2^(E - 136), 0 where E = 0."""
    e = rgbe[..., 3].astype(np.int32)
    scale = np.where(e == 0, 0.0, np.ldexp(1.0, e - 136)).astype(np.float64)
    return ((rgbe[..., :3].astype(np.float64) + 0.5) * scale[..., None]).astype(np.float32)


def orient(img: np.ndarray, first: str, second: str) -> np.ndarray:
    """Scanline order to top row first, left column first (image[y, x])."""
    if first[1] == "X":  # columns stored: img[x, y]
        img = img.transpose(1, 0, 2)
        ysign, xsign = second[0], first[0]
    else:
        ysign, xsign = first[0], second[0]
    if ysign == "+":  # +Y: increasing Y (upward) order, so the first row stored is the bottom one
        img = img[::-1]
    if xsign == "-":
        img = img[:, ::-1]
    return np.ascontiguousarray(img)


def read(data: bytes, max_side: int) -> np.ndarray:
    """The float32 (H, W, 3) radiance of an RGBE file's bytes, top row first."""
    info, (first, second, n1, n2), pos = read_header(data, max_side)
    img = to_float(decode_pixels(data, pos, n1, n2))
    corr = info["colorcorr"] * info["exposure"]
    if np.any(corr != 1.0):
        img = (img / corr.astype(np.float32)).astype(np.float32)
    return orient(img, first, second)


def encode(rgb: np.ndarray) -> np.ndarray:
    """Float RGB to RGBE bytes the way Radiance's setcolr does (frexp; mantissas truncated).

    The inverse of :func:`to_float` to within half a mantissa step; used by
    the tests to write files and by nothing that writes a user's file.
    """
    rgb = np.asarray(rgb, dtype=np.float64)
    v = rgb.max(axis=-1)
    mant, exp = np.frexp(v)
    ok = v > 1e-32
    scale = np.where(ok, mant * 255.9999 / np.where(ok, v, 1.0), 0.0)
    out = np.zeros(rgb.shape[:-1] + (4,), dtype=np.uint8)
    out[..., :3] = np.where(ok[..., None], rgb * scale[..., None], 0).astype(np.uint8)
    out[..., 3] = np.where(ok, exp + 128, 0).astype(np.uint8)
    return out
