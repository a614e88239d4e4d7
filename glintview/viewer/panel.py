"""The side panel: status, shader problems, camera, the parameter sections, compare, presets, timings.

The parameter sections come from ``layout.sections`` (the declaration) and
each widget from ``widgets.ParamWidgets``; this module only arranges them
and adds what is not a parameter (camera presets, A/B, files, charts). It
acts on the viewer through a few methods (``select_camera``,
``save_preset``, ``request_screenshot``, ...), so the panel holds no state
of the picture itself.
"""

from __future__ import annotations

import time

from imgui_bundle import imgui

from glintview import views
from glintview.viewer import layout, legend, presets, record, texels, timings
from glintview.viewer.model import SIDES
from glintview.viewer.widgets import BAD, HINT, ParamWidgets

GOOD = imgui.ImVec4(0.45, 0.9, 0.5, 1.0)
SIDE_COLOURS = (imgui.ImVec4(0.55, 0.8, 1.0, 1.0), imgui.ImVec4(1.0, 0.7, 0.45, 1.0))
WINDOW_FLAGS = (imgui.WindowFlags_.no_move | imgui.WindowFlags_.no_resize | imgui.WindowFlags_.no_collapse
                | imgui.WindowFlags_.no_saved_settings | imgui.WindowFlags_.no_title_bar)
OPEN = imgui.TreeNodeFlags_.default_open


# The one-click comparison: the talk's method beside the default (fpp), or the default beside zk16.
COMPARE_WITH = "zk16"


class Panel:
    def __init__(self, viewer):
        self.parts: list[tuple[str, float]] = []  # the last draw's parts: (name, thread seconds)
        self.totals: dict[str, list] = {}  # each part since the last take_totals(): [frames, seconds, max seconds]
        self.v = viewer
        self.widgets = ParamWidgets(viewer.model)
        self.preset_path = presets.default_path(viewer.model.scene)
        self.shot_path = f"out/{viewer.model.scene.name}-shot.png"
        self.message: tuple[str, bool] | None = None  # (text, ok)
        self._force_open: set[str] = set()
        self._scene_seen = viewer.model.scene
        self._labels_px: float | None = None
        self.chart = timings.Chart()
        self._sections_key = None
        self._sections: list[layout.Section] = []

    # ------------------------------------------------------------ helpers
    def open_section_of(self, key: str) -> None:
        """Open the section that holds ``key`` on the next frame (scripts)."""
        m = self.v.model
        for s in layout.sections(self.v.registry, m.get("material.method"), m.scene.is_probe, m.values[m.editing]):
            if any(p.key == key for p in s.params):
                self._force_open.add(s.title)

    def _header(self, title: str, default_open: bool = True) -> bool:
        if title in self._force_open:
            imgui.set_next_item_open(True)
            self._force_open.discard(title)
        return imgui.collapsing_header(title, OPEN if default_open else 0)

    def _label_width(self, panel_width: float) -> float:
        """Wide enough for the longest parameter name, at most 45% of the panel."""
        if self._labels_px is None:
            from glintview.viewer.sliders import label

            names = [label(p) for p in self.v.registry] + ["field of view", "divider"]
            self._labels_px = max(imgui.calc_text_size(n).x for n in names) + 2 * imgui.get_style().item_spacing.x
        return min(self._labels_px, 0.45 * panel_width)

    def _sections_for(self, values) -> list[layout.Section]:
        key = (values["material.method"], self.v.model.scene.is_probe, values["light.type"])
        if key != self._sections_key:
            self._sections_key = key
            self._sections = layout.sections(self.v.registry, key[0], key[1], values)
        return self._sections

    def methods_changed(self) -> None:
        """The registry changed (method files reloaded): lay the sections out again."""
        self._sections_key = None
        self._labels_px = None

    def say(self, text: str, ok: bool = True) -> None:
        self.message = (text, ok)

    @staticmethod
    def _wrapped(text: str, colour=None) -> None:
        imgui.push_text_wrap_pos(0.0)
        if colour is None:
            imgui.text_unformatted(text)
        else:
            imgui.text_colored(colour, text)
        imgui.pop_text_wrap_pos()

    # ------------------------------------------------------------ frame
    def draw(self, rect: tuple[float, float, float, float]) -> None:
        x, y, w, h = rect
        parts = []
        last = time.thread_time()

        def mark(name: str) -> None:  # the thread's time in each part: a slow frame's record names the part
            nonlocal last
            now = time.thread_time()
            parts.append((name, now - last))
            last = now

        imgui.set_next_window_pos(imgui.ImVec2(x, y))
        imgui.set_next_window_size(imgui.ImVec2(w, h))
        imgui.begin("glintview##panel", None, WINDOW_FLAGS)
        self.widgets.frame = self.v.frame
        self.widgets.active = False
        self.widgets.label_width = self._label_width(w)
        self._status()
        mark("status")
        self._problems()
        if self._header("Camera"):
            self._camera()
        self._compare_banner()
        mark("camera")
        m = self.v.model
        values = m.values[m.editing]
        if m.scene is not self._scene_seen:  # a preset was loaded: pairs link by their new values
            self._scene_seen = m.scene
            self.widgets.linked.clear()
            self._sections_key = None
        sections = self._sections_for(values)
        mark("layout of the sections")
        for section in sections:
            if self._header(section.title):
                self._section(section)
            mark(section.title)
        if self._header("Compare A/B", False):
            self._compare()
        if self._header("Presets and capture", False):
            self._files()
        if self._header("Record", False):
            record.draw(self.v)
        if self._header("Shaders", False):
            self._shaders()
        mark("compare, presets, record, shaders")
        if self._header("Timings"):
            now = time.perf_counter()
            self.chart.update(self.v.timers_shown(), now)
            mark("timings: series")  # with the header's own widget
            self.chart.draw_text(self.v.timer_kind, self.v.renderer_name, self.v.clock, now)
            mark("timings: text")
            self.chart.draw_plot(imgui.get_content_region_avail().x)
            mark("timings: chart")
        else:
            mark("timings (closed)")
        imgui.end()
        mark("end")
        self.parts = parts  # (name, thread seconds) of the last draw, in order
        totals = self.totals
        for name, sec in parts:
            t = totals.get(name)
            if t is None:
                totals[name] = [1, sec, sec]
            else:
                t[0] += 1
                t[1] += sec
                if sec > t[2]:
                    t[2] = sec

    def take_totals(self) -> dict[str, dict]:
        """Each part's frames, thread time (ms) in all and slowest (ms) since the last call: a report's
        share of where the panel's time goes, which the viewer soak adds up over its run."""
        out = {name: {"frames": n, "ms": round(sec * 1e3, 3), "max_ms": round(top * 1e3, 3)}
               for name, (n, sec, top) in self.totals.items()}
        self.totals = {}
        return out

    # ------------------------------------------------------------ parts
    def _status(self) -> None:
        v = self.v
        imgui.text(f"glintview  ·  {v.model.scene.name}")
        if v.model.scene.description:
            imgui.same_line()
            imgui.text_disabled("(?)")
            if imgui.is_item_hovered():
                imgui.set_tooltip(f"{v.model.scene.description}\n{v.model.scene.label}")
        refiner = v.refiner
        self._wrapped(refiner.status(), HINT if refiner.coarse else None)
        if v.stood_in:
            self._wrapped("sky: the nearest one made stands in while the light moves", HINT)
        iw, ih = v.internal_size
        methods = " | ".join(f"{SIDES[i]}: {v.model.get('material.method', i)}" for i in range(2 if v.model.compare else 1))
        imgui.text_disabled(f"image {iw}x{ih}   {methods}" if v.presenter.has_image else f"no image yet   {methods}")
        if v.presenter.has_image and v.model.get("render.view", 0) == "beauty":
            values = v.model.scene_for(0).values
            self._wrapped(texels.readout(v.footprint, values, v.renderer.maps.sizes(values)))
            if imgui.is_item_hovered():
                imgui.set_tooltip("the texture footprint of the image's centre pixel (material.uv_scale sets it):\n"
                                  "its width in uv units, the microdetails it holds (N_mu A: a few make sparse\n"
                                  "glints, thousands a smooth sheen) and the texels of each map per pixel")
        imgui.separator()

    def _problems(self) -> None:
        v = self.v
        problems = v.reloader.problems()
        if v.render_error:
            self._wrapped(f"render failed: {v.render_error}", BAD)
        if v.gl_warning:
            self._wrapped(v.gl_warning, HINT)
        if not problems:
            return
        if v.presenter.has_image:
            self._wrapped("Shader error: the last good image stays on screen until it is fixed", BAD)
        else:
            self._wrapped("Shader error: no image until it is fixed (save the file to try again)", BAD)
        for p in problems:
            if p.first_location:
                imgui.text_colored(BAD, p.first_location)
                imgui.same_line()
            imgui.text_disabled(p.program)
            imgui.push_text_wrap_pos(0.0)
            imgui.text_unformatted(p.message)
            imgui.pop_text_wrap_pos()
        imgui.separator()

    def _camera(self) -> None:
        v = self.v
        cams = list(v.model.scene.cameras)
        avail = imgui.get_content_region_avail().x
        used = 0.0
        for i, name in enumerate(cams):
            bw = imgui.calc_text_size(name).x + 2 * imgui.get_style().frame_padding.x
            if i and used + bw < avail:
                imgui.same_line()
            elif i:
                used = 0.0
            if v.camera_name == name:
                imgui.push_style_color(imgui.Col_.button, imgui.get_style_color_vec4(imgui.Col_.button_active))
            if imgui.button(name):
                v.select_camera(name)
            if v.camera_name == name:
                imgui.pop_style_color()
            used += bw + imgui.get_style().item_spacing.x
        imgui.same_line()
        if imgui.button("reset"):
            v.reset_camera()
        if imgui.is_item_hovered():
            imgui.set_tooltip(f"back to the {v.camera_name} preset (key R)")
        if not v.orbit.ortho:
            imgui.align_text_to_frame_padding()
            imgui.text("field of view")
            imgui.same_line(self.widgets.label_width)
            imgui.set_next_item_width(-1)
            changed, fov = imgui.slider_float("##fov", v.orbit.fov, 5.0, 120.0, "%.0f°")
            if imgui.is_item_active():
                self.widgets.active = True
            if changed:
                v.set_fov(fov)
        imgui.text_disabled("drag: orbit   right/middle or shift drag: pan\nwheel: zoom   R: reset")

    def _compare_banner(self) -> None:
        m = self.v.model
        if not m.compare:
            # one click to the A/B split against the talk's method (or, on zk16, against fpp)
            other = COMPARE_WITH if m.get("material.method", "A") != COMPARE_WITH else "fpp"
            if other in m.registry["material.method"].choices and imgui.button(f"A/B against {other}"):
                m.compare_with(other)
            return
        imgui.text("editing")
        for i, side in enumerate(SIDES):
            imgui.same_line()
            if imgui.radio_button(f"side {side}##edit", m.editing == i):
                m.set_compare(editing=i)
        imgui.same_line()
        imgui.text_colored(SIDE_COLOURS[m.editing], f"({m.get('material.method')})")

    def _section(self, section: layout.Section) -> None:
        m = self.v.model
        if section.key.startswith("material.") and section.key.count(".") == 1:
            imgui.push_text_wrap_pos(0.0)
            imgui.text_disabled("the method's own parts: switch one off to see what it does")
            imgui.pop_text_wrap_pos()
        for p in section.params:
            self.widgets.draw(p)
            if p.key == "material.method":
                doc = self.v.catalog.methods[m.get(p.key)].doc
                if doc:
                    imgui.push_text_wrap_pos(0.0)
                    imgui.text_disabled(doc)
                    imgui.pop_text_wrap_pos()
        if section.key == "render":
            view = views.by_name(m.get("render.view"))
            if view.name == "beauty":
                imgui.text_disabled("debug views: pick one above; each has a colour legend")
            else:
                legend.draw(view, imgui.get_content_region_avail().x)

    def _compare(self) -> None:
        m = self.v.model
        changed, on = imgui.checkbox("split the view", m.compare)
        if changed:
            m.set_compare(on=on)
        if not m.compare:
            imgui.text_disabled("A on the left, B on the right: each its own\nmethod and values, one camera")
            return
        imgui.align_text_to_frame_padding()
        imgui.text("divider")
        imgui.same_line(self.widgets.label_width)
        imgui.set_next_item_width(-1)
        changed, d = imgui.slider_float("##divider", m.divider, 0.0, 1.0, "%.2f")
        if imgui.is_item_active():
            self.widgets.active = True
        if changed:
            m.set_compare(divider=d)
        if imgui.button("copy A to B"):
            m.copy_side("A", "B")
        imgui.same_line()
        if imgui.button("copy B to A"):
            m.copy_side("B", "A")
        imgui.text_disabled("or drag the divider in the viewport")

    def _files(self) -> None:
        v = self.v
        imgui.text("preset (scene file)")
        imgui.set_next_item_width(-1)
        _, self.preset_path = imgui.input_text("##preset", self.preset_path)
        if imgui.button("save"):
            v.save_preset(self.preset_path)
        imgui.same_line()
        if imgui.button("load"):
            v.load_preset(self.preset_path)
        imgui.same_line()
        if imgui.button("values from the scene"):
            v.model.reset_side()
        if imgui.is_item_hovered():
            imgui.set_tooltip("the edited side back to the scene file's values")
        imgui.text("screenshot (.png; .exr: the scene image's linear HDR)")
        imgui.set_next_item_width(-1)
        _, self.shot_path = imgui.input_text("##shot", self.shot_path)
        if imgui.button("window"):
            v.request_screenshot(self.shot_path, "window")
        imgui.same_line()
        if imgui.button("scene image"):
            v.request_screenshot(self.shot_path, "scene")
        if self.message:
            self._wrapped(self.message[0], GOOD if self.message[1] else BAD)

    def _shaders(self) -> None:
        v = self.v
        self._wrapped(f"{v.shaders_root}  (checked every {v.reloader.interval * 1000:.0f} ms)", imgui.ImVec4(0.6, 0.6, 0.6, 1.0))
        from glintview.viewer.reload import label

        for h in v.library.handles:
            if h.error:
                imgui.text_colored(BAD, "error")
            else:
                imgui.text_colored(GOOD, "ok")
            imgui.same_line()
            imgui.text(f"{label(h)}  (v{h.generation})")
        ev = v.reloader.last_latency()
        if ev is not None:
            refined = f", {ev.refined_s * 1000:.0f} ms refined" if ev.refined_s and ev.refined_s != ev.latency_s else ""
            imgui.text(f"last reload: {ev.latency_s * 1000:.0f} ms from save to image{refined}")
            imgui.text_disabled(f"(rebuild {ev.compile_s * 1000:.0f} ms, {ev.program})")
        else:
            imgui.text_disabled("save any shader file to reload it")
