"""Make the maps the shipped scenes use (scenes/maps/), so that every committed image is reproducible.

    .venv/bin/python tools/make_maps.py

dress-glitter.png: the dress's density map. The dress's uv are in metres along
the cloth (u around, v down; glintview/geometry/dress.py) and a map repeats
every uv unit, so the image holds 4 x 4 repeats of a pattern 25 cm wide:
a lattice of diamonds whose edges are thick with glitter (value 1) over a
sparse ground (0.12), the edges' falloff smooth over a few texels so that the
mipmaps fade the pattern rather than alias it.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
from PIL import Image

ROOT = Path(__file__).resolve().parent.parent


def dress_glitter(size: int = 512, repeats: int = 4) -> np.ndarray:
    t = (np.arange(size) + 0.5) / size * repeats
    u, v = np.meshgrid(t, t, indexing="xy")
    # distance to the nearest diamond edge: the lines u + v = k and u - v = k
    d = np.minimum(np.abs((u + v) % 1.0 - 0.5), np.abs((u - v) % 1.0 - 0.5))
    edge = np.clip(1.0 - (d - 0.035) / 0.03, 0.0, 1.0)  # 1 within 0.035 of a line, 0 beyond 0.065
    value = 0.12 + 0.88 * edge
    return np.round(value * 255).astype(np.uint8)


def write(path: Path, grey: np.ndarray) -> None:
    from glintview.output import atomic_write_bytes

    buf = io.BytesIO()
    Image.fromarray(grey, "L").save(buf, format="PNG", optimize=True)
    atomic_write_bytes(path, buf.getvalue())
    print(f"wrote {path.relative_to(ROOT)} ({grey.shape[1]}x{grey.shape[0]})")


if __name__ == "__main__":
    write(ROOT / "scenes" / "maps" / "dress-glitter.png", dress_glitter())
