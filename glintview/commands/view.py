"""Open the look-development viewer: the scene, a panel of sliders, hot reload, live timings.

Mouse: left drag orbits, right or middle drag (or shift + left) pans, the
wheel zooms; R resets the camera to its preset; Shift+R records the view
into a video (as glintview animate writes them). The panel's sliders come
from the parameter declaration; saving any shader file reloads it (a broken
one keeps the last good image and shows file:line), and a method file added
to, edited in or removed from shaders/glints/ updates the method list and its
controls. Presets: the panel saves the values and the view as a scene file
and loads any scene file (docs/scene-reference.md).

Scripted mode (tests, demos): ``--frames N`` renders N frames and exits,
``--screenshot out.png`` writes the whole window (scene and panel) after the
last frame, ``--script FILE`` runs frame-indexed actions (see
glintview/viewer/script.py). Bad input exits with status 2 before a window
opens.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from glintview.errors import BadInput
from glintview.scene import parse_size

NAME = "view"
HELP = "open the viewer: sliders, A/B compare, hot reload, per-pass timings"

DEFAULT_SCENE = "snow"
FALLBACK_SCENE = "fullscreen"


def default_scene() -> str:
    from glintview.session import scene_names

    return DEFAULT_SCENE if DEFAULT_SCENE in scene_names() else FALLBACK_SCENE


def configure(p):
    p.add_argument("scene", nargs="?", help="a scene file or the name of one in scenes/ (default: snow, else fullscreen)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a parameter by its scene key, e.g. material.density=1e8 (repeatable)")
    p.add_argument("--camera", help="start from this camera preset of the scene (default: camera.default)")
    p.add_argument("--size", default="1280x800", help="window size WIDTHxHEIGHT (default 1280x800)")
    p.add_argument("--frames", type=int, help="scripted: render N frames, then exit")
    p.add_argument("--screenshot", type=Path, help="scripted: write the window (scene and panel) to this PNG at the end")
    p.add_argument("--script", type=Path, help="scripted: a JSON file of frame-indexed actions (glintview/viewer/script.py)")
    p.add_argument("--shaders", type=Path, help="shader tree to use and watch (default: the project's shaders/)")
    p.add_argument("--render-scale", type=float, default=1.0,
                   help="internal resolution when idle, as a fraction of the viewport (default 1)")
    p.add_argument("--panel-width", type=int, help="panel width in pixels (default: about a third of the window)")
    p.add_argument("--continuous", action=argparse.BooleanOptionalAction, default=None,
                   help="render every frame even when nothing changed (default: on a GPU yes, on llvmpipe no)")
    p.add_argument("--timeout", type=float, default=300.0, help="scripted: give up after this many seconds (default 300)")


def defaults(scene_name: str | None = None) -> argparse.Namespace:
    """The arguments ``glintview view SCENE`` would get (used by ``glintview start``)."""
    p = argparse.ArgumentParser(prog="glintview view")
    configure(p)
    return p.parse_args([scene_name] if scene_name else [])


def options(args):
    from glintview.viewer.options import Options

    try:
        size = parse_size(args.size)
    except BadInput as e:
        raise BadInput(str(e)) from None
    return Options(
        scene=args.scene or default_scene(), sets=list(args.set), camera=args.camera, size=size,
        frames=args.frames, screenshot=args.screenshot, script=args.script, shaders=args.shaders,
        render_scale=args.render_scale, panel_width=args.panel_width, continuous=args.continuous,
        timeout=args.timeout,
    )


def run(args) -> int:
    from glintview.viewer.app import run as run_viewer

    return run_viewer(options(args))
