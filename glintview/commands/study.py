"""Speed against accuracy, and stability where glint methods fail (docs/accuracy.md sections 3 to 5).

Measures every glint method and setting on the probe scene, and writes four
charts (PNG), the data (study.json) and a short report (report.md) naming
the command that made them, into out/study unless -o names another folder
(created with its parents). The committed figures in docs/study are
regenerated only on purpose: `make docs`. A progress display goes to
stderr. The full study takes about a quarter of an hour on llvmpipe with
two cores (README.md gives measured times); --quick runs thin sweeps at
64 px (about a minute) for a look, not for the record.
"""

import os
import shlex
from pathlib import Path

from glintview.errors import BadInput

NAME = "study"
DEFAULT_OUTPUT = "out/study"
HELP = "measure every method's cost, accuracy and stability; write charts, JSON and a report"


def configure(p):
    p.add_argument("-o", "--output", default=DEFAULT_OUTPUT, metavar="DIR",
                   help=f"folder for the charts, study.json and report.md (default {DEFAULT_OUTPUT}; created with its "
                        f"parents if missing; `make docs` writes the committed docs/study)")
    p.add_argument("--quick", action="store_true", help="thin sweeps at 64 px: a quick look, not the record")
    p.add_argument("--only", action="append", default=[], metavar="POINT",
                   help="measure only this point (repeatable; smooth, the cost reference, is always measured)")
    p.add_argument("--replot", action="store_true",
                   help="measure nothing: re-make the charts and report.md of DIR from its study.json")


def check_output_folder(out: Path) -> None:
    """``out`` is a folder, or can be made one (its parents too): else BadInput before any measurement."""
    if out.exists() and not out.is_dir():
        raise BadInput(f"{out}: exists and is not a folder")
    ancestor = out
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise BadInput(f"{out}: cannot be created: {ancestor} is not a folder")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise BadInput(f"{out}: cannot be written: no write permission in {ancestor}")


def run(args) -> int:
    from glintview import study
    from glintview.session import Session

    out = Path(args.output)
    if args.replot:
        data = study.replot(out)
        print(f"re-made {out}/report.md and {len(study.CHARTS)} charts from {out}/study.json")
        return 0
    check_output_folder(out)
    command = "glintview study -o " + shlex.quote(args.output) + (" --quick" if args.quick else "") + \
        "".join(f" --only {shlex.quote(k)}" for k in args.only)
    with Session() as s:
        data = study.run_study(s, out, study.QUICK if args.quick else study.Settings(), command,
                               only=args.only or None)
    print(f"wrote {out}/report.md, study.json and {len(study.CHARTS)} charts "
          f"({len(data['points'])} points, {data['runtime_s']:.0f} s)")
    return 0
