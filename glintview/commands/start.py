"""The main job (``make run``): open the viewer where there is a display; else render headless.

Without a display (or where the window cannot open) it renders the default
scene to ``out/glintview.png``, says where, and how to open the viewer.
"""

import importlib.util
import os
import sys
from pathlib import Path

from glintview.output import write_png
from glintview.session import Session

NAME = "start"
HELP = "open the viewer on the default scene, or render it headless without a display"

DEFAULT_SCENE = "snow"
FALLBACK_SCENE = "fullscreen"


def configure(p):
    p.add_argument("scene", nargs="?", help="scene to show (default: snow)")
    p.add_argument("-o", "--output", default="out/glintview.png", help="headless image (default out/glintview.png)")
    p.add_argument("--headless", action="store_true", help="render headless even where there is a display")


def _default_scene() -> str:
    from glintview.session import scene_names

    return DEFAULT_SCENE if DEFAULT_SCENE in scene_names() else FALLBACK_SCENE


def run(args) -> int:
    scene_name = args.scene or _default_scene()
    has_viewer = importlib.util.find_spec("glintview.viewer") is not None
    if os.environ.get("DISPLAY") and has_viewer and not args.headless:
        from glintview.commands import view
        from glintview.errors import WorkFailed

        try:
            return view.run(view.defaults(scene_name))
        except WorkFailed as e:  # a DISPLAY that no window opens on: fall back to headless
            print(f"glintview: the viewer could not open ({e}); rendering headless instead", file=sys.stderr)
    out = Path(args.output)
    if out.suffix.lower() != ".png":
        from glintview.errors import BadInput

        raise BadInput(f"{out}: expected an output ending in .png")
    out.parent.mkdir(parents=True, exist_ok=True)
    with Session() as s:
        scene = s.load_scene(scene_name)
        s.renderer.render(scene)
        write_png(out, s.renderer.read_ldr())
    print(f"rendered {scene.label} headless: {out.resolve()}")
    print(viewer_hint(args.headless, bool(os.environ.get("DISPLAY")), has_viewer))
    return 0


def viewer_hint(headless: bool, display: bool, has_viewer: bool) -> str:
    """Why the image was rendered headless, and how to get the viewer instead."""
    if not has_viewer:
        return "the viewer is not installed here (glintview.viewer is missing); rendered headless"
    if headless and display:
        return "headless as asked (--headless); without it, `make run` opens the viewer on this display"
    if headless:
        return "headless as asked (--headless); there is no display here either: on a desktop, `make run` opens the viewer"
    return "no display here: on a desktop, `make run` (or `.venv/bin/glintview view SCENE`) opens the viewer"
