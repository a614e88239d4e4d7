"""What one pixel covers in texture space: the readout that makes ``material.uv_scale`` a choice.

The shading pass writes the pixel's footprint |duv/dx x duv/dy| (in the glints'
texture units, after ``material.uv_scale``) into the beauty view's alpha
(shaders/README.md, Views). From it: the footprint's width in uv units, the
microdetails it holds (N_mu A: the glints' raw material: a few per pixel
make sparse glints, thousands a smooth sheen) and, where the scene has maps,
the map texels per pixel (the maps are read in the mesh's own uv, before the
scale). No imgui here.
"""

from __future__ import annotations

import math
from typing import Mapping

from glintview import maps


def readout(area: float | None, values: Mapping[str, object], map_sizes: Mapping[str, tuple[int, int]]) -> str:
    """One line for the panel; ``area`` the centre pixel's footprint (None or 0: no surface there)."""
    if not area or not math.isfinite(area) or area <= 1e-36:
        return "centre pixel: no surface"
    width = math.sqrt(area)
    n = float(values["material.density"]) * area
    parts = [f"centre pixel: {_num(width)} uv wide", f"N_mu A = {_num(n)} microdetails"]
    su, sv = values["material.uv_scale"]
    for spec in maps.active(values):
        size = map_sizes.get(spec.key)
        if size is None:
            continue
        w, h = size
        texels = math.sqrt(area / (su * sv) * w * h)  # the map's uv is the mesh's: the scaled uv over the scale
        parts.append(f"{spec.key.split('.')[1].removesuffix('_map')} map {_num(texels)} texels")
    return "  ·  ".join(parts)


def _num(x: float) -> str:
    if x == 0:
        return "0"
    if 0.01 <= abs(x) < 1e4:
        return f"{x:.3g}"
    return f"{x:.2e}"
