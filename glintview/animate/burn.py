"""Text and a frame counter burnt into frames (uint8 RGB arrays, top row first).

The counter has two parts: the number as text, for people, and a strip of
``COUNTER_BITS`` black or white squares along the bottom-left edge (most
significant bit first), for machines: it survives lossy video coding, so
:func:`read_counter` gets the frame number back from a decoded video, and
a test can check that every frame is there, once, in order.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

COUNTER_BITS = 12  # frames 0 to 4095


@lru_cache(maxsize=8)
def _font(size: int):
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow without FreeType: the fixed bitmap font
        return ImageFont.load_default()


def label(image: np.ndarray, text: str, corner: str = "top-left") -> np.ndarray:
    """``text`` on a dark box in a corner of ``image`` (a new array)."""
    from PIL import Image, ImageDraw

    h, w = image.shape[:2]
    size = max(9, min(18, h // 14))
    pad = max(2, size // 4)
    im = Image.fromarray(np.ascontiguousarray(image))
    draw = ImageDraw.Draw(im, "RGBA")
    font = _font(size)
    x0, y0, x1, y1 = draw.textbbox((0, 0), text, font=font)
    tw, th = x1 - x0, y1 - y0
    x = pad if corner.endswith("left") else max(pad, w - tw - 3 * pad)
    y = pad if corner.startswith("top") else max(pad, h - th - 3 * pad)
    draw.rectangle((x, y, x + tw + 2 * pad, y + th + 2 * pad), fill=(0, 0, 0, 150))
    draw.text((x + pad - x0, y + pad - y0), text, font=font, fill=(255, 255, 255, 255))
    return np.asarray(im)


def cell_size(width: int) -> int:
    """Side of one counter square for an image ``width`` pixels wide (the strip spans at most 3/4 of it)."""
    return max(2, min(8, (3 * width) // (4 * COUNTER_BITS)))


def counter(image: np.ndarray, n: int) -> np.ndarray:
    """Frame number ``n`` burnt in: the bit strip at the bottom left, the number as text above it."""
    if not 0 <= n < 2 ** COUNTER_BITS:
        raise ValueError(f"frame {n} does not fit the {COUNTER_BITS}-bit counter")
    h, w = image.shape[:2]
    c = cell_size(w)
    out = label(image, f"{n}", "bottom-right")
    out = np.array(out)
    for b in range(COUNTER_BITS):
        bit = (n >> (COUNTER_BITS - 1 - b)) & 1
        out[h - c:h, b * c:(b + 1) * c] = 255 if bit else 0
    return out


def read_counter(image: np.ndarray) -> int:
    """The frame number :func:`counter` burnt into ``image`` (read from the centre of each square)."""
    h, w = image.shape[:2]
    c = cell_size(w)
    y = h - c // 2 - 1 if c > 1 else h - 1
    n = 0
    for b in range(COUNTER_BITS):
        x = b * c + c // 2
        n = (n << 1) | int(np.asarray(image[y, x], dtype=np.float64).mean() > 127.5)
    return n
