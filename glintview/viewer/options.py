"""The viewer's options, and everything checked before a window opens (bad input exits 2 first)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from glintview import paths
from glintview import scene as scene_mod
from glintview.errors import BadInput
from glintview.output import check_image_path
from glintview.registry import Catalog, catalog as make_catalog
from glintview.session import resolve_scene_path

DEFAULT_SIZE = (1280, 800)


@dataclass
class Options:
    scene: str
    sets: list[str] = field(default_factory=list)
    camera: str | None = None
    size: tuple[int, int] = DEFAULT_SIZE
    frames: int | None = None  # scripted: render this many frames, then exit
    screenshot: Path | None = None  # scripted: the window, after the last frame
    script: Path | None = None
    shaders: Path | None = None
    render_scale: float = 1.0  # internal resolution when idle, fraction of the viewport
    panel_width: int | None = None
    continuous: bool | None = None  # render every frame (default: on a GPU only)
    timeout: float = 300.0  # scripted: give up after this many seconds
    visible: bool = True

    @property
    def scripted(self) -> bool:
        return self.frames is not None or self.script is not None or self.screenshot is not None


@dataclass
class Prepared:
    options: Options
    catalog: Catalog
    scene: scene_mod.Scene
    shaders_root: Path
    actions: list | None


def prepare(opts: Options) -> Prepared:
    """Check every input and load the scene; raises BadInput (exit 2) before any GL work."""
    root = Path(opts.shaders).resolve() if opts.shaders else paths.shaders_root()
    if not root.is_dir():
        raise BadInput(f"--shaders {opts.shaders}: no such folder")
    if not (root / "shade.frag").is_file():
        raise BadInput(f"--shaders {root}: not a shader tree (no shade.frag in it)")
    cat = make_catalog(root)
    registry = cat.registry
    scene = scene_mod.load(resolve_scene_path(opts.scene), registry)
    changes = {}
    for text in opts.sets:
        key, value = registry.parse_assignment(text)
        changes[key] = value
    if changes:
        scene = scene.with_values(changes)
    cat.warn_inert(changes, [scene.values["material.method"]])
    if opts.camera is not None:
        scene.camera(opts.camera)
    if opts.frames is not None and opts.frames < 1:
        raise BadInput(f"--frames {opts.frames}: expected a whole number of frames >= 1")
    if opts.screenshot is not None:
        shot = check_image_path(opts.screenshot)
        if shot.suffix.lower() != ".png":
            raise BadInput(f"--screenshot {shot}: a screenshot is a .png file")
    if not 0.05 <= opts.render_scale <= 1.0:
        raise BadInput(f"--render-scale {opts.render_scale}: expected a fraction in [0.05, 1]")
    w, h = opts.size
    if w < 320 or h < 240:
        raise BadInput(f"--size {w}x{h}: the viewer needs at least 320x240")
    if opts.panel_width is not None and not 200 <= opts.panel_width <= w - 64:
        raise BadInput(f"--panel-width {opts.panel_width}: expected 200 to {w - 64} pixels for a {w} wide window")
    actions = None
    if opts.script is not None:
        from glintview.viewer import script

        actions = script.load(opts.script)
        script.check_keys(actions, registry, str(opts.script))
    return Prepared(opts, cat, scene, root, actions)
