"""What changes from frame to frame: a camera path, a light path, a texture slide or a parameter ramp.

A :class:`Motion` answers, for frame ``i`` of ``frames``, the parameter
changes of that frame and the camera (None: the scene's own). Motions know
nothing of GL; the render loop (glintview/animate/sequence.py) applies them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Callable, Mapping

import numpy as np

from glintview.animate import table
from glintview.animate.keyframes import Track, frames_for, sample_times
from glintview.errors import BadInput
from glintview.scene import Camera, Scene, check_camera
from glintview.stability import overlap_delta

CAMERA = "animate"  # the name of the camera a motion puts into the scene


@dataclass(frozen=True)
class Step:
    changes: Mapping[str, object]
    camera: Camera | None = None


@dataclass(frozen=True)
class Motion:
    kind: str  # one of table.MOTIONS
    frames: int
    describe: str  # for messages: "orbit 360 degrees about (0, 0, 1.5)"
    _step: Callable[[int], Step] = field(repr=False, compare=False)
    delta: float | None = None  # slide: footprint area not shared by successive frames (docs/accuracy.md section 4)

    def step(self, i: int) -> Step:
        if not 0 <= i < self.frames:
            raise IndexError(i)
        return self._step(i)

    def with_frames(self, frames: int) -> "Motion":
        return replace(self, frames=frames)


def _fraction(i: int, frames: int, loop: bool = False) -> float:
    """Frame ``i``'s place along the motion: 0 to 1 with both ends shown (a loop stops short of its start)."""
    if loop:
        return i / frames
    return i / (frames - 1) if frames > 1 else 0.0


def _rotate(v: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' rotation of ``v`` about the unit ``axis``."""
    c, s = math.cos(angle), math.sin(angle)
    return v * c + np.cross(axis, v) * s + axis * float(axis @ v) * (1.0 - c)


def _vec(v) -> tuple[float, float, float]:
    return tuple(float(x) for x in v)


def _camera(base: Camera, where: str, **changes) -> Camera:
    cam = replace(base, name=CAMERA, **changes)
    check_camera(cam, where, f"the camera of {where}")
    return cam


def orbit(base: Camera, degrees: float, frames: int, where: str = "--orbit") -> Motion:
    axis = np.asarray(base.up, dtype=np.float64)
    axis /= np.linalg.norm(axis)
    target = np.asarray(base.target, dtype=np.float64)
    offset = np.asarray(base.position, dtype=np.float64) - target
    loop = abs(abs(degrees) % 360.0) < 1e-9 and degrees != 0.0

    def step(i):
        angle = math.radians(degrees) * _fraction(i, frames, loop)
        return Step({}, _camera(base, where, position=_vec(target + _rotate(offset, axis, angle))))

    return Motion("orbit", frames, f"orbit {degrees:g} degrees about {list(base.target)}", step)


def dolly(a: Camera, b: Camera, frames: int, where: str = "--dolly") -> Motion:
    """Position, target, up and field of view move linearly from preset ``a`` to preset ``b``."""
    pa, pb = (np.asarray(c.position, dtype=np.float64) for c in (a, b))
    ta, tb = (np.asarray(c.target, dtype=np.float64) for c in (a, b))
    ua, ub = (np.asarray(c.up, dtype=np.float64) / np.linalg.norm(c.up) for c in (a, b))

    def step(i):
        u = _fraction(i, frames)
        up = (1.0 - u) * ua + u * ub
        n = float(np.linalg.norm(up))
        up = up / n if n > 1e-9 else ub
        return Step({}, _camera(a, where, position=_vec((1 - u) * pa + u * pb), target=_vec((1 - u) * ta + u * tb),
                                up=_vec(up), fov=(1 - u) * a.fov + u * b.fov,
                                height=(1 - u) * a.height + u * b.height))

    return Motion("dolly", frames, f"dolly from {a.name} to {b.name}", step)


def camera_path(base: Camera, keys, interpolation: str, frames: int | None, fps: float,
                where: str = "animation.camera") -> Motion:
    times = tuple(k.time for k in keys)
    pos = Track(times, [k.position for k in keys], interpolation)
    tgt = Track(times, [k.target if k.target is not None else base.target for k in keys], interpolation)
    n = frames or frames_for(pos.span, fps)
    ts = sample_times(*pos.span, n)

    def step(i):
        return Step({}, _camera(base, where, position=_vec(pos.at(ts[i])), target=_vec(tgt.at(ts[i]))))

    return Motion("camera", n, f"camera path through {len(keys)} keys ({interpolation})", step)


def light_path(keys, interpolation: str, frames: int | None, fps: float) -> Motion:
    times = tuple(k.time for k in keys)
    track = Track(times, [(k.elevation, k.azimuth) for k in keys], interpolation)
    n = frames or frames_for(track.span, fps)
    ts = sample_times(*track.span, n)

    def step(i):
        e, a = track.at(ts[i])
        # a Catmull-Rom curve may overshoot its keys: held inside the declared ranges
        return Step({"light.elevation": float(np.clip(e, -90.0, 90.0)), "light.azimuth": float(np.clip(a, -360.0, 360.0))})

    return Motion("light", n, f"light path through {len(keys)} keys ({interpolation})", step)


def slide(scene: Scene, pixels: float, width: int, frames: int) -> Motion:
    """The probe's texture moves ``pixels`` pixels along u per frame (docs/accuracy.md section 4)."""
    if not scene.is_probe:
        raise BadInput(f"{scene.label}: --slide moves the texture by pixels per frame, which only the probe "
                       f"scene's fixed pixel footprint defines; for a mesh scene use --ramp probe.uv_offset=0:1")
    v = scene.values
    s = pixels * v["probe.extent"] / width
    o = v["probe.uv_offset"]
    delta = overlap_delta(min(pixels, 1.0), v["probe.tilt"])
    return Motion("slide", frames, f"texture slide, {pixels:g} pixels per frame", lambda i: Step({"probe.uv_offset": o + i * s}),
                  delta=delta)


def ramp(registry, r: table.Ramp, frames: int) -> Motion:
    p = registry[r.key]
    a, b = r.start, r.end
    vec = isinstance(a, tuple)
    av, bv = (np.asarray(a if vec else (a,), dtype=np.float64), np.asarray(b if vec else (b,), dtype=np.float64))

    def step(i):
        u = _fraction(i, frames)
        x = av * (bv / av) ** u if p.scale == "log" else av + (bv - av) * u
        if p.kind == "int":
            x = np.round(x)
        value = tuple(float(y) for y in x) if vec else (int(x[0]) if p.kind == "int" else float(x[0]))
        return Step({p.key: value})

    return Motion("ramp", frames, f"{p.key} from {a} to {b}", step)


def default_animation(scene: Scene) -> table.Animation:
    """The scene's ``[animation]``, or lacking one: a probe slides its texture, a mesh scene orbits."""
    if scene.animation is not None:
        return scene.animation
    return table.Animation(motion="slide" if scene.is_probe else "orbit")


def build(anim: table.Animation, scene: Scene, camera: str | None, size: tuple[int, int],
          frames: int | None = None, fps: float | None = None) -> Motion:
    """The motion ``anim`` describes, for ``scene`` seen from preset ``camera`` at ``size``."""
    fps = fps or anim.fps
    n = frames or anim.frames
    base = scene.camera(camera)
    k = anim.motion
    where = f"{scene.label}: animation"
    if k == "orbit":
        return orbit(base, anim.orbit, n or table.DEFAULT_FRAMES)
    if k == "dolly":
        a, b = (scene.camera(name) for name in anim.dolly)
        return dolly(a, b, n or table.DEFAULT_FRAMES)
    if k == "camera":
        return camera_path(base, anim.camera, anim.interpolation, n, fps, f"{where}.camera")
    if k == "light":
        return light_path(anim.light, anim.interpolation, n, fps)
    if k == "slide":
        return slide(scene, anim.slide, size[0], n or table.DEFAULT_FRAMES)
    if k == "ramp":
        return ramp(scene.registry, anim.ramp, n or table.DEFAULT_FRAMES)
    raise ValueError(k)
