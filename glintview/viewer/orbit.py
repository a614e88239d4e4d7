"""The viewer's free camera: orbit, pan and zoom about a target, started from a scene camera.

The orbit's pole is the preset camera's ``up`` vector, so a preset turns
into an orbit and back without change (the head-on ``isotropic`` camera of
``fullscreen.toml`` looks down -z with up = +y: its pitch is 0, not the
singular -90 degrees that a world-z pole would give). No GL here: the math
is tested on its own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from glintview.scene import Camera

PITCH_LIMIT = math.radians(89.0)  # keep the view direction off the pole (look-at is singular there)
ORBIT_SPEED = 0.008  # radians per pixel of mouse motion
ZOOM_STEP = 0.88  # distance (or orthographic height) factor per wheel step
MIN_DISTANCE, MAX_DISTANCE = 1e-4, 1e7


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    n = float(np.linalg.norm(v))
    if n < 1e-300:
        raise ValueError("zero vector")
    return v / n


def _basis(pole: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors spanning the plane perpendicular to ``pole`` (fixed per pole)."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(pole[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = _unit(np.cross(pole, helper))
    e2 = np.cross(pole, e1)
    return e1, e2


@dataclass(frozen=True)
class Orbit:
    """A camera as (target, distance, yaw, pitch) about a pole; immutable: each move returns a new one."""

    target: tuple[float, float, float]
    distance: float
    yaw: float  # radians, in the plane perpendicular to the pole
    pitch: float  # radians above that plane
    pole: tuple[float, float, float]  # unit; also the camera's up vector
    fov: float = 45.0
    ortho: bool = False
    height: float = 2.0  # orthographic: world units the image height covers
    width: float | None = None  # orthographic: world units of the width (None: height * aspect)

    @classmethod
    def from_camera(cls, cam: Camera) -> "Orbit":
        pole = _unit(cam.up)
        offset = np.asarray(cam.position, dtype=np.float64) - np.asarray(cam.target, dtype=np.float64)
        distance = float(np.linalg.norm(offset))
        if distance < 1e-300:
            distance, d = 1.0, pole
        else:
            d = offset / distance
        e1, e2 = _basis(pole)
        pitch = math.asin(max(-1.0, min(1.0, float(d @ pole))))
        yaw = math.atan2(float(d @ e2), float(d @ e1))
        return cls(
            target=tuple(float(x) for x in cam.target), distance=distance, yaw=yaw, pitch=pitch,
            pole=tuple(float(x) for x in pole), fov=cam.fov, ortho=cam.ortho, height=cam.height, width=cam.width,
        )

    # ------------------------------------------------------------ derived
    def direction(self) -> np.ndarray:
        """Unit vector from the target toward the eye."""
        pole = np.asarray(self.pole)
        e1, e2 = _basis(pole)
        c = math.cos(self.pitch)
        return c * (math.cos(self.yaw) * e1 + math.sin(self.yaw) * e2) + math.sin(self.pitch) * pole

    def position(self) -> np.ndarray:
        return np.asarray(self.target) + self.distance * self.direction()

    def frame(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(forward, right, up) of the camera, unit vectors."""
        forward = -self.direction()
        right = np.cross(forward, np.asarray(self.pole))
        n = float(np.linalg.norm(right))
        right = right / n if n > 1e-12 else _basis(np.asarray(self.pole))[0]
        up = np.cross(right, forward)
        return forward, right, up

    def camera(self, name: str = "viewer") -> Camera:
        return Camera(
            name=name, position=tuple(float(x) for x in self.position()), target=self.target, up=self.pole,
            fov=self.fov, ortho=self.ortho, height=self.height, width=self.width,
        )

    def world_per_pixel(self, viewport_height: float) -> float:
        """World units one pixel covers at the target's depth."""
        span = self.height if self.ortho else 2.0 * self.distance * math.tan(math.radians(self.fov) / 2.0)
        return span / max(viewport_height, 1.0)

    # ------------------------------------------------------------ moves
    def rotated(self, dx: float, dy: float, speed: float = ORBIT_SPEED) -> "Orbit":
        """Mouse motion in pixels: right turns the scene right, down raises the eye."""
        pitch = max(-PITCH_LIMIT, min(PITCH_LIMIT, self.pitch + dy * speed))
        return replace(self, yaw=self.yaw - dx * speed, pitch=pitch)

    def panned(self, dx: float, dy: float, viewport_height: float) -> "Orbit":
        """Mouse motion in pixels: the point under the cursor follows the cursor."""
        _, right, up = self.frame()
        k = self.world_per_pixel(viewport_height)
        target = np.asarray(self.target) - right * (dx * k) + up * (dy * k)
        return replace(self, target=tuple(float(x) for x in target))

    def zoomed(self, steps: float) -> "Orbit":
        """Wheel steps: positive moves in (perspective) or magnifies (orthographic)."""
        f = ZOOM_STEP ** steps
        if self.ortho:
            return replace(self, height=self.height * f, width=None if self.width is None else self.width * f)
        return replace(self, distance=min(MAX_DISTANCE, max(MIN_DISTANCE, self.distance * f)))

    def with_fov(self, fov: float) -> "Orbit":
        return replace(self, fov=min(170.0, max(1.0, fov)))
