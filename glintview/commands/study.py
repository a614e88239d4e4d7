"""Speed against accuracy, and stability where glint methods fail (ACCURACY.md sections 3 to 5).

Measures every glint method and setting on the probe scene, and writes four
charts (PNG), the data (study.json) and a short report (report.md) naming
the command that made them. A progress display goes to stderr. The full
study takes a few minutes on llvmpipe; --quick runs thin sweeps at 64 px
(under a minute) for a look, not for the record.
"""

import shlex
from pathlib import Path

from glintview.errors import BadInput

NAME = "study"
HELP = "measure every method's cost, accuracy and stability; write charts, JSON and a report"


def configure(p):
    p.add_argument("-o", "--output", default="docs/study", metavar="DIR",
                   help="folder for the charts, study.json and report.md (default docs/study; created if missing)")
    p.add_argument("--quick", action="store_true", help="thin sweeps at 64 px: a quick look, not the record")
    p.add_argument("--only", action="append", default=[], metavar="POINT",
                   help="measure only this point (repeatable; smooth, the cost reference, is always measured)")
    p.add_argument("--replot", action="store_true",
                   help="measure nothing: re-make the charts and report.md of DIR from its study.json")


def run(args) -> int:
    from glintview import study
    from glintview.session import Session

    out = Path(args.output)
    if args.replot:
        data = study.replot(out)
        print(f"re-made {out}/report.md and {len(study.CHARTS)} charts from {out}/study.json")
        return 0
    if out.exists() and not out.is_dir():
        raise BadInput(f"{out}: exists and is not a folder")
    if not out.exists() and not out.parent.exists():
        raise BadInput(f"{out}: its parent folder {out.parent} does not exist")
    command = "glintview study -o " + shlex.quote(args.output) + (" --quick" if args.quick else "") + \
        "".join(f" --only {shlex.quote(k)}" for k in args.only)
    with Session() as s:
        data = study.run_study(s, out, study.QUICK if args.quick else study.Settings(), command,
                               only=args.only or None)
    print(f"wrote {out}/report.md, study.json and {len(study.CHARTS)} charts "
          f"({len(data['points'])} points, {data['runtime_s']:.0f} s)")
    return 0
