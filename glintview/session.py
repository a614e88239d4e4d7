"""A headless working session: GL context, shader library, catalog and renderer together."""

from __future__ import annotations

import difflib
import os
from pathlib import Path

from glintview import context, geometry, paths, scene as scene_mod
from glintview.errors import BadInput
from glintview.glsl.library import ShaderLibrary
from glintview.registry import catalog as make_catalog
from glintview.renderer import Renderer


def resolve_scene_path(name: str) -> Path:
    """A scene argument: a path to a .toml file or to a mesh file (.obj, .gltf, .glb, .ply), or the name
    of a scene in scenes/. A mesh file becomes a scene when loaded (glintview.scene.mesh_file_scene)."""
    p = Path(name)
    if p.suffix == ".toml" or geometry.is_mesh_file(name) or os.sep in name or p.exists():
        return p
    candidate = paths.scenes_root() / f"{name}.toml"
    if candidate.exists():
        return candidate
    known = scene_names()
    near = difflib.get_close_matches(name, known, n=1, cutoff=0.6)
    hint = f"; did you mean {near[0]}?" if near else ""
    raise BadInput(f"{name}: no such scene file, nor a scene of that name in {paths.scenes_root()} "
                   f"({', '.join(known)}){hint}")


def scene_names() -> list[str]:
    return sorted(x.stem for x in paths.scenes_root().glob("*.toml"))


class Session:
    def __init__(self, ctx=None, shaders_root: Path | None = None, timer=None):
        self.shaders_root = shaders_root or paths.shaders_root()
        self.catalog = make_catalog(self.shaders_root)
        self._own_ctx = ctx is None
        self.ctx = ctx or context.headless()
        self.library = ShaderLibrary(self.ctx, self.shaders_root)
        self.renderer = Renderer(self.ctx, self.library, self.catalog, timer=timer)

    @property
    def registry(self):
        return self.catalog.registry

    def load_scene(self, name: str, assignments=(), overrides: dict | None = None,
                   method: str | None = None) -> scene_mod.Scene:
        """Scene ``name`` with ``overrides``, then ``--set`` ``assignments``, then ``--method`` applied."""
        scene = scene_mod.load(resolve_scene_path(name), self.registry)
        changes = dict(overrides or {})
        assigned = []
        for text in assignments:
            key, value = self.registry.parse_assignment(text)
            changes[key] = value
            assigned.append(key)
        if method is not None:
            changes["material.method"] = self.catalog.check_method(method, "--method")
        where = f"{scene.label} with {' '.join('--set ' + a for a in assignments)}" if assignments else None
        scene = scene.with_values(changes, where) if changes else scene
        self.catalog.warn_inert(assigned, [scene.values["material.method"]], select="--method {}")
        return scene

    def close(self) -> None:
        self.renderer.release()
        self.library.release()
        if self._own_ctx:
            self.ctx.release()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
