"""The study's markdown report: the table, the findings and what would close the gaps."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from glintview.animate.exhibits import exhibits_markdown
from glintview.output import atomic_write_bytes
from glintview.study.results import _f, load_data, point_by_key, table_rows
from glintview.study.charts import _finite, write_charts
from glintview.study.points import COST_EXTENT, PARALLEL_MIN




# --------------------------------------------------------------------- report
TABLE_HEAD = ["point", "cost 0°", "cost 75°", "accuracy error", "max abs bias", "contrast range (sweep)",
              "transition dip / peak", "flicker", "burstiness (events/step)", "tail defects",
              "neighbour correlation (max)", "level bias -2..+2: contrast"]


def _commentary(data: dict) -> list[str]:
    """Observations computed from the figures, so the words cannot drift from the numbers."""
    P = lambda k: point_by_key(data, k)  # noqa: E731
    out = []
    z = P("zk16")
    if z is None:
        return out
    zs = z["accuracy"]["summary"]
    c0, c1 = z["cost"].get("tilt0", {}), z["cost"].get("tilt75", {})
    nv = P("naive")
    line = (f"- **Cost.** zk16 at its defaults costs {_f(c0.get('ratio'), '{:.1f}')}x the smooth pass head-on and "
            f"{_f(c1.get('ratio'), '{:.1f}')}x at 75 degrees ({_f(c0.get('ms'), '{:.1f}')} and "
            f"{_f(c1.get('ms'), '{:.1f}')} ms at {data['settings']['cost_size']} px on this renderer)")
    if nv:
        line += f"; the per-pixel draw of the naive method {_f(nv['cost'].get('tilt0', {}).get('ratio'), '{:.1f}')}x"
    same = [p for p in data["points"] if p["group"] in ("zk16", "half-vector grid", "ablation", "improvement")]
    spans = []
    for tag in ("tilt0", "tilt75"):
        r = [p["cost"][tag]["ratio"] for p in same if _finite(p["cost"].get(tag, {}).get("ratio"))]
        if r:
            spans.append(f"{min(r):.1f} to {max(r):.1f}x at {tag[4:]} degrees")
    rep = [abs(h[0] - h[1]) / ((h[0] + h[1]) / 2) for p in data["points"] for c in p["cost"].values()
           for h in [c.get("half_ratios") or [math.nan, math.nan]] if _finite(h[0]) and _finite(h[1]) and h[0] + h[1] > 0]
    if spans:
        line += (". The switches that leave the work per cell alike (swizzle, half-vector offset and cell width, "
                 "coverage and blend rules, density randomisation) span " + " and ".join(spans))
        if rep:
            line += (f"; the two halves of this run's rounds agree to {100 * float(np.median(rep)):.0f}% (median) and "
                     f"{100 * max(rep):.0f}% (worst) per point, so only larger differences rank the points")
        flagged = sorted({p["key"] for p in data["points"] for c in p["cost"].values() if c.get("contended")})
        if flagged:
            line += ("; measured from contended frames (other processes held cores throughout, so their wall time "
                     "includes that load): " + ", ".join(f"`{k}`" for k in flagged))
        line += (". Of the switches, only the maximum anisotropy changes the work much: it sets the cost at grazing "
                 "angles")
    out.append(line + ".")
    out.append(f"- **Bias.** zk16 at its defaults stays within {zs['max_abs_bias'] * 100:.2f}% of the smooth BRDF at "
               f"every one of the {zs['points']} sweep points (worst {zs['max_abs_bias_over_se']:.1f} standard "
               f"errors); the acceptance bound is 2%.")
    if z.get("counts"):
        rows = z["counts"] + (z.get("counts_mid") or [])
        whole = [r["contrast"] for r in z["counts"]]
        mid = [r["contrast"] for r in z.get("counts_mid") or []]
        dense = [r for r in z["counts"] if r["expected"] > 1e4 * 0.99]
        line = (f"- **Sparse to dense.** From N P_g = {min(r['expected'] for r in rows):.2g} to "
                f"{max(r['expected'] for r in rows):.2g} the bias stays within "
                f"{max(abs(r['bias']) for r in rows) * 100:.2f}%, the contrast ratio at a whole level within "
                f"{min(whole):.3f} to {max(whole):.3f}")
        if mid:
            line += f" (mid-transition {min(mid):.3f} to {max(mid):.3f}: the blend's dip at every count)"
        if dense:
            line += f"; at N P_g = 1e4 the bias is {dense[0]['bias'] * 100:+.3f}% (convergence: within 1%)"
        out.append(line + ".")
    if z.get("offsets"):
        rows = z["offsets"]
        out.append(f"- **Far from the origin.** Up to a texture offset of "
                   f"{max(r['changes']['probe.uv_offset'] for r in rows):.0e} every image is finite and the bias stays "
                   f"within {max(abs(r['bias']) for r in rows) * 100:.2f}%, the contrast within "
                   f"{min(r['contrast'] for r in rows):.3f} to {max(r['contrast'] for r in rows):.3f} (cell indices "
                   f"are exact integers from the split offset).")
    zd = z["transition"]["dip"]
    ns, sp, spn, w = P("zk16-noswizzle"), P("zk16-split"), P("zk16-split-noswizzle"), P("zk16-weight")
    line = (f"- **Level transitions (shortfall).** The talk's linear blend of two levels smears: the contrast ratio "
            f"falls to {zd['deepest']:.3f} mid-transition (log2 footprint {zd['at_lod']:.2f}) with the swizzle")
    if ns:
        line += (f" and to {ns['transition']['dip']['deepest']:.3f} without it (0.71 is predicted for two "
                 f"independent levels blended 50/50): the swizzle helps, but does not remove the dip")
    out.append(line + ".")
    if spn:
        d = spn["transition"]["dip"]
        out.append(f"- **Split blend (improvement).** `level_blend=split` without the swizzle counts disjoint shares "
                   f"(1 - t, t) of the footprint's microdetails in the two levels, so the count keeps the exact "
                   f"variance at every t: its contrast ratio stays within {d['deepest']:.3f} to {d['highest']:.3f} "
                   f"over the two octaves, against {zd['deepest']:.3f} to {zd['highest']:.3f} for the default.")
    if sp:
        d = sp["transition"]["dip"]
        out.append(f"- **Split with the swizzle (shortfall).** The swizzle makes the two levels' random numbers "
                   f"coincide for a child and its parent, so the two shares are not independent: the contrast "
                   f"overshoots to {d['highest']:.3f}. The split needs independent levels; the swizzle and the split "
                   f"do not combine, and the default (linear + swizzle) is not variance-preserving.")
    zf = z["flicker"]
    cfg = ", ".join(f"{c['config']} {c['ratio']:.2f}" for c in zf["configs"])
    line = (f"- **Temporal flicker (shortfall, in the stable direction).** zk16's flicker ratio is {zf['ratio']:.2f} "
            f"({cfg}), below the exact model's 1: as the footprint slides, a partly covered cell's count follows its "
            f"coverage through one fixed quantile, so a count changes by less than the microdetails entering and "
            f"leaving the footprint would change it (the image is temporally smoother than the exact law: no "
            f"flicker, but the sparkle moves less than it should)")
    if w:
        line += f"; the talk's coverage weighting is smoother still ({w['flicker']['ratio']:.2f})"
    out.append(line + ".")
    if nv:
        rs = np.mean([c["reseed_ratio"] for c in nv["flicker"]["configs"]])
        out.append(f"- **Per-pixel reseeding.** The naive method's flicker ratio is {nv['flicker']['ratio']:.2f} "
                   f"({nv['flicker']['ratio'] / zf['ratio']:.1f}x zk16's; 1/delta averages {rs:.2f} over the same "
                   f"configurations): every frame is a new draw. Its static figures are exact "
                   f"(accuracy error {nv['accuracy']['summary']['accuracy_error']:.3f}): only stability tells it apart.")
    nh = P("zk16-nohvoffset")
    if nh:
        b0, b1 = z["burstiness"], nh["burstiness"]
        out.append(f"- **Half-vector offset.** Over the 24 degree light sweep, zk16's events are spread evenly "
                   f"(burstiness {b0['burstiness']:.2f}, {b0['mean_event_fraction'] * 100:.1f}% of pixels per step); "
                   f"without the per-cell offset of the half-vector grid, glints change together at the cell "
                   f"boundaries (burstiness {b1['burstiness']:.2f}, {b1['burstiness'] / b0['burstiness']:.1f}x).")
    a1 = P("zk16-aniso1")
    if a1:
        tilt_rows = [r for r in a1["accuracy"]["sweep"] if r["axis"] == "tilt"]
        worst = min(tilt_rows, key=lambda r: r["contrast"]) if tilt_rows else None
        c1 = a1["cost"].get("tilt75", {}).get("ratio")
        out.append(f"- **Anisotropic sampling.** Without it (max anisotropy 1) the footprint is the square of its long "
                   f"side: cheaper at 75 degrees ({_f(c1, '{:.1f}')}x against {_f(z['cost'].get('tilt75', {}).get('ratio'), '{:.1f}')}x) but "
                   + (f"smeared at grazing angles (contrast {worst['contrast']:.2f} at tilt "
                      f"{worst['changes'].get('probe.tilt', 0):.0f})" if worst else "smeared at grazing angles")
                   + f"; summary error {a1['accuracy']['summary']['accuracy_error']:.3f} against "
                   f"{zs['accuracy_error']:.3f}. Maximum anisotropy 8 and 16 differ only where the footprint is "
                   f"more than 8:1 (tilt 86.4 in the sweep).")
    dn = P("zk16-density")
    if dn:
        s = dn["accuracy"]["summary"]
        out.append(f"- **Density randomisation** (hollow marker) is judged against the fixed-density law it does not "
                   f"follow: its bias ({s['max_abs_bias'] * 100:.2f}% at worst) is meaningful, its contrast "
                   f"({s['contrast_min']:.2f} to {s['contrast_max']:.2f} against the fixed-density sigma; against the "
                   f"mixture between {s['contrast_bracket'][0]:.2f} and {s['contrast_bracket'][1]:.2f}) and its "
                   f"accuracy error are not a defect measure.")
    defects = [(p["key"], p["accuracy"]["summary"]["tail_defects"]) for p in data["points"]
               if p["accuracy"]["summary"]["tail_defects"]]
    if defects:
        glinty = [p for p in data["points"] if p["fixed_density"] and p["key"] != "smooth"]
        total = sum(p["accuracy"]["summary"]["pixels"] for p in glinty) / max(1, len(glinty))
        out.append("- **Tail defects (shortfall).** Some pixels hold counts the exact law rules out (a Poisson "
                   "Chernoff bound on their tail below 1e-15): " + ", ".join(f"`{k}` {n}" for k, n in defects) + f" of about "
                   f"{total:.2g} pixels per point. (An earlier u01() could return exactly 1.0, which sent the "
                   f"inverse-CDF walk to its cap: a firefly per ~1e7 draws; it now stays inside (0, 1) and the walk "
                   f"stops once the remaining mass is below float resolution. Any count here is a new defect.)")
    return out


def _suggestions(data: dict) -> list[str]:
    P = lambda k: point_by_key(data, k)  # noqa: E731
    out = []
    z, pts, best = P("zk16"), P("zk16-points"), P("zk16-points-split")
    if best and z:
        ba, za = best["accuracy"]["summary"], z["accuracy"]["summary"]
        out.append(f"- `coverage=points` with `level_blend=split` and `swizzle=false` is the most faithful zk16 "
                   f"setting measured: summary error {ba['accuracy_error']:.3f} against {za['accuracy_error']:.3f} for "
                   f"the defaults, flicker ratio {best['flicker']['ratio']:.2f} against {z['flicker']['ratio']:.2f} "
                   f"(exact model: 1), at {_f(best['cost'].get('tilt0', {}).get('ratio'), '{:.1f}')}x the smooth pass "
                   f"head-on against {_f(z['cost'].get('tilt0', {}).get('ratio'), '{:.1f}')}x. The defaults stay the "
                   f"talk's (linear blend with the swizzle), so that the method of the talk is what `zk16` means; "
                   f"set the three switches for the faithful variant "
                   f"(`--set material.zk16.coverage=points --set material.zk16.level_blend=split "
                   f"--set material.zk16.swizzle=false`).")
    if pts and z:
        out.append(f"- `coverage=points` alone raises the flicker ratio from {z['flicker']['ratio']:.2f} to "
                   f"{pts['flicker']['ratio']:.2f}: a partly covered cell's reflecting microdetails sit at fixed places "
                   f"and enter or leave the footprint one by one. What keeps it below 1: cells with more than 16 "
                   f"reflecting microdetails thin their count by one fixed-quantile draw, and the two levels' blend.")
    out.append("- The flicker ratio of the dense regime would reach 1 with an explicit point walk for every count "
               "(costly) or a spatially ordered thinning (the count of the first w of the cell along a hashed "
               "space-filling order), left for later.")
    return out


def _counted_share(data: dict) -> str:
    n = sum(c.get("frames", 0) for p in data["points"] if p["key"] != "smooth" for c in p["cost"].values())
    k = sum(c.get("frames_counted", 0) for p in data["points"] if p["key"] != "smooth" for c in p["cost"].values())
    return f"{100 * k / n:.0f}%" if n else "none"


def _section(heading: str, body: list[str]) -> list[str]:
    """A heading with its lines, or nothing where a partial study (--only) has nothing to say."""
    return [heading, "", *body, ""] if body else []


def report_markdown(data: dict) -> str:
    git = data.get("git") or {}
    lines = [
        "# Speed against accuracy, and stability where glint methods fail",
        "",
        f"Made by `{data['command']}` on {data['date']}, git {git.get('commit') or 'unknown'}"
        f"{' (with uncommitted changes)' if git.get('dirty') else ''}.",
        f"Renderer: {data['renderer']} (OpenGL {data['gl_version']}); timer: {data['timer']}. "
        f"Runtime: {data['runtime_s']:.0f} s of measurement. Load average (1, 5, 15 min) before the cost "
        f"stage {(data.get('load_average') or {}).get('before_cost')}, after it "
        f"{(data.get('load_average') or {}).get('after_cost')}, on {(data.get('load_average') or {}).get('cpus')} CPUs.",
        "",
        "Figures as docs/accuracy.md sections 3 to 5 define them, on scenes/probe.toml (density randomisation off "
        "unless the point sets it). "
        f"Accuracy and stability images are {data['settings']['size']} px square; each sweep point renders enough "
        f"independent images for a {data['settings']['target_se'] * 100:.1f}% standard error of the bias. "
        f"Cost: wall-clock shading-pass time at {data['settings']['cost_size']} px over "
        f"{data['settings']['cost_rounds']} rounds of {data['settings']['cost_frames']} frames, each frame right "
        "after a frame of the smooth BRDF; the median over the frames that ran with the renderer's threads in "
        f"parallel (process CPU time at least {PARALLEL_MIN:g}x wall time: other processes on this shared machine "
        f"take cores for seconds at a time; {_counted_share(data)} of the frames qualified), divided by the median "
        "of the smooth frames beside them (same run, same tilt); the "
        f"probe's extent is {COST_EXTENT:.3g}x its default so that the level of detail lies mid-way between two "
        "levels (at a whole level zk16 evaluates one level only), and at tilt 75 the light is 10 degrees above "
        "the view's mirror direction.",
        "",
        "| " + " | ".join(TABLE_HEAD) + " |",
        "| " + " | ".join("---" for _ in TABLE_HEAD) + " |",
    ]
    lines += ["| " + " | ".join(r) + " |" for r in table_rows(data)]
    lines += [
        "",
        "*: the exact model's fixed density does not hold for this point (see below). †: cost measured from "
        "contended frames (other processes held cores throughout). "
        "Columns: cost as a ratio to the smooth pass; accuracy error = mean over the sweep of |bias| + |ln contrast| "
        "(smooth: contrast 0, error inf); contrast range over the sweep; transition dip / peak = smallest / largest "
        "contrast ratio over two octaves of level of detail at a fixed N P_g; flicker = mean flicker ratio of three "
        "configurations (exact model 1, per-pixel reseeding about 1/delta); burstiness = most events at one light "
        "step over the mean, with the mean share of pixels that have an event per step; tail defects = pixels "
        "the exact law rules out; neighbour correlation = the largest |correlation| of X between pixels one step "
        "apart (u, v, diagonal) over the sweep, and its size in standard errors under independence (exact model "
        "0); level bias = the contrast's range over level biases -2 to +2 at one footprint mid-way between levels "
        "and its largest change from bias 0 in standard errors (methods with a level bias; a method that models "
        "one fixed set of microdetails does not move).",
        "",
        "## Charts",
        "",
        "![cost against accuracy](chart1_cost_accuracy.png)",
        "",
        "![cost against flicker](chart2_cost_flicker.png)",
        "",
        "![level transitions](chart3_level_transitions.png)",
        "",
        "![count and offset](chart4_count_offset.png)",
        "",
        *exhibits_markdown(data.get("exhibits", [])),
        *_section("## Where zk16 falls short of the ideal (contrast 1, flicker 1), and what the split blend improves",
                  _commentary(data)),
        "## What would close the remaining gaps",
        "",
        *_suggestions(data),
        "",
        "## Points",
        "",
    ]
    for p in data["points"]:
        ch = ", ".join(f"{k}={v}" for k, v in p["changes"].items())
        lines.append(f"- `{p['key']}`: {p['label']} ({ch}){'. ' + p['note'] if p['note'] else ''}")
    lines += ["", "The data behind every chart and table: `study.json` (non-finite numbers as \"inf\" or null).", ""]
    return "\n".join(lines)


def replot(folder: str | Path) -> dict:
    """Re-make the charts and report.md of a folder from its study.json, measuring nothing."""
    folder = Path(folder)
    data = load_data(folder / "study.json")
    write_outputs(data, folder)
    return data


def write_outputs(data: dict, out: Path) -> None:
    write_charts(data, out)
    atomic_write_bytes(out / "report.md", report_markdown(data).encode("utf-8"))


# --------------------------------------------------------------------- report
