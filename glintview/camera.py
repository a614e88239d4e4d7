"""Camera matrices (pyrr) for a scene camera and an image size."""

from dataclasses import dataclass

import numpy as np
from pyrr import matrix44

from glintview.scene import Camera


@dataclass(frozen=True)
class CameraState:
    view_proj: np.ndarray  # 4x4 float32, bytes in GL's column-major order
    position: tuple[float, float, float]
    forward: tuple[float, float, float]
    ortho: bool


def camera_state(cam: Camera, size: tuple[int, int], bounds_radius: float, bounds_centre) -> CameraState:
    eye = np.asarray(cam.position, dtype=np.float64)
    target = np.asarray(cam.target, dtype=np.float64)
    forward = target - eye
    forward /= max(np.linalg.norm(forward), 1e-30)
    aspect = size[0] / size[1]
    dist = float(np.linalg.norm(np.asarray(bounds_centre) - eye))
    # depth range that holds the whole mesh, with enough precision near the eye
    far = dist + 2.0 * bounds_radius
    near = max(dist - 2.0 * bounds_radius, far * 1e-5)
    view = matrix44.create_look_at(eye, target, np.asarray(cam.up, dtype=np.float64))
    if cam.ortho:
        h = cam.height / 2.0
        w = (cam.width / 2.0) if cam.width else h * aspect
        proj = matrix44.create_orthogonal_projection(-w, w, -h, h, near, far)
    else:
        proj = matrix44.create_perspective_projection(cam.fov, aspect, near, far)
    # pyrr's matrices act on row vectors: view @ proj, whose C-order bytes are
    # the column-major matrix GLSL multiplies as uViewProj * v.
    vp = (view @ proj).astype("f4")
    return CameraState(view_proj=vp, position=tuple(eye), forward=tuple(forward), ortho=cam.ortho)
