"""Measure a glint method against the exact model (docs/accuracy.md) on the probe scene.

One row per sweep point: the exact model's N, P_g and N P_g, and the
measured bias (with its standard error from batch means), contrast ratio
and zero-fraction error. Density randomisation is switched off unless set,
since the exact figures assume a fixed density.
"""

import json
import sys

from glintview.probe import default_sweep, run_sweep
from glintview.session import Session

NAME = "stats"
HELP = "measure a method against the exact statistics on the probe scene"


def configure(p):
    p.add_argument("--scene", default="probe", help="a probe scene (default: scenes/probe.toml)")
    p.add_argument("--method", metavar="NAME", help="glint method, a file of shaders/glints/ (as --set material.method=NAME)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a parameter (repeatable)")
    p.add_argument("--size", type=int, default=128, help="image width and height in pixels (default 128)")
    p.add_argument("--repeats", type=int, help="independent images per point (default: enough for a 0.4%% standard error)")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")


def _key(changes):
    return ", ".join(f"{k.split('.')[-1]}={_fmt(v)}" for k, v in changes.items())


def _fmt(v):
    if isinstance(v, tuple):
        return "[" + ",".join(f"{x:.3g}" for x in v) + "]"
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def run(args) -> int:
    from glintview.errors import BadInput

    if not 8 <= args.size <= 2048:
        raise BadInput(f"--size {args.size}: expected an image width from 8 to 2048 pixels")
    if args.repeats is not None and not 1 <= args.repeats <= 64:
        raise BadInput(f"--repeats {args.repeats}: expected 1 to 64 images per point")
    with Session() as s:
        base = s.load_scene(args.scene, args.set, {"material.density_randomization": 0.0}
                            if not any(a.startswith("material.density_randomization") for a in args.set) else None,
                            args.method)
        if not base.is_probe:
            raise BadInput(f"{base.label}: stats needs a probe scene (a [probe] table)")
        progress = (lambda i, n: print(f"\r  point {i}/{n}", end="", file=sys.stderr, flush=True)) if sys.stderr.isatty() else None
        points = run_sweep(s, base, default_sweep(base.values), args.size, args.repeats, progress)
        if progress:
            print(file=sys.stderr)
    method = base.values["material.method"]
    if args.json:
        print(json.dumps({"method": method, "size": args.size, "repeats": args.repeats, "points": [
            {"changes": {k: list(v) if isinstance(v, tuple) else v for k, v in p.changes.items()},
             "N": p.model.N, "P_g": p.model.P_g, "expected": p.model.expected, "sigma_exact": p.model.sigma,
             "p_zero": p.model.p_zero, **p.figures.as_dict()} for p in points]}, indent=1))
        return 0
    print(f"method {method}, {args.size}x{args.size} px, {args.repeats or 'adaptive'} image(s) per point")
    head = (f"{'point':<34} {'N':>10} {'P_g':>8} {'N P_g':>9} {'bias':>8} {'+-se':>7} {'contrast':>8} {'zero err':>9} "
            f"{'corr u':>7} {'corr v':>7} {'corr d':>7} {'+-se':>6}")
    print(head)
    print("-" * len(head))
    worst = worst_corr = 0.0
    for p in points:
        f, m = p.figures, p.model
        worst = max(worst, abs(f.bias))
        worst_corr = max(worst_corr, f.correlation_max / f.correlation_se if f.correlation_se > 0 else 0.0)
        flag = "" if f.finite else "  NON-FINITE"
        print(f"{_key(p.changes):<34} {m.N:>10.4g} {m.P_g:>8.4f} {m.expected:>9.4g} {f.bias:>+8.4f} {f.bias_se:>7.4f} "
              f"{f.contrast:>8.3f} {f.zero_fraction_error:>+9.4f} {f.correlation_u:>+7.3f} {f.correlation_v:>+7.3f} "
              f"{f.correlation_diagonal:>+7.3f} {f.correlation_se:>6.3f}{flag}")
    print(f"largest |bias| over the sweep: {worst:.4f}; largest neighbour correlation: {worst_corr:.1f} standard errors")
    return 0
