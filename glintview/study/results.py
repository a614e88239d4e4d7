"""The study's data: JSON in and out, and lookups shared by the charts and the report."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from glintview.errors import BadInput




def _jsonable(x):
    """Non-finite numbers as strings ("inf", "-inf") or null (NaN), so the file is strict JSON."""
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (bool, str)) or x is None:
        return x
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        x = float(x)
        if math.isnan(x):
            return None
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return float(f"{x:.6g}")  # six significant digits: far beyond any figure's sampling error
    return str(x)


def _from_json(x):
    if isinstance(x, dict):
        return {k: _from_json(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_from_json(v) for v in x]
    if x in ("inf", "-inf"):
        return float(x)
    return x


def load_data(path: str | Path) -> dict:
    """A study.json back as run_study returned it ("inf" as infinity; null, NaN in the run, stays None)."""
    try:
        return _from_json(json.loads(Path(path).read_text()))
    except (OSError, ValueError) as e:
        raise BadInput(f"{path}: cannot read a study's data: {e}") from None


def _f(x, fmt="{:.3g}"):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    if isinstance(x, float) and math.isinf(x):
        return "inf"
    return fmt.format(x)


def point_by_key(data: dict, key: str) -> dict | None:
    return next((p for p in data["points"] if p["key"] == key), None)


def _level_cell(li: dict | None) -> str:
    """Level invariance: the contrast's range over level biases -2..+2 and its largest change in SE."""
    if not li:
        return "n/a"
    lo, hi = li["contrast_range"]
    return f"{_f(lo, '{:.2f}')}–{_f(hi, '{:.2f}')} ({_f(li['contrast_change_over_se'], '{:.1f}')} se)"


def table_rows(data: dict) -> list[list[str]]:
    rows = []
    for p in data["points"]:
        s = p["accuracy"]["summary"]
        dip = p["transition"]["dip"]
        b = p["burstiness"]
        c0, c1 = p["cost"].get("tilt0", {}), p["cost"].get("tilt75", {})
        star = "*" if not p["fixed_density"] else ""
        rows.append([
            f"`{p['key']}`{star}",
            f"{_f(c0.get('ratio'), '{:.1f}')} ({_f(c0.get('ms'), '{:.1f}')} ms){'†' if c0.get('contended') else ''}",
            f"{_f(c1.get('ratio'), '{:.1f}')} ({_f(c1.get('ms'), '{:.1f}')} ms){'†' if c1.get('contended') else ''}",
            _f(s["accuracy_error"], "{:.3f}"), _f(s["max_abs_bias"], "{:.3f}"),
            f"{_f(s['contrast_min'], '{:.2f}')}–{_f(s['contrast_max'], '{:.2f}')}",
            f"{_f(dip['deepest'], '{:.3f}')} / {_f(dip['highest'], '{:.3f}')}",
            _f(p["flicker"]["ratio"], "{:.2f}"),
            f"{_f(b['burstiness'], '{:.2f}')} ({_f(b['mean_event_fraction'] * 100, '{:.1f}')}%)",
            str(s["tail_defects"]) if s["tail_defects"] is not None else "n/a",
            f"{_f(s.get('max_abs_correlation'), '{:.3f}')} ({_f(s.get('max_correlation_over_se'), '{:.1f}')} se)",
            _level_cell(p.get("level_invariance")),
        ])
    return rows
