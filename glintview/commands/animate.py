"""Render a sequence: a video (.mp4, .webm, .gif) or a folder of numbered .png (or .exr) frames.

The motion is one of: --orbit (the camera circles its target), --dolly
(from one camera preset to another, by default isotropic to grazing),
--path (the camera keys of the scene's [animation] table), --light-path
(elevation:azimuth keys; the sun moving over the snow), --slide (the
probe's texture moves N pixels per frame: the flicker test of
docs/accuracy.md section 4), or --ramp KEY=FROM:TO (any declared number
parameter). Without one, the scene's [animation] table says (a scene
without it orbits; the probe slides). --compare adds a panel per method or
settings, side by side (or --layout split), each with its name burnt in.

A progress line shows frames done and time left. Ctrl-C ends the sequence
early: the file is finished with the frames rendered so far (exit status
130). Outputs are written under a temporary name and renamed, so a failure
never leaves a half-written file. Encoding: imageio with the ffmpeg binary
of the imageio-ffmpeg wheel (.mp4 H.264, .webm VP9), Pillow (.gif).
"""

from __future__ import annotations

import sys

from glintview.animate import encode, table
from glintview.animate.keyframes import INTERPOLATIONS
from glintview.animate.panels import LAYOUTS
from glintview.errors import BadInput
from glintview.scene import parse_size

NAME = "animate"
HELP = "render a sequence (orbit, dolly, camera or light path, texture slide, parameter ramp) to a video or frames"


def configure(p):
    p.add_argument("scene", help="a scene file, or the name of one in scenes/ (snow, probe, ...)")
    p.add_argument("-o", "--output", required=True,
                   help="a video (.mp4, .webm, .gif) or a folder (a name without a suffix, or ending in /) "
                        "for numbered frames (four digits from zero, .png or .exr)")
    p.add_argument("--frames", type=int, metavar="N", help="frames of the sequence (default: the [animation] "
                   f"table's, or the keys' time span x fps + 1, or {table.DEFAULT_FRAMES})")
    p.add_argument("--fps", type=float, help=f"frames per second (default: the table's, or {table.DEFAULT_FPS:g})")
    p.add_argument("--size", help="WIDTHxHEIGHT of each panel (default: the scene's render.size)")
    p.add_argument("--camera", help="the camera preset the motion starts from (default: camera.default)")
    p.add_argument("--method", metavar="NAME", help="glint method, a file of shaders/glints/ (as --set material.method=NAME)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a parameter by its scene key, e.g. material.density=1e8 (repeatable)")
    m = p.add_mutually_exclusive_group()
    m.add_argument("--orbit", nargs="?", const=360.0, type=float, metavar="DEGREES",
                   help="the camera circles its target about its up axis (default 360: a seamless loop)")
    m.add_argument("--dolly", nargs="?", const="isotropic:grazing", metavar="FROM:TO",
                   help="the camera moves from one preset to another (default isotropic:grazing)")
    m.add_argument("--path", action="store_true", help="the camera follows the keys of the scene's [animation] table")
    m.add_argument("--light-path", nargs="?", const="", metavar="ELEV:AZ,ELEV:AZ,...",
                   help="the light moves through elevation:azimuth keys (degrees), evenly spaced; without a value, "
                        "the light keys of the scene's [animation] table")
    m.add_argument("--slide", nargs="?", const=0.125, type=float, metavar="PIXELS",
                   help="probe scenes: the texture slides PIXELS per frame along u (default 1/8: the flicker test)")
    m.add_argument("--ramp", metavar="KEY=FROM:TO",
                   help="a declared number parameter moves from one value to another, e.g. material.density=1e5:1e8 "
                        "(log-scale parameters move geometrically)")
    p.add_argument("--interpolation", choices=INTERPOLATIONS,
                   help="between camera and light keys (default: the table's, or catmull-rom)")
    p.add_argument("--compare", action="append", default=[], metavar="METHOD_OR_SETTINGS",
                   help="add a panel: a method (naive, fpp, ...) or KEY=VALUE settings separated by commas "
                        "(repeatable); names are burnt in")
    p.add_argument("--layout", choices=LAYOUTS, default="side",
                   help="side: panels next to each other (default); split: left half of the first, right half of "
                        "the second")
    p.add_argument("--frame-format", choices=encode.FRAME_FORMATS, default="png",
                   help="a folder's frames: png (tonemapped, default) or exr (linear float RGB of the shading pass, "
                        "no names burnt in; through the OpenEXR package)")
    p.add_argument("--flicker-map", metavar="PNG",
                   help="with --slide on a probe scene: also write the per-pixel flicker ratio map (and pooled "
                        "over 16x16 blocks) of every panel, with a colour bar")
    p.add_argument("--counter", action="store_true",
                   help="burn the frame number into each frame, as text and as a strip of bits at the bottom left "
                        "(glintview/animate/burn.py reads it back)")
    p.add_argument("--quiet", action="store_true", help="no progress line")


def _pairs(text: str, option: str, what: str) -> list[tuple[float, float]]:
    out = []
    for item in text.split(","):
        a, sep, b = item.strip().partition(":")
        try:
            out.append((float(a), float(b)))
        except ValueError:
            raise BadInput(f"{option}: {item.strip()!r}: expected {what}, for example {option} 8:100,40:160") from None
        if not sep:
            raise BadInput(f"{option}: {item.strip()!r}: expected {what}, for example {option} 8:100,40:160")
    return out


def animation_from_args(args, scene) -> table.Animation:
    """The animation the options ask for (a motion option overrides the scene's [animation] table)."""
    from glintview.animate.motion import default_animation

    base = default_animation(scene)
    interp = args.interpolation or base.interpolation
    fps = args.fps or base.fps
    frames = args.frames
    where = scene.label
    if args.orbit is not None:
        return table.Animation("orbit", frames, fps, interp, orbit=table._number(args.orbit, "--orbit", "--orbit", -3600, 3600))
    if args.dolly is not None:
        a, sep, b = args.dolly.partition(":")
        if not sep or not a or not b:
            raise BadInput(f"--dolly: expected FROM:TO, two camera presets of {where} ({', '.join(scene.cameras)}); "
                           f"got {args.dolly!r}")
        for name in (a, b):
            scene.camera(name)
        return table.Animation("dolly", frames, fps, interp, dolly=(a, b))
    if args.path:
        if not base.camera:
            raise BadInput(f"--path: {where} has no camera keys; expected an [animation] table with "
                           f"camera = [ {{ time, position, target }}, ... ] (docs/scene-reference.md)")
        return table.Animation("camera", frames or (base.frames if base.motion == "camera" else None), fps, interp,
                               camera=base.camera)
    if args.light_path is not None:
        if args.light_path == "":
            if not base.light:
                raise BadInput(f"--light-path: {where} has no light keys; give them (--light-path 8:100,40:160) or "
                               f"declare [animation] light = [ {{ time, elevation, azimuth }}, ... ]")
            return table.Animation("light", frames or (base.frames if base.motion == "light" else None), fps, interp,
                                   light=base.light)
        pairs = _pairs(args.light_path, "--light-path", "ELEVATION:AZIMUTH in degrees")
        if len(pairs) < 2:
            raise BadInput(f"--light-path: expected two or more ELEVATION:AZIMUTH keys, got {args.light_path!r}")
        keys = tuple(table.LightKeyframe(float(i), table._number(e, "--light-path (elevation)", "--light-path", -90, 90),
                                         table._number(az, "--light-path (azimuth)", "--light-path", -360, 360))
                     for i, (e, az) in enumerate(pairs))
        return table.Animation("light", frames or table.DEFAULT_FRAMES, fps, interp, light=keys)
    if args.slide is not None:
        px = table._number(args.slide, "--slide", "--slide", 0.0, 64.0, lo_open=True)
        return table.Animation("slide", frames, fps, interp, slide=px)
    if args.ramp is not None:
        key, sep, rest = args.ramp.partition("=")
        a, sep2, b = rest.partition(":")
        if not sep or not sep2 or not key.strip():
            raise BadInput(f"--ramp: expected KEY=FROM:TO, for example material.density=1e5:1e8; got {args.ramp!r}")
        p = scene.registry.get(key.strip(), "--ramp")
        r = table.check_ramp(p.key, p.parse_text(a.strip(), "--ramp (from)"), p.parse_text(b.strip(), "--ramp (to)"),
                             scene.registry, "--ramp", p.key)
        return table.Animation("ramp", frames, fps, interp, ramp=r)
    return table.Animation(base.motion, frames or base.frames, fps, interp, base.orbit, base.dolly, base.slide,
                           base.ramp, base.camera, base.light)


def run(args) -> int:
    from glintview.animate import motion as motion_mod, panels as panels_mod
    from glintview.animate.progress import FrameProgress
    from glintview.animate.sequence import render_sequence
    from glintview.output import check_image_path
    from glintview.session import Session

    out = encode.check_output(args.output, args.frame_format)
    size = parse_size(args.size) if args.size else None
    if args.frames is not None and not 1 <= args.frames <= 100000:
        raise BadInput(f"--frames: expected a whole number in [1, 100000], got {args.frames}")
    if args.fps is not None and not 1.0 <= args.fps <= 240.0:
        raise BadInput(f"--fps: expected a number in [1, 240], got {args.fps:g}")
    map_path = check_image_path(args.flicker_map) if args.flicker_map else None
    if map_path is not None and map_path.suffix.lower() != ".png":
        raise BadInput(f"--flicker-map {map_path}: expected a .png file")
    with Session() as s:
        scene = s.load_scene(args.scene, args.set, None, args.method)
        scene.camera(args.camera)  # a bad preset: exit 2 before any GL work
        size = size or scene.size
        anim = animation_from_args(args, scene)
        motion = motion_mod.build(anim, scene, args.camera, size, anim.frames, anim.fps)
        if args.frames:
            motion = motion.with_frames(args.frames)
        if map_path is not None:
            if motion.kind != "slide":
                raise BadInput(f"--flicker-map: needs --slide on a probe scene (the exact model's expected change "
                               f"is known only for the probe's slide, docs/accuracy.md section 4); the motion is "
                               f"{motion.describe}")
            if size[0] != size[1]:
                raise BadInput(f"--flicker-map: the probe's measurement view is square; got --size {size[0]}x{size[1]}")
            if motion.frames < 2:
                raise BadInput("--flicker-map: needs two frames or more")
        shown = panels_mod.panels(s.catalog, scene, args.compare, args.layout)
        writer = encode.open_writer(out, anim.fps, args.frame_format, motion.frames)
        progress = FrameProgress(motion.frames, enabled=not args.quiet)
        result = render_sequence(s, shown, motion, size, writer, args.camera, args.layout, args.counter, progress,
                                 ndf=map_path is not None)
    names = " | ".join(p.name for p in shown)
    if result.path is None:
        print("glintview: interrupted before the first frame: nothing written", file=sys.stderr)
        return 130
    w, h = result.size
    pad = " (padded to even for yuv420p)" if result.padded else ""
    what = f"{result.frames} frames" if not result.interrupted else f"the {result.frames} frames rendered of {result.total}"
    print(f"wrote {result.path} ({what}, {w}x{h}{pad}, {anim.fps:g} fps; {motion.describe}; {names})")
    if map_path is not None and result.ndf and result.frames >= 2:
        from glintview.flickermap import flicker_map, write_flicker_map

        maps = [(p.name, flicker_map(x, motion.delta)) for p, x in zip(shown, result.ndf)]
        title = f"{scene.name}: {motion.describe}, {result.frames} frames (delta = {motion.delta:.3f})"
        write_flicker_map(map_path, maps, title)
        ratios = ", ".join(f"{n} {m.pooled.ratio:.2f}" for n, m in maps)
        print(f"wrote {map_path} (flicker ratio {ratios}; exact model 1, reseeding {1 / motion.delta:.2f})")
    if result.interrupted:
        print("glintview: interrupted: the file holds the frames rendered so far", file=sys.stderr)
        return 130
    return 0
