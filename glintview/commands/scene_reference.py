"""Print the scene-file reference: every table and key a scene file accepts, generated from the
declarations (docs/scene-reference.md is this command's output for the shipped method files)."""

import sys
from pathlib import Path

from glintview import paths
from glintview.output import atomic_write_bytes
from glintview.registry import catalog as make_catalog

NAME = "scene-reference"
HELP = "print every table and key of a scene file (the source of docs/scene-reference.md)"


def configure(p):
    p.add_argument("-o", "--output", metavar="FILE", help="write to FILE (atomically) instead of standard output")
    p.add_argument("--method", action="append", metavar="NAME",
                   help="only these method files' switches (default: every method file found)")


def run(args) -> int:
    from glintview.scene_reference import reference

    cat = make_catalog(paths.shaders_root())
    for m in args.method or ():
        cat.check_method(m, "--method")
    text = reference(cat, args.method)
    if args.output:
        atomic_write_bytes(Path(args.output), text.encode("utf-8"))
        print(f"wrote {args.output}", file=sys.stderr)
    else:
        sys.stdout.write(text)
    return 0
