"""Material maps: which parameter names an image, how the image is read, and its GL texture.

One declaration per map (``MAPS``) gives the parameter, the define that
switches its code on in lib/maps.glsl, the sampler, whether the image is
colour (sRGB PNGs decoded to linear) or data, and how many channels the
shader reads. The rules (data maps scale, colour maps replace) are in
lib/maps.glsl's header and the README.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import moderngl
import numpy as np



@dataclass(frozen=True)
class MapSpec:
    key: str  # the parameter, e.g. "material.density_map"
    define: str  # switches the map's code on (lib/maps.glsl)
    uniform: str  # its sampler
    color: bool  # sRGB colour (decoded to linear) or linear data
    channels: int  # what the shader reads: 1 (R), 2 (R along u, G along v) or 3 (RGB)


MAPS: tuple[MapSpec, ...] = (
    MapSpec("material.density_map", "MAP_DENSITY", "uDensityMap", False, 1),
    MapSpec("material.roughness_map", "MAP_ROUGHNESS", "uRoughnessMap", False, 2),
    MapSpec("material.micro_roughness_map", "MAP_MICRO_ROUGHNESS", "uMicroRoughnessMap", False, 2),
    MapSpec("material.diffuse_map", "MAP_DIFFUSE", "uDiffuseMap", True, 3),
    MapSpec("material.f0_map", "MAP_F0", "uF0Map", True, 3),
)


def active(values: Mapping[str, object]) -> list[MapSpec]:
    """The maps ``values`` name (a file parameter is "" when unset)."""
    return [m for m in MAPS if values.get(m.key)]


def defines(values: Mapping[str, object]) -> dict:
    return {m.define: 1 for m in active(values)}


def texels(spec: MapSpec, path: str) -> np.ndarray:
    """The image as the texture's float32 texels, (H, W, spec.channels), bottom row first.

    Rows are flipped because texture coordinate v = 0 is the image's bottom
    (OBJ's convention, which glintview's meshes follow); a grey image fills
    every channel the shader reads.
    """
    from glintview import images  # Pillow and OpenEXR load only when a scene has a map

    where = spec.key
    img = images.read_image(path, where, color=spec.color, nonnegative=True)
    if spec.color:
        img = img[..., :3] if img.shape[2] >= 3 else np.repeat(img[..., :1], 3, axis=2)
    elif spec.channels == 1:
        img = img[..., :1]
    else:  # a grey image (with or without alpha) sets both axes; RGB(A): R along u, G along v
        img = img[..., :2] if img.shape[2] >= 3 else np.repeat(img[..., :1], 2, axis=2)
    return np.ascontiguousarray(img[::-1], dtype="f4")


class MapTextures:
    """GL textures of the maps, one per (map, file, modification), made at first use."""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self._textures: dict[tuple, moderngl.Texture] = {}

    def texture(self, spec: MapSpec, path: str) -> moderngl.Texture:
        try:
            st = os.stat(path)
            stamp = (st.st_mtime_ns, st.st_size)
        except OSError:
            stamp = None  # images.read_image names the problem
        key = (spec.key, str(Path(path)), stamp)
        tex = self._textures.get(key)
        if tex is None:
            arr = texels(spec, path)
            for old in [k for k in self._textures if k[:2] == key[:2]]:
                self._textures.pop(old).release()  # an edited file replaces its old texture
            h, w, c = arr.shape
            tex = self.ctx.texture((w, h), c, arr.tobytes(), dtype="f4")
            tex.build_mipmaps()
            tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
            tex.anisotropy = 16.0
            tex.repeat_x = tex.repeat_y = True
            self._textures[key] = tex
        return tex

    def sizes(self, values: Mapping[str, object]) -> dict[str, tuple[int, int]]:
        """(width, height) of each map ``values`` name that has a texture already."""
        out = {}
        for spec in active(values):
            for key, tex in self._textures.items():
                if key[:2] == (spec.key, str(Path(str(values[spec.key])))):
                    out[spec.key] = tex.size
        return out

    def bind(self, program: moderngl.Program, values: Mapping[str, object], first_unit: int) -> None:
        for unit, spec in enumerate(active(values), start=first_unit):
            self.texture(spec, str(values[spec.key])).use(location=unit)
            member = program.get(spec.uniform, None)
            if isinstance(member, moderngl.Uniform):
                member.value = unit

    def held(self) -> int:
        """The textures held now (one per map file and filter in use)."""
        return len(self._textures)

    def release(self) -> None:
        for tex in self._textures.values():
            tex.release()
        self._textures.clear()
