"""Slider position <-> parameter value, from the parameter's own declaration.

A slider runs over a position ``t`` in [0, 1]; the declaration's range and
``scale`` ('linear' or 'log') map it to a value. :func:`apply_slider` is the
one function every slider of the panel calls when it moves, and the one a
script's ``slider`` action calls, so a test drives the very code path a
person does. No imgui here.
"""

from __future__ import annotations

import math

from glintview.params import Param

# A log slider over a range that starts at 0 (light.intensity) starts at
# hi / LOG_FLOOR_DECADES decades instead; position 0 is then exactly lo (off).
LOG_FLOOR_DECADES = 9
MAX_SLIDER_SPAN = 1e4  # linear ranges wider than this get a number field, not a slider


def widget(p: Param) -> str:
    """Which widget shows ``p``: slider, field, checkbox, combo, colour or vector field."""
    if p.kind == "bool":
        return "checkbox"
    if p.kind == "choice":
        return "combo"
    if p.kind == "rgb":
        return "colour"
    if p.kind == "vec3":
        return "vector"
    if p.kind == "file":
        return "path"
    if p.lo is None or p.hi is None:
        return "field"
    if p.scale == "linear" and p.hi - p.lo > MAX_SLIDER_SPAN:
        return "field"
    return "slider"


def _log_bounds(p: Param) -> tuple[float, float]:
    lo, hi = float(p.lo), float(p.hi)
    if lo <= 0.0:
        lo = hi / 10.0 ** LOG_FLOOR_DECADES
    return math.log(lo), math.log(hi)


def position(p: Param, value: float) -> float:
    """Where ``value`` sits on the slider of ``p``, in [0, 1]."""
    lo, hi = float(p.lo), float(p.hi)
    if hi <= lo:
        return 0.0
    if p.scale == "log":
        a, b = _log_bounds(p)
        if value <= math.exp(a):
            return 0.0
        t = (math.log(value) - a) / (b - a)
    else:
        t = (float(value) - lo) / (hi - lo)
    return min(1.0, max(0.0, t))


def value_at(p: Param, t: float):
    """The value of ``p`` at slider position ``t`` (clamped to [0, 1]); ints are rounded."""
    t = min(1.0, max(0.0, float(t)))
    lo, hi = float(p.lo), float(p.hi)
    if t == 0.0 or t == 1.0:
        v = lo if t == 0.0 else hi  # the ends are the declared bounds exactly
    elif p.scale == "log":
        a, b = _log_bounds(p)
        v = math.exp(a + t * (b - a))
    else:
        v = lo + t * (hi - lo)
    v = min(hi, max(lo, v))  # exp/log round-off must not leave the declared range
    if p.kind == "int":
        return int(round(v))
    return v


def label(p: Param) -> str:
    """A person's name for the parameter: ``micro_roughness`` -> ``micro roughness``."""
    return p.name.replace("_", " ")


def format_value(p: Param, value) -> str:
    """The text a slider shows: the value (3 significant digits on a log scale) and unit."""
    if p.kind == "int":
        text = f"{int(value)}"
    elif p.scale == "log":
        text = f"{value:.3g}"
    else:
        span = (p.hi - p.lo) if p.lo is not None and p.hi is not None else abs(value)
        text = f"{value:.3f}" if span <= 10 else f"{value:.1f}" if span <= 1000 else f"{value:.4g}"
    unit = {"degrees": "°"}.get(p.unit, f" {p.unit}" if p.unit and len(p.unit) <= 6 else "")
    return text + unit


def apply_slider(model, p: Param, t: float, axis: int | None = None, linked: bool = True, side=None) -> str | None:
    """Move the slider of ``p`` to ``t``: set the value through the model; the model's hint, if any.

    For a per-axis pair (vec2), ``axis`` picks u (0) or v (1); a linked pair
    (or ``axis`` None) sets both axes.
    """
    value = value_at(p, t)
    if p.kind == "vec2":
        current = list(model.get(p.key, side))
        if axis is None or linked:
            current = [value, value]
        else:
            current[axis] = value
        value = tuple(current)
    return model.set(p.key, value, side)
