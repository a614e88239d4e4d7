"""Light around the glints: an environment (a built-in sky or the user's equirectangular image)
prefiltered for the smooth part of the material and shown as the background.

``load(spec, ...)`` gives an :class:`Environment`: ``spec`` is ``"none"``,
``"sky"`` (glintview/environment/sky.py, its sun toward the scene's light) or
the path of an equirectangular ``.hdr``/``.exr`` (relative to ``base_dir``;
layout: glintview/environment/equirect.py). Its arrays feed
glintview/environment/gpu.py and shaders/lib/environment.glsl.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from glintview.environment import brdf, cache, prefilter, sky
from glintview.errors import BadInput
from glintview.images import read_image

SUFFIXES = (".hdr", ".exr")
MAX_SIDE = 8192  # an equirectangular 8192 x 4096 is 0.4 GB of float32 RGB already
ASPECT_TOLERANCE = 0.02


@dataclass
class Environment:
    """What the shading pass needs: see the attributes. ``kind`` "none" has black 1 x 2 arrays and enabled False."""

    kind: str                       # "none", "sky" or "file"
    source: Path | None             # the file, for "file"
    radiance: np.ndarray            # (H, W, 3) float32 equirectangular radiance: the background
    sh: np.ndarray                  # (9, 3) float32: sum sh[i] Y_i(n) = E(n) / pi (prefilter.py (a))
    specular: list[np.ndarray]      # prefilter.LEVELS arrays (H0 / 2^k, W0 / 2^k, 3): the mip levels (b)
    brdf: np.ndarray                # (brdf.N_ALPHA, brdf.N_MU, 2) float32 split-sum (A, B) (brdf.py)
    intensity: float = 1.0          # environment.intensity: every lookup's factor
    rotation: float = 0.0           # environment.rotation, degrees about +z (0 for the sky, whose sun follows the light)
    notes: list[str] = field(default_factory=list)

    @property
    def enabled(self) -> bool:
        return self.kind != "none"


def brdf_table(where: str = "environment") -> np.ndarray:
    """The split-sum table, cached (it depends on no environment)."""
    what = {"n_mu": brdf.N_MU, "n_alpha": brdf.N_ALPHA, "quad": [brdf.QUAD_XI, brdf.QUAD_PHI],
            "alpha": [prefilter.ALPHA_MIN, prefilter.ALPHA_MAX]}
    return cache.cached("brdf", what, lambda: {"brdf": brdf.table()}, where)["brdf"]


def _prefiltered(radiance: np.ndarray) -> dict[str, np.ndarray]:
    out = {"sh": prefilter.irradiance_sh(radiance)}
    for k, level in enumerate(prefilter.specular_levels(radiance)):
        out[f"specular{k}"] = level
    return out


def _levels(arrays: dict) -> list[np.ndarray]:
    return [arrays[f"specular{k}"] for k in range(prefilter.LEVELS)]


def none() -> Environment:
    black = np.zeros((1, 2, 3), np.float32)
    return Environment("none", None, black, np.zeros((9, 3), np.float32), [black], np.zeros((1, 1, 2), np.float32),
                       intensity=0.0)


def from_sky(sun_direction, *, where: str, turbidity: float = sky.DEFAULT_TURBIDITY,
             intensity: float = 1.0) -> Environment:
    """The built-in sky around a sun toward ``sun_direction`` (world, toward the light)."""
    s = np.asarray(sun_direction, dtype=np.float64)
    if s.shape != (3,) or not np.all(np.isfinite(s)) or not np.any(s):
        raise BadInput(f"{where}: the sky needs a sun direction (a finite non-zero 3-vector), got {sun_direction!r}")
    s = s / np.linalg.norm(s)
    what = {"kind": "sky", "sun": [round(float(c), 7) for c in s], "turbidity": float(turbidity),
            "size": list(sky.SIZE), "ground": sky.GROUND_ALBEDO, "sun_over_sky": sky.SUN_OVER_SKY}

    def make():
        rad = sky.sky(s, turbidity)
        return {"radiance": rad, **_prefiltered(rad)}

    try:
        arrays = cache.cached("sky", what, make, where)
    except ValueError as e:
        raise BadInput(f"{where}: {e}") from None
    return Environment("sky", None, arrays["radiance"], arrays["sh"], _levels(arrays), brdf_table(where),
                       intensity=intensity, rotation=0.0)


def from_file(path, *, where: str, intensity: float = 1.0, rotation: float = 0.0) -> Environment:
    """A user's equirectangular image: 2:1, finite, non-negative; 1 channel is grey, a 4th (alpha) is dropped."""
    path = Path(path)
    img = read_image(path, where, color=False, nonnegative=True, max_side=MAX_SIDE, suffixes=SUFFIXES)
    h, w = img.shape[:2]
    if abs(w / h - 2.0) > 2.0 * ASPECT_TOLERANCE or h < 2:
        raise BadInput(f"{where}: {path}: the image is {w} x {h} pixels; an equirectangular environment is twice "
                       f"as wide as it is high (e.g. 1024 x 512)")
    if img.shape[2] == 1:
        img = np.repeat(img, 3, axis=2)
    elif img.shape[2] == 2:
        img = np.repeat(img[:, :, :1], 3, axis=2)
    img = np.ascontiguousarray(img[:, :, :3])
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    arrays = cache.cached("file", {"kind": "file", "sha256": digest}, lambda: _prefiltered(img), where)
    return Environment("file", path, img, arrays["sh"], _levels(arrays), brdf_table(where),
                       intensity=intensity, rotation=rotation)


def load(spec: str, *, sun_direction, base_dir: Path, where: str, intensity: float = 1.0, rotation: float = 0.0,
         turbidity: float = sky.DEFAULT_TURBIDITY) -> Environment:
    """``environment.map``: "none", "sky", or a path (relative to ``base_dir``) of an .hdr or .exr."""
    if not isinstance(spec, str) or not spec.strip():
        raise BadInput(f"{where}: expected \"none\", \"sky\" or the path of an equirectangular .hdr or .exr, "
                       f"got {spec!r}")
    if spec == "none":
        return none()
    if spec == "sky":
        env = from_sky(sun_direction, where=where, turbidity=turbidity, intensity=intensity)
        if rotation:
            env.notes.append(f"{where}: environment.rotation has no effect on the sky: its sun follows the light")
        return env
    path = Path(spec).expanduser()
    if not path.is_absolute():
        path = Path(base_dir) / path
    return from_file(path, where=where, intensity=intensity, rotation=rotation)
