"""The shadow map's camera: the glint light's view of the scene's bounding sphere (lib/shadow.glsl).

A directional light looks at the sphere along its direction with an
orthographic box just around it, so every point of the scene is in the map
and the map's texels are as small as one map allows. A point light outside
the sphere looks at its centre with the narrowest cone that holds it; inside
the sphere (a lamp among the objects) one map cannot see every direction,
so the cone is capped at MAX_POINT_FOV and what lies outside it is unshadowed
(lib/shadow.glsl: outside the map is lit).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pyrr import matrix44

from glintview.params import Light

MAX_POINT_FOV = 150.0  # degrees: a wider perspective map spends its texels at the edges


@dataclass(frozen=True)
class ShadowCamera:
    view_proj: np.ndarray  # 4x4 float32, bytes in GL's column-major order (like camera.CameraState)
    texel: float  # world size of one texel at the sphere's centre


def _up_for(forward: np.ndarray) -> np.ndarray:
    """Any direction across ``forward``: the world axis most across it."""
    return np.eye(3)[int(np.argmin(np.abs(forward)))]


def shadow_camera(light: Light, centre, radius: float, resolution: int) -> ShadowCamera:
    c = np.asarray(centre, dtype=np.float64)
    r = max(float(radius), 1e-6)
    if light.kind == "directional":
        d = np.asarray(light.direction, dtype=np.float64)
        d /= max(np.linalg.norm(d), 1e-30)
        eye = c + d * (2.0 * r)
        view = matrix44.create_look_at(eye, c, _up_for(d))
        proj = matrix44.create_orthogonal_projection(-r, r, -r, r, 0.5 * r, 3.5 * r)
        return ShadowCamera((view @ proj).astype("f4"), 2.0 * r / resolution)
    eye = np.asarray(light.position, dtype=np.float64)
    to_centre = c - eye
    dist = float(np.linalg.norm(to_centre))
    if dist < 1e-9:
        to_centre, dist = np.array([0.0, 0.0, -1.0]), 0.0
    forward = to_centre / max(dist, 1e-30)
    half = math.degrees(math.asin(min(r / dist, 1.0))) if dist > r else MAX_POINT_FOV / 2.0
    fov = min(2.0 * half * 1.02, MAX_POINT_FOV)
    near = max(dist - r, 1e-4 * r) if dist > r else 1e-3 * r
    far = dist + r
    view = matrix44.create_look_at(eye, eye + forward, _up_for(forward))
    proj = matrix44.create_perspective_projection(fov, 1.0, near, far)
    texel = 2.0 * max(dist, r) * math.tan(math.radians(fov / 2.0)) / resolution
    return ShadowCamera((view @ proj).astype("f4"), texel)
