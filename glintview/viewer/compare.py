"""A/B compare: the viewport split at a draggable divider, each side its own method and values.

Both sides share the camera and one set of render targets: side A is drawn
with the scissor box left of the divider, side B right of it, so each pixel
is shaded once (the split costs nothing on a software rasterizer). The math
is here without GL; :func:`draw_overlay` draws the divider and the labels
with imgui.
"""

from __future__ import annotations

GRAB_PX = 6.0  # how near the divider (in window pixels) a press grabs it


def split_column(divider: float, width: int) -> int:
    """The first pixel column of side B in an image ``width`` wide."""
    return int(round(min(1.0, max(0.0, divider)) * width))


def scissors(divider: float, size: tuple[int, int], compare: bool) -> list[tuple[int, tuple[int, int, int, int]]]:
    """``[(side, (x, y, w, h))]`` boxes to render, in GL pixels of an image of ``size``; empty sides skipped."""
    w, h = size
    if not compare:
        return [(0, (0, 0, w, h))]
    x = split_column(divider, w)
    out = []
    if x > 0:
        out.append((0, (0, 0, x, h)))
    if x < w:
        out.append((1, (x, 0, w - x, h)))
    return out


def divider_x(rect: tuple[float, float, float, float], divider: float) -> float:
    """The divider's x in window coordinates; ``rect`` is the viewport (x, y, w, h)."""
    x, _, w, _ = rect
    return x + divider * w


def near_divider(mouse_x: float, mouse_y: float, rect, divider: float, grab: float = GRAB_PX) -> bool:
    x, y, w, h = rect
    return y <= mouse_y <= y + h and abs(mouse_x - divider_x(rect, divider)) <= grab


def divider_at(mouse_x: float, rect) -> float:
    """The divider position that puts it under the mouse, clamped to [0, 1]."""
    x, _, w, _ = rect
    return min(1.0, max(0.0, (mouse_x - x) / max(w, 1.0)))


def labels(model, most: int = 2) -> tuple[str, str]:
    """``A: zk16`` / ``B: zk16, swizzle false``: each side's method and what B changes from A."""
    a, b = model.values[0], model.values[1]
    differ = [k for k in a if k != "material.method" and a[k] != b[k]]

    def short(v):
        if isinstance(v, bool):
            return "on" if v else "off"
        if isinstance(v, float):
            return f"{v:.3g}"
        if isinstance(v, tuple):
            return "[" + ", ".join(short(x) for x in v) + "]"
        return str(v)

    def text(side, values):
        parts = [f"{side}: {values['material.method']}"]
        parts += [f"{k.rsplit('.', 1)[-1].replace('_', ' ')} {short(values[k])}" for k in differ[:most]]
        if len(differ) > most:
            parts.append("...")
        return ", ".join(parts)

    return text("A", a), text("B", b)


def draw_overlay(draw_list, rect, divider: float, labels: tuple[str, str], hot: bool) -> None:
    """The divider line with its grip, and a label in each half."""
    from imgui_bundle import imgui

    x, y, w, h = rect
    dx = divider_x(rect, divider)
    white = imgui.get_color_u32(imgui.ImVec4(1.0, 1.0, 1.0, 0.95 if hot else 0.7))
    shade = imgui.get_color_u32(imgui.ImVec4(0.0, 0.0, 0.0, 0.55))
    draw_list.add_line(imgui.ImVec2(dx, y), imgui.ImVec2(dx, y + h), shade, 4.0)
    draw_list.add_line(imgui.ImVec2(dx, y), imgui.ImVec2(dx, y + h), white, 2.0 if hot else 1.0)
    cy = y + h / 2.0
    draw_list.add_circle_filled(imgui.ImVec2(dx, cy), 7.0, shade)
    draw_list.add_circle(imgui.ImVec2(dx, cy), 7.0, white, 0, 1.5)
    pad = 6.0
    for i, text in enumerate(labels):
        size = imgui.calc_text_size(text)
        tx = dx - size.x - 2 * pad - 8.0 if i == 0 else dx + 8.0
        tx = min(max(tx, x + 2.0), x + w - size.x - 2 * pad - 2.0)
        p0 = imgui.ImVec2(tx, y + 8.0)
        p1 = imgui.ImVec2(tx + size.x + 2 * pad, y + 8.0 + size.y + pad)
        draw_list.add_rect_filled(p0, p1, shade, 4.0)
        draw_list.add_text(imgui.ImVec2(tx + pad, y + 8.0 + pad / 2.0), white, text)
