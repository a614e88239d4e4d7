"""Presets: the current scene, values and view saved as a TOML scene file, and loaded back.

A preset is an ordinary scene file (``glintview view PRESET.toml`` and
``glintview render PRESET.toml`` read it): the edited side's values, the
scene's cameras plus the viewer's current view as camera ``viewer`` (its
default). Writing goes through ``scene.save``, which writes a temporary file
beside the target and renames it, so a failed save leaves the old file as
it was.
"""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path

from glintview import scene as scene_mod
from glintview.errors import BadInput
from glintview.params import Registry
from glintview.scene import Scene

VIEW_CAMERA = "viewer"


def preset_scene(scene: Scene, camera=None) -> Scene:
    """``scene`` with ``camera`` (a scene Camera) added as the default camera ``viewer``."""
    if camera is None or scene.is_probe:  # a probe scene's camera follows probe.* and is not written
        return scene
    cameras = {k: v for k, v in scene.cameras.items() if k != VIEW_CAMERA}
    cameras[VIEW_CAMERA] = replace(camera, name=VIEW_CAMERA)
    return replace(scene, cameras=cameras, default_camera=VIEW_CAMERA)


def save(scene: Scene, registry: Registry, path: str | os.PathLike, camera=None) -> Path:
    """Write the preset atomically; raises BadInput naming the path when it cannot be written."""
    path = Path(path)
    if path.suffix.lower() != ".toml":
        raise BadInput(f"{path}: a preset is a scene file: the name must end in .toml")
    if not path.parent.is_dir():
        raise BadInput(f"{path}: the folder {path.parent} does not exist")
    try:
        scene_mod.save(preset_scene(scene, camera), registry, path)
    except OSError as e:
        raise BadInput(f"{path}: cannot save the preset: {e.strerror or e}; the old file, if any, is unchanged") from e
    return path


def load(path: str | os.PathLike, registry: Registry) -> Scene:
    """Read a preset (any scene file); BadInput names the file and key on a problem."""
    return scene_mod.load(Path(path), registry)


def default_path(scene: Scene) -> str:
    """Where the panel proposes to save: ``out/NAME-preset.toml`` (out/ is not tracked by git)."""
    if scene.path is not None:
        stem = scene.path.stem.removesuffix("-preset")
        return str(Path("out") / f"{stem}-preset.toml")
    return f"out/{scene.name}-preset.toml"
