"""One imgui widget per declared parameter, built from the declaration (kind, range, scale, unit, doc).

Sliders run over a position in [0, 1] mapped by ``sliders`` (log or linear,
as declared); when one moves it calls :func:`sliders.apply_slider`, the
same function a script's ``slider`` action calls. A per-axis pair (the
roughnesses are [u, v]) shows one linked slider or two. Each slider's
screen rectangle is kept in ``rects`` so a script can drag it with real
mouse events. A right click on any widget offers exact entry and reset.
"""

from __future__ import annotations

from imgui_bundle import imgui

from glintview.errors import BadInput
from glintview.params import Param
from glintview.viewer import sliders
from glintview.viewer.model import MICRO

HINT = imgui.ImVec4(1.0, 0.78, 0.25, 1.0)
BAD = imgui.ImVec4(1.0, 0.42, 0.38, 1.0)
SLIDER_FLAGS = imgui.SliderFlags_.no_input | imgui.SliderFlags_.no_round_to_format | imgui.SliderFlags_.always_clamp


def _escape(text: str) -> str:
    return text.replace("%", "%%")


def _tooltip(p: Param) -> str:
    rng = ""
    if p.lo is not None and p.hi is not None:
        rng = f"\nrange {p.lo:g} .. {p.hi:g}" + (" (log scale)" if p.scale == "log" else "")
    unit = f", {p.unit}" if p.unit else ""
    return f"{p.doc}\n{p.key}{unit}{rng}\nright click: type a value, reset"


class ParamWidgets:
    def __init__(self, model, label_width: float = 118.0):
        self.model = model
        self.label_width = label_width
        self.linked: dict[tuple[int, str], bool] = {}  # (side, key) -> one slider for both axes
        self.rects: dict[str, tuple[float, float, float, float, int]] = {}  # name -> x0, y0, x1, y1, frame
        self.refused: dict[str, str] = {}  # key -> why the last typed value was refused
        self.reveal: str | None = None  # scroll this key's widget into view (scripts)
        self.active = False  # a widget is being dragged this frame
        self.frame = 0
        self._typed: dict[str, str] = {}

    # ------------------------------------------------------------ helpers
    def _label(self, p: Param, text: str | None = None) -> None:
        imgui.align_text_to_frame_padding()
        imgui.text(text or sliders.label(p))
        if imgui.is_item_hovered():
            imgui.set_tooltip(_tooltip(p))
        imgui.same_line(self.label_width)

    def _after(self, p: Param, name: str) -> None:
        """Bookkeeping after a widget: tooltip, rect, activity, scroll-to, context menu."""
        if imgui.is_item_hovered():
            imgui.set_item_tooltip(_tooltip(p))
        lo, hi = imgui.get_item_rect_min(), imgui.get_item_rect_max()
        self.rects[name] = (lo.x, lo.y, hi.x, hi.y, self.frame)
        if imgui.is_item_active():
            self.active = True
        if self.reveal == p.key:
            imgui.set_scroll_here_y(0.5)
            self.reveal = None
        if imgui.begin_popup_context_item(f"ctx##{name}"):
            self._context(p)
            imgui.end_popup()

    def _context(self, p: Param) -> None:
        imgui.text_disabled(p.key)
        current = self.model.get(p.key)
        text = self._typed.get(p.key, _as_text(current))
        imgui.set_next_item_width(200)
        changed, text = imgui.input_text("value##typed", text, imgui.InputTextFlags_.enter_returns_true)
        self._typed[p.key] = text
        if changed:
            self.type_value(p, text)
            self._typed.pop(p.key, None)
            imgui.close_current_popup()
        imgui.text_disabled("Enter applies; e.g. 1e8, [0.3, 0.1], true, zk16")
        if imgui.menu_item_simple(f"reset to default ({_as_text(p.default)})"):
            self.model.set(p.key, p.default)
        scene_value = self.model.scene.values[p.key]
        if imgui.menu_item_simple(f"reset to the scene's value ({_as_text(scene_value)})"):
            self.model.set(p.key, scene_value)

    def type_value(self, p: Param, text: str) -> None:
        """A typed value (context menu): parsed by the declaration; refused values are shown, not raised."""
        try:
            self.model.set(p.key, p.parse_text(text, "typed value"))
            self.refused.pop(p.key, None)
        except BadInput as e:
            self.refused[p.key] = str(e)

    # ------------------------------------------------------------ widgets
    def _slider(self, p: Param, value: float, name: str, axis: int | None, linked: bool, side) -> None:
        imgui.set_next_item_width(-1)
        t = sliders.position(p, value)
        changed, t = imgui.slider_float(f"##{name}", t, 0.0, 1.0, _escape(sliders.format_value(p, value)), SLIDER_FLAGS)
        self._after(p, name)
        if changed:
            sliders.apply_slider(self.model, p, t, axis=axis, linked=linked, side=side)

    def draw(self, p: Param, side=None) -> None:
        """The widget of ``p`` for the edited side."""
        value = self.model.get(p.key, side)
        kind = sliders.widget(p)
        imgui.push_id(p.key)
        if p.kind == "vec2" and kind == "slider":
            self._pair(p, value, side)
        elif kind == "slider":
            self._label(p)
            self._slider(p, value, p.key, None, True, side)
        elif kind == "checkbox":
            changed, v = imgui.checkbox(sliders.label(p), bool(value))
            self._after(p, p.key)
            if changed:
                self.model.set(p.key, v, side)
        elif kind == "combo":
            self._label(p)
            imgui.set_next_item_width(-1)
            choices = list(p.choices)
            changed, i = imgui.combo(f"##{p.key}", choices.index(value), choices)
            self._after(p, p.key)
            if changed:
                self.model.set(p.key, choices[i], side)
        elif kind == "colour":
            self._label(p)
            imgui.set_next_item_width(-1)
            changed, rgb = imgui.color_edit3(f"##{p.key}", list(value), imgui.ColorEditFlags_.float)
            self._after(p, p.key)
            if changed:
                self.model.set(p.key, tuple(min(max(float(c), p.lo), p.hi) for c in rgb), side)
        elif kind == "vector":
            self._label(p)
            imgui.set_next_item_width(-1)
            speed = max(0.01, 0.01 * max(abs(c) for c in value))
            changed, v = imgui.drag_float3(f"##{p.key}", list(value), speed, p.lo or 0.0, p.hi or 0.0, "%.3g")
            self._after(p, p.key)
            if changed:
                self.model.set(p.key, tuple(float(c) for c in v), side)
        elif kind == "path":  # a file (a map, an environment image) or a keyword; Enter applies
            self._label(p)
            imgui.set_next_item_width(-1)
            changed, text = imgui.input_text(f"##{p.key}", str(value), imgui.InputTextFlags_.enter_returns_true)
            self._after(p, p.key)
            if changed:
                self.type_value(p, text.strip())
        else:  # a number field for ranges too wide for a slider
            self._label(p)
            imgui.set_next_item_width(-1)
            changed, v = imgui.input_double(f"##{p.key}", float(value), 0.0, 0.0, "%.9g",
                                            imgui.InputTextFlags_.enter_returns_true | imgui.InputTextFlags_.chars_scientific)
            self._after(p, p.key)
            if changed:
                self.type_value(p, repr(v) if p.kind == "float" else str(int(v)))
        if p.key in self.refused:
            imgui.push_text_wrap_pos(0.0)
            imgui.text_colored(BAD, self.refused[p.key])
            imgui.pop_text_wrap_pos()
        if p.key == MICRO:
            self._micro_hint()
        imgui.pop_id()

    def _pair(self, p: Param, value, side) -> None:
        """A [u, v] pair: linked (one slider for both axes) or unlinked (one per axis)."""
        link_key = (self.model.side(side), p.key)
        linked = self.linked.setdefault(link_key, value[0] == value[1])
        self._label(p)
        changed, linked = imgui.checkbox("link u, v", linked)
        if imgui.is_item_hovered():
            imgui.set_tooltip("linked: one slider sets both axes (isotropic); unlinked: u and v apart (anisotropic)")
        if changed:
            self.linked[link_key] = linked
            if linked and value[0] != value[1]:
                self.model.set(p.key, (value[0], value[0]), side)
                value = self.model.get(p.key, side)
        if linked:
            imgui.dummy(imgui.ImVec2(0, 0))
            imgui.same_line(self.label_width)
            self._slider(p, value[0], p.key, None, True, side)
        else:
            for axis, name in enumerate("uv"):
                imgui.align_text_to_frame_padding()
                imgui.text_disabled(f"   {name}")
                imgui.same_line(self.label_width)
                self._slider(p, value[axis], f"{p.key}#{name}", axis, False, side)

    def _micro_hint(self) -> None:
        hint = self.model.hints.get(MICRO)
        imgui.push_text_wrap_pos(0.0)
        if hint:
            imgui.text_colored(HINT, "! " + hint)
        else:
            imgui.text_disabled("kept below roughness on each axis (alpha_l < alpha_g)")
        imgui.pop_text_wrap_pos()

    # ------------------------------------------------------------ scripts
    def rect(self, key: str, axis: int | None = None):
        """The slider's rectangle (x0, y0, x1, y1) drawn last frame, or None."""
        name = key if axis is None else f"{key}#{'uv'[axis]}"
        r = self.rects.get(name) or self.rects.get(key)
        if r is None or r[4] < self.frame - 1:
            return None
        return r[:4]


def _as_text(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, tuple):
        return "[" + ", ".join(_as_text(v) for v in value) + "]"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)
