"""The study's four charts (matplotlib, Agg)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from glintview.study.points import COST_TILTS, FLICKER_CONFIGS
from glintview.study.results import _f




# --------------------------------------------------------------------- charts
CHARTS = ("chart1_cost_accuracy.png", "chart2_cost_flicker.png", "chart3_level_transitions.png",
          "chart4_count_offset.png")

_GROUP_STYLE = {
    "zk16": ("o", 9), "anisotropy": ("s", 6), "half-vector grid": ("^", 7), "ablation": ("D", 6),
    "improvement": ("P", 8), "method": ("X", 8),
}
_COLOURS = {
    "zk16": "#1f77b4", "zk16-aniso1": "#9ecae1", "zk16-aniso2": "#6baed6", "zk16-aniso4": "#4292c6",
    "zk16-aniso8": "#08519c", "zk16-hv0.5": "#74c476", "zk16-hv2": "#238b45", "zk16-noswizzle": "#d62728",
    "zk16-nohvoffset": "#ff7f0e", "zk16-density": "#8c564b", "zk16-weight": "#e377c2", "zk16-split": "#9467bd",
    "zk16-split-noswizzle": "#5e3c99", "zk16-points": "#17becf", "zk16-points-split": "#2ca02c",
    "naive": "#000000", "smooth": "#7f7f7f",
}
_EXTRA = ("#17becf", "#bcbd22", "#aec7e8", "#ffbb78", "#98df8a", "#c5b0d5")


def _style(p: dict, i: int) -> dict:
    marker, ms = _GROUP_STYLE.get(p["group"], ("h", 7))
    if p["key"] == "smooth":
        marker = "v"
    colour = _COLOURS.get(p["key"], _EXTRA[i % len(_EXTRA)])
    face = "none" if not p["fixed_density"] else colour
    return {"marker": marker, "markersize": ms, "color": colour, "markerfacecolor": face}


def _num(x) -> float:
    if x is None:
        return math.nan
    if isinstance(x, str):
        return float(x)
    return float(x)


def _finite(x) -> bool:
    return math.isfinite(_num(x))


def _axes_fraction(ax, x: float, y: float) -> tuple[float, float]:
    """Where (x, y) lies in ax's axes fraction (log axes respected), for keeping labels apart."""
    def frac(v, lim, log):
        lo, hi = lim
        if log:
            v, lo, hi = math.log10(max(v, 1e-30)), math.log10(lo), math.log10(hi)
        return (v - lo) / (hi - lo) if hi != lo else 0.5
    return (frac(x, ax.get_xlim(), ax.get_xscale() == "log"), frac(y, ax.get_ylim(), ax.get_yscale() == "log"))


def _cost_panels(data: dict, fig, y_of, y_label: str, log_y: bool, top_note, refs=()):
    """One panel per cost tilt: each point at (cost ratio, y); points off the scale (an infinite error,
    no flicker ratio) at the top edge with a note. Labels are written where they do not crowd another
    label; the legend at the right names every point."""
    axes = np.atleast_1d(fig.subplots(1, len(COST_TILTS), sharey=True))
    ys = [y_of(p) for p in data["points"]]
    finite = [y for y in ys if _finite(y) and y > 0]
    lo, hi = (min(finite), max(finite)) if finite else (0.1, 1.0)
    ceiling = hi * (3.0 if log_y else 1.15)
    handles = {}
    for ax, tilt in zip(axes, COST_TILTS):
        tag = f"tilt{tilt:g}"
        placed = []
        xs = [_num(p["cost"].get(tag, {}).get("ratio")) for p in data["points"]]
        fx = [x for x in xs if _finite(x) and x > 0]
        if fx:  # linear: the zk16 settings differ by tens of percent, which a log axis crowds together
            ax.set_xlim(0.0, max(fx) * 1.12)
        if log_y:
            ax.set_yscale("log")
            ax.set_ylim(lo / 2.0, ceiling * 1.8)
        # zk16 at its defaults is always labelled; the others where there is room
        order = sorted(range(len(data["points"])), key=lambda i: (data["points"][i]["key"] != "zk16", i))
        for i in order:
            p, c, y = data["points"][i], xs[i], ys[i]
            if not _finite(c):
                continue
            st = _style(p, i)
            on_scale = _finite(y) and (y > 0 or not log_y)
            yy = y if on_scale else ceiling
            (h,) = ax.plot([c], [yy], linestyle="none", **(st if on_scale else {**st, "marker": "^"}),
                           clip_on=on_scale, label=p["key"])
            handles.setdefault(p["key"], h)
            text = p["key"].replace("zk16-", "") if on_scale else top_note(p)
            pos = _axes_fraction(ax, c, yy)
            if on_scale and any(abs(pos[0] - q[0]) < 0.09 and abs(pos[1] - q[1]) < 0.045 for q in placed):
                continue  # crowded: the legend names it
            placed.append(pos)
            ax.annotate(text, (c, yy), textcoords="offset points", xytext=(6, 3 if on_scale else -4), fontsize=7,
                        color=st["color"])
        for value, text, style in refs:
            ax.axhline(value, color="0.4", linestyle=style, linewidth=0.9)
            ax.annotate(text, (1.0, value), xycoords=("axes fraction", "data"), xytext=(-4, 3),
                        textcoords="offset points", ha="right", fontsize=7, color="0.3")
        ax.set_xlabel(f"cost: shading pass / smooth shading pass\n({tag.replace('tilt', 'tilt ')} deg, "
                      f"{data['settings']['cost_size']} px, {data.get('timer', '')})", fontsize=8)
        ax.set_title("head-on" if tilt == 0 else f"grazing ({tilt:g} deg)", fontsize=9)
        ax.grid(True, which="both", alpha=0.25)
        ax.tick_params(labelsize=8)
    axes[0].set_ylabel(y_label, fontsize=9)
    keys = [p["key"] for p in data["points"] if p["key"] in handles]
    fig.legend([handles[k] for k in keys], keys, loc="center right", fontsize=7, frameon=False, numpoints=1)
    return axes


def _caption(fig, data: dict) -> None:
    fig.text(0.01, 0.005, f"{data['command']} | {data['renderer']} | {data['date']} | "
             f"git {str((data.get('git') or {}).get('commit') or '?')[:10]}", fontsize=6, color="0.4")


def _finish(fig, data: dict, path: Path, title: str, dpi: int = 110, rect=(0, 0.02, 0.86, 0.96)) -> None:
    """Title, caption (command, renderer, date, commit), layout, save, close: every chart alike."""
    import matplotlib.pyplot as plt

    fig.suptitle(title, fontsize=10)
    _caption(fig, data)
    fig.tight_layout(rect=rect)
    import io

    from glintview.output import atomic_write_bytes

    buf = io.BytesIO()
    fig.savefig(buf, dpi=dpi, format=Path(path).suffix.lstrip(".") or "png")
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())


def chart_cost_accuracy(data: dict, path: Path) -> None:
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(12.5, 5.4))
    _cost_panels(data, fig, lambda p: _num(p["accuracy"]["summary"]["accuracy_error"]),
                 "summary accuracy error: mean over the sweep of |bias| + |ln contrast ratio|", True,
                 lambda p: f"{p['key']}: no glints (contrast 0, error inf)")
    _finish(fig, data, path, "Chart 1: cost against accuracy (lower left is better; hollow: the fixed-density model "
            "does not apply)")


def chart_cost_flicker(data: dict, path: Path) -> None:
    import matplotlib.pyplot as plt

    reseed = [c["reseed_ratio"] for p in data["points"] for c in p["flicker"]["configs"]][: len(FLICKER_CONFIGS)]
    fig = plt.figure(figsize=(12.5, 5.4))
    _cost_panels(data, fig, lambda p: _num(p["flicker"]["ratio"]),
                 "temporal flicker ratio (mean of octave, mid-transition, tilt 60)", True,
                 lambda p: f"{p['key']}: no variance, no flicker ratio",
                 refs=((1.0, "exact model: 1", "-"),
                       (float(np.mean(reseed)) if reseed else 4.7, "per-pixel reseeding: mean 1/delta", "--")))
    _finish(fig, data, path, "Chart 2: cost against temporal flicker (1 is the exact model; above: flicker; "
            "below: too smooth)")


_CHART3_LEFT = ("zk16", "zk16-noswizzle", "zk16-split", "zk16-split-noswizzle", "zk16-points-split", "zk16-weight",
                "naive", "smooth")


def chart_transitions(data: dict, path: Path) -> None:
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 5.0), sharey=True)
    left = [p for p in data["points"] if p["key"] in _CHART3_LEFT or p["group"] == "method"]
    right = [p for p in data["points"] if p not in left or p["key"] == "zk16"]
    styles = {p["key"]: _style(p, i) for i, p in enumerate(data["points"])}
    for ax, group, title in ((axes[0], left, "level handling (blend, swizzle, coverage) and methods"),
                             (axes[1], right, "other settings (zk16 defaults for reference)")):
        lods = []
        for p in group:
            curve = p["transition"]["curve"]
            x = np.array([c["lod"] for c in curve])
            y = np.array([_num(c["contrast"]) for c in curve])
            se = np.array([_num(c["contrast_se"]) for c in curve])
            lods += list(x)
            st = styles[p["key"]]
            dip = p["transition"]["dip"]
            lw = 2.2 if p["key"] == "zk16" else 1.3
            ax.plot(x, y, color=st["color"], linewidth=lw, marker=st["marker"], markersize=3,
                    markerfacecolor=st["markerfacecolor"],
                    label=f"{p['key']} (deepest {_f(_num(dip['deepest']), '{:.2f}')})")
            ok = np.isfinite(se)
            ax.fill_between(x[ok], (y - se)[ok], (y + se)[ok], color=st["color"], alpha=0.15, linewidth=0)
        ax.axhline(1.0, color="k", linewidth=1.0, linestyle="-")
        ax.annotate("exact model", (0.01, 1.0), xycoords=("axes fraction", "data"), xytext=(2, 3),
                    textcoords="offset points", fontsize=7)
        ax.axhline(math.sqrt(0.5), color="0.5", linewidth=0.8, linestyle=":")
        ax.annotate("0.71: two independent levels blended 50/50", (0.01, math.sqrt(0.5)),
                    xycoords=("axes fraction", "data"), xytext=(2, -10), textcoords="offset points", fontsize=7,
                    color="0.35")
        if lods:
            for k in range(math.ceil(min(lods)), math.floor(max(lods)) + 1):
                ax.axvline(k, color="0.8", linewidth=0.8, linestyle="--", zorder=0)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("continuous level of detail log2(footprint width in uv); dashed: whole levels", fontsize=8)
        if group:
            ax.legend(fontsize=7, loc="lower right", ncol=1, framealpha=0.85)
        else:  # a partial study (--only): nothing of this kind was measured
            ax.annotate("no point of this kind in this run", (0.5, 0.5), xycoords="axes fraction", ha="center",
                        fontsize=8, color="0.4")
        ax.grid(True, alpha=0.25)
        ax.tick_params(labelsize=8)
    exp = next((p["transition"]["expected"] for p in data["points"] if p["transition"].get("expected")), None)
    axes[0].set_ylabel("contrast ratio std(X) / sigma_exact", fontsize=9)
    axes[0].set_ylim(-0.05, 1.45)
    _finish(fig, data, path, f"Chart 3: level-transition smearing (extent swept over "
            f"{data['settings']['transition_octaves']:g} octaves, N P_g held at {_f(exp)}; band: +-1 standard error)",
            rect=(0, 0.02, 1, 0.95))


def chart_count_offset(data: dict, path: Path) -> None:
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    fig, axes = plt.subplots(2, 2, figsize=(12.5, 8.2), sharex="col")
    pts = [(i, p) for i, p in enumerate(data["points"]) if "counts" in p]

    def draw(ax_b, ax_c, rows, x, st, dashed):
        bias = np.array([_num(r["bias"]) for r in rows])
        bse = np.array([_num(r["bias_se"]) for r in rows])
        con = np.array([_num(r["contrast"]) for r in rows])
        cse = np.array([_num(r["contrast_se"]) for r in rows])
        kw = dict(color=st["color"], marker=st["marker"], markersize=4 if not dashed else 3,
                  markerfacecolor=st["markerfacecolor"] if not dashed else "none", linewidth=1.2,
                  linestyle="--" if dashed else "-", capsize=2, elinewidth=0.8)
        ax_b.errorbar(x, bias, yerr=bse, **kw)
        ax_c.errorbar(x, con, yerr=np.where(np.isfinite(cse), cse, 0), **kw)

    for i, p in pts:
        st = _style(p, i)
        for key, dashed in (("counts", False), ("counts_mid", True)):
            rows = p.get(key) or []
            if rows:
                draw(axes[0, 0], axes[1, 0], rows, np.array([r["expected"] for r in rows]), st, dashed)
        rows = p.get("offsets") or []
        if rows:
            draw(axes[0, 1], axes[1, 1], rows, np.array([r["changes"]["probe.uv_offset"] for r in rows]), st, False)
    for col in (0, 1):
        axes[0, col].axhline(0.0, color="k", linewidth=1.0)
        for b in (-0.02, 0.02):
            axes[0, col].axhline(b, color="0.5", linewidth=0.8, linestyle=":")
        axes[1, col].axhline(1.0, color="k", linewidth=1.0)
        axes[0, col].set_ylabel("bias mean(X) - 1 (+-1 SE); dotted: +-2%", fontsize=8)
        axes[1, col].set_ylabel("contrast ratio (+-1 SE); 1: exact model", fontsize=8)
        for ax in axes[:, col]:
            ax.grid(True, which="both", alpha=0.25)
            ax.tick_params(labelsize=8)
        axes[1, col].set_ylim(-0.05, 1.6)
    axes[1, 0].set_xscale("log")
    axes[1, 0].set_xlabel("expected reflecting microdetails in the footprint N P_g", fontsize=8)
    axes[1, 1].set_xscale("symlog", linthresh=1.0)
    axes[1, 1].set_xlim(-0.3, 2e5)
    axes[1, 1].set_xlabel("texture-coordinate offset probe.uv_offset (0, then 1 to 1e5 on a log scale)", fontsize=8)
    axes[0, 0].set_title("sparse to dense (density varied): solid at a whole level, dashed mid-transition", fontsize=9)
    axes[0, 1].set_title("far from the texture origin (N P_g 3.6, a whole level)", fontsize=9)
    handles = [Line2D([], [], **{k: v for k, v in _style(p, i).items()}, linestyle="-") for i, p in pts]
    handles += [Line2D([], [], color="0.3", linestyle="-"), Line2D([], [], color="0.3", linestyle="--")]
    labels = [p["key"] for _, p in pts] + ["whole level (t = 0)", "mid-transition (t = 1/2)"]
    fig.legend(handles, labels, loc="center right", fontsize=7, frameon=False)
    _finish(fig, data, path, "Chart 4: bias and contrast ratio against expected count and texture-coordinate offset",
            dpi=100)


def write_charts(data: dict, out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    paths_ = [out / name for name in CHARTS]
    chart_cost_accuracy(data, paths_[0])
    chart_cost_flicker(data, paths_[1])
    chart_transitions(data, paths_[2])
    chart_count_offset(data, paths_[3])
    return paths_
