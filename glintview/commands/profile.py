"""Where a glint method's shading time goes: each part removed in turn and timed in one run (glintview/profile.py)."""

import sys

NAME = "profile"
HELP = "time a method with each of its parts removed in turn (the breakdown in docs/bench.md)"


def configure(p):
    p.add_argument("scenes", nargs="*", metavar="SCENE", default=["fullscreen", "snow"],
                   help="scene files or names (default: fullscreen snow)")
    p.add_argument("--method", default="zk16", help="the method to profile (default zk16; also fpp)")
    p.add_argument("--camera", nargs="+", default=["isotropic", "grazing"], help="camera presets (default: both)")
    p.add_argument("--size", default="480x270", metavar="WxH", help="image size (default 480x270)")
    p.add_argument("--rounds", type=int, default=3, help="frames per variant; the minimum is kept (default 3)")


def run(args) -> int:
    from glintview.scene import parse_size
    from glintview.errors import BadInput
    from glintview.profile import profile

    size = parse_size(args.size, "--size")
    if not 1 <= args.rounds <= 50:
        raise BadInput(f"--rounds {args.rounds}: expected 1 to 50 frames per variant")
    print(f"# profile of {args.method}, {size[0]}x{size[1]}, wall time of whole frames (ctx.finish), "
          f"minimum of {args.rounds} interleaved frames per variant\n")
    print("| scene | camera | frame ms | smooth ms | part removed | frame ms without | saved | share |")
    print("|---|---|---:|---:|---|---:|---:|---:|")
    for scene in args.scenes:
        for camera in args.camera:
            full, smooth, shares = profile(scene, args.method, camera, size, args.rounds)
            for i, sh in enumerate(shares):
                lead = f"| {scene} | {camera} | {full:.1f} | {smooth:.1f} " if i == 0 else "| | | | "
                print(f"{lead}| {sh.name}: {sh.what} | {sh.ms:.1f} | {sh.saved_ms:+.1f} | {sh.share:.0%} |")
            sys.stdout.flush()
    return 0
