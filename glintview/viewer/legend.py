"""The colour legend of a debug view, from the same numbers the tonemap pass uses.

``glintview.views`` holds each view's ramp range ([lo, hi], over log2 of
the value where ``log``) and the ramp's colour stops; the tonemap shader
receives exactly those as uniforms, and this legend is computed from them,
so the picture and its legend cannot disagree. The ramp stops are linear
RGB: the shader converts to sRGB after the ramp, and so does the legend.
"""

from __future__ import annotations

from dataclasses import dataclass

from glintview import views


def srgb(c: float) -> float:
    """The tonemap pass's sRGB encoding (shaders/tonemap.frag: srgb())."""
    c = min(max(c, 0.0), 1.0)
    return c * 12.92 if c < 0.0031308 else 1.055 * c ** (1.0 / 2.4) - 0.055


def ramp_colour(t: float) -> tuple[float, float, float]:
    """The linear colour of ramp position ``t``, as shaders/tonemap.frag ramp() computes it."""
    stops = views.RAMP
    c = stops[0][1]
    for (p0, c0), (p1, c1) in zip(stops, stops[1:]):
        if t >= p0:
            w = min(max((t - p0) / (p1 - p0), 0.0), 1.0)
            c = tuple(a + (b - a) * w for a, b in zip(c0, c1))
    return c


@dataclass(frozen=True)
class Legend:
    caption: str
    stops: tuple[tuple[float, tuple[float, float, float]], ...]  # (position, sRGB colour 0..1)
    ticks: tuple[tuple[float, str], ...]  # (position, label)


def _value_label(x: float) -> str:
    if x == 0:
        return "0"
    if 1e-3 <= abs(x) < 1e6:
        return f"{x:.6g}"
    return f"{x:.2g}"


def _tick_values(view: views.View, ticks: int) -> list[float]:
    """Tick positions in ramp units: evenly spaced, on whole powers of two for a log view."""
    if not view.log:
        return [view.lo + i / (ticks - 1) * (view.hi - view.lo) for i in range(ticks)]
    import math

    step = max(1, math.ceil((view.hi - view.lo) / (ticks - 1)))
    out = [float(view.lo + k * step) for k in range(ticks) if view.lo + k * step < view.hi - step / 2]
    return out + [float(view.hi)]


def legend(view: views.View, ticks: int = 5) -> Legend:
    """The legend of a scalar view; an empty one for the beauty image."""
    if view.name == "beauty":
        return Legend(view.doc, (), ())
    stops = tuple((p, tuple(srgb(x) for x in c)) for p, c in views.RAMP)
    out = []
    for v in _tick_values(view, ticks):
        t = (v - view.lo) / (view.hi - view.lo)
        out.append((t, _value_label(2.0 ** v if view.log else v)))
    caption = view.doc + (f" (log scale: ramp over log2 of the value)" if view.log else "")
    return Legend(caption, stops, tuple(out))


def draw(view: views.View, width: float, height: float = 14.0) -> None:
    """The ramp as a bar with tick labels under it, at the imgui cursor."""
    from imgui_bundle import imgui

    lg = legend(view)
    if not lg.stops:
        return
    dl = imgui.get_window_draw_list()
    p = imgui.get_cursor_screen_pos()
    x0, y0 = p.x, p.y

    def col(c):
        return imgui.get_color_u32(imgui.ImVec4(c[0], c[1], c[2], 1.0))

    # the shader's ramp is piecewise linear in linear RGB: sample it finely so the sRGB bar matches
    n = 48
    for i in range(n):
        t0, t1 = i / n, (i + 1) / n
        c0 = col(tuple(srgb(x) for x in ramp_colour(t0)))
        c1 = col(tuple(srgb(x) for x in ramp_colour(t1)))
        dl.add_rect_filled_multi_color(imgui.ImVec2(x0 + t0 * width, y0), imgui.ImVec2(x0 + t1 * width + 0.5, y0 + height), c0, c1, c1, c0)
    tick_col = imgui.get_color_u32(imgui.ImVec4(0.85, 0.85, 0.85, 1.0))
    for t, text in lg.ticks:
        tx = x0 + t * width
        dl.add_line(imgui.ImVec2(tx, y0 + height), imgui.ImVec2(tx, y0 + height + 4.0), tick_col, 1.0)
        size = imgui.calc_text_size(text)
        lx = min(max(tx - size.x / 2.0, x0), x0 + width - size.x)
        dl.add_text(imgui.ImVec2(lx, y0 + height + 5.0), tick_col, text)
    imgui.dummy(imgui.ImVec2(width, height + 6.0 + imgui.get_text_line_height()))
    imgui.push_text_wrap_pos(imgui.get_cursor_pos().x + width)
    imgui.text_disabled(lg.caption)
    imgui.pop_text_wrap_pos()

