"""The viewer's window and main loop; every GL call happens on this thread.

One frame: poll the shader library (hot reload), advance a script, build
the imgui panel and handle viewport input (orbit, pan, zoom, the A/B
divider), render the scene if it changed (at a reduced resolution while
dragging on a software rasterizer, refined when idle), draw the scene
image and the panel into the offscreen composite, show it, write any
screenshot from the composite. A shader error or a failed render never
ends the loop: the last good image stays and the panel shows why.
"""

from __future__ import annotations

import gc
import hashlib
import json
import os
import signal
import sys
import time
from collections import deque
from dataclasses import replace
from pathlib import Path

import numpy as np

from glintview import context
from glintview.errors import BadInput, WorkFailed
from glintview.output import atomic_write_bytes, view_channels, write_exr, write_png
from glintview.viewer import compare, presets, texels
from glintview.viewer.model import SIDES, ViewerModel
from glintview.viewer.options import Options, Prepared, prepare
from glintview.viewer.orbit import Orbit
from glintview.viewer.record import Recorder
from glintview.viewer.refine import Refiner
from glintview.viewer.timings import FrameClock, median

VIEW_CAMERA = "viewer"
FONT = "Roboto/Roboto-Regular.ttf"
FONT_SIZE = 15.0


def _ignore(*args) -> None:
    """A glfw callback that drops the event."""


class SlowPhases:
    """The slowest frames since the last report, each with its thread time by phase (ms)."""

    PHASES = ("poll and inputs", "script", "panel", "viewport and imgui render", "frame key and asset check",
              "after GL")
    PANEL_PARTS = 3  # the panel's costliest parts kept for each slow frame

    def __init__(self, keep: int = 12):
        self.keep = keep
        self._frames: list[tuple[float, int, tuple]] = []

    def note(self, frame: int, ms: float, phases: tuple, start: float = 0.0, usage: tuple | None = None,
             end: float = 0.0, panel: list | tuple = ()) -> None:
        """``start``, ``end``: the frame's span on CLOCK_MONOTONIC (time.monotonic), which every process on
        the machine shares: a soak lines a slow frame up with what a probe process measured at that moment.
        ``usage``: two ``thread_usage`` readings, the frame's start and its GL work (every phase but the
        bookkeeping after GL); turned into counts (``usage_delta``) only for the frames kept. ``panel``: the
        panel's parts, (name, thread seconds) in order (Panel.parts)."""
        import heapq

        item = (ms, frame, phases, (start, end), usage, panel)
        if len(self._frames) < self.keep:
            heapq.heappush(self._frames, item)
        elif ms > self._frames[0][0]:
            heapq.heapreplace(self._frames, item)

    def _parts(self, phases: tuple, panel) -> dict:
        """The panel's costliest parts (ms), with the panel phase's time outside them (imgui's new frame, the
        layout of the window) as a part of its own."""
        parts = [(name, sec * 1e3) for name, sec in panel]
        if parts:
            outside = phases[self.PHASES.index("panel")] - sum(ms for _, ms in parts)
            parts.append(("new frame and window layout", max(0.0, outside)))
        return {name: round(ms, 3) for name, ms in sorted(parts, key=lambda p: p[1], reverse=True)[:self.PANEL_PARTS]}

    def take(self) -> list:
        out = [{"frame": f, "ms": round(ms, 3), "start": round(t[0], 6), "end": round(t[1], 6),
                **{k: round(x, 3) for k, x in zip(self.PHASES, ph)}, **(usage_delta(*u) if u else {}),
                "panel parts": self._parts(ph, panel)}
               for ms, f, ph, t, u, panel in sorted(self._frames, key=lambda x: x[:2], reverse=True)]
        self._frames = []
        return out


def thread_usage():
    """The kernel's counts for the calling thread (getrusage RUSAGE_THREAD: one system call)."""
    import resource

    return resource.getrusage(resource.RUSAGE_THREAD)


def usage_delta(a, b) -> dict:
    """Between two ``thread_usage`` readings: page faults (minor: a fresh page of memory mapped; major: read
    from disk), context switches (voluntary: the thread waited; involuntary: the scheduler took the core),
    and the kernel's share of the thread's time (ms; sampled by the kernel at its tick, so coarse)."""
    return {"minor faults": b.ru_minflt - a.ru_minflt, "major faults": b.ru_majflt - a.ru_majflt,
            "waits": b.ru_nvcsw - a.ru_nvcsw, "preempted": b.ru_nivcsw - a.ru_nivcsw,
            "kernel ms": round((b.ru_stime - a.ru_stime) * 1e3, 3)}


class GcClock:
    """The collector's pauses (gc.callbacks), per frame and in all, so a slow frame can be told from a collection."""

    def __init__(self):
        self._t0: float | None = None
        self.frame_ms = 0.0  # in the frame being run
        self.ms: deque[float] = deque(maxlen=1000)  # per frame, alongside FrameClock.cpu_ms
        self.count = [0, 0, 0]
        self.total_ms = [0.0, 0.0, 0.0]
        self.max_ms = [0.0, 0.0, 0.0]

    def __call__(self, phase: str, info: dict) -> None:
        if phase == "start":
            self._t0 = time.perf_counter()
        elif self._t0 is not None:
            ms = (time.perf_counter() - self._t0) * 1e3
            g = info.get("generation", 2)
            self.count[g] += 1
            self.total_ms[g] += ms
            self.max_ms[g] = max(self.max_ms[g], ms)
            self.frame_ms += ms
            self._t0 = None

    def end_frame(self) -> None:
        self.ms.append(self.frame_ms)
        self.frame_ms = 0.0

    def summary(self) -> dict:
        return {"collections": list(self.count), "total_ms": [round(x, 3) for x in self.total_ms],
                "max_ms": [round(x, 3) for x in self.max_ms], "frozen": gc.get_freeze_count()}


def run(opts: Options) -> int:
    return Viewer(prepare(opts)).run()


class Viewer:
    def __init__(self, prepared: Prepared):
        self.opts = prepared.options
        self.catalog = prepared.catalog
        self.registry = prepared.catalog.registry
        self.shaders_root = prepared.shaders_root
        self.model = ViewerModel(prepared.scene, self.registry)
        self.camera_name = self.opts.camera or prepared.scene.default_camera
        self.orbit = Orbit.from_camera(prepared.scene.camera(self.camera_name))
        self._probe_camera = prepared.scene.camera(self.camera_name) if prepared.scene.is_probe else None
        self.actions = prepared.actions
        self.frame = 0
        self.render_error: str | None = None
        self.gl_warning: str | None = None
        self.internal_size = (0, 0)
        self.footprint: float | None = None  # the centre pixel's texture footprint, uv units^2 (viewer/texels.py)
        self._assets: tuple = ()
        self._assets_polled = float("-inf")
        self.clock = FrameClock()
        self._screenshots: list[tuple[Path, str]] = []
        self._drag: tuple[str, int] | None = None
        self._rendered_key = None
        self.stood_in = False  # the image on screen drew another sun's sky while the light was dragged
        self._key = None
        self._calm = 0
        # glibc's free heap memory given back (glintview/soak/live.py), unless the soaks measure without it
        self.trimmer = None if _plain_heap() else _trimmer()
        self._viewport_px = (1, 1)
        self.view_rect = (0, 0, 1, 1)
        self.render_count = 0  # scene renders so far (new timer samples)
        self.recorder = Recorder(prepared.scene.name)  # Shift+R: the view into a video (viewer/record.py)
        self.gc_clock = GcClock()
        self.thread_ms: deque[float] = deque(maxlen=1000)  # per frame, as clock.cpu_ms, in thread CPU time
        self.phases = SlowPhases()
        self._stop = False  # SIGTERM: close as the window's close button does
        self._old_sigterm = None

    # ============================================================ setup
    def _open(self) -> None:
        import OpenGL

        OpenGL.ERROR_CHECKING = False  # a stray GL error must not raise inside imgui's renderer; see gl_warning
        import glfw
        from imgui_bundle import imgui, implot

        from glintview.glsl.library import ShaderLibrary
        from glintview.renderer import Renderer
        from glintview.timing import timer_for
        from glintview.viewer.backend import Backend
        from glintview.viewer.panel import Panel
        from glintview.viewer.present import Presenter
        from glintview.viewer.reload import Reloader
        from glintview.viewer.script import Runner

        self.glfw, self.imgui = glfw, imgui
        w, h = self.opts.size
        self.window, self.ctx = context.window(w, h, f"glintview: {self.model.scene.name}", self.opts.visible)
        glfw.swap_interval(0 if self.opts.scripted else 1)
        info = context.info(self.ctx)
        self.software = info.is_software
        self.renderer_name = info.describe()
        self.imgui_ctx = imgui.create_context()
        self.implot_ctx = implot.create_context()
        io = imgui.get_io()
        io.set_ini_filename(None)
        self._font(io)
        imgui.style_colors_dark()
        style = imgui.get_style()
        style.window_rounding = 0.0
        style.frame_rounding = 3.0
        style.grab_rounding = 3.0
        style.item_spacing = imgui.ImVec2(6.0, 5.0)
        self.backend = Backend(self.window)
        if self.opts.scripted:
            # scripted runs see only the script's mouse: the pointer of the display (Xvfb's sits
            # in the middle of the screen) must not hover widgets or drag the camera
            glfw.set_cursor_pos_callback(self.window, _ignore)
            glfw.set_mouse_button_callback(self.window, _ignore)
            glfw.set_scroll_callback(self.window, _ignore)
            io.add_mouse_pos_event(-1.0, -1.0)
        self.library = ShaderLibrary(self.ctx, self.shaders_root)
        self.timers = {"A": timer_for(self.ctx), "B": timer_for(self.ctx)}
        self.timer_kind = self.timers["A"].kind
        self.renderer = Renderer(self.ctx, self.library, self.catalog, timer=self.timers["A"])
        self.presenter = Presenter(self.ctx)
        self.reloader = Reloader(self.library, catalog=self.catalog, on_catalog=self.adopt_catalog)
        self.refiner = Refiner(self.software, full_scale=self.opts.render_scale, continuous=self.opts.continuous)
        self.panel = Panel(self)
        self.runner = Runner(self.actions, self, str(self.opts.script)) if self.actions is not None else None

    def _font(self, io) -> None:
        import imgui_bundle

        path = Path(imgui_bundle.__file__).parent / "assets" / "fonts" / FONT
        if path.is_file():
            try:
                io.fonts.add_font_from_file_ttf(str(path), FONT_SIZE)
            except Exception:  # the built-in font will do
                pass

    def _close(self) -> None:
        from imgui_bundle import imgui, implot

        recorder = getattr(self, "recorder", None)
        if recorder is not None and recorder.active:  # closing the window (or Ctrl-C) finishes the file
            recorder.stop()
            print(recorder.message[0], flush=True)

        for name in ("backend",):
            obj = getattr(self, name, None)
            if obj is not None:
                try:
                    obj.shutdown()
                except Exception:
                    pass
        if getattr(self, "implot_ctx", None) is not None:
            implot.destroy_context(self.implot_ctx)
        if getattr(self, "imgui_ctx", None) is not None:
            imgui.destroy_context(self.imgui_ctx)
        for name in ("presenter", "renderer", "library"):
            obj = getattr(self, name, None)
            if obj is not None:
                obj.release()
        for t in getattr(self, "timers", {}).values():
            if hasattr(t, "release"):
                t.release()
        if getattr(self, "ctx", None) is not None:
            self.ctx.release()
        if getattr(self, "window", None) is not None:
            self.glfw.destroy_window(self.window)
            self.glfw.terminate()
        if self.gc_clock in gc.callbacks:
            gc.callbacks.remove(self.gc_clock)
        if self._old_sigterm is not None:
            signal.signal(signal.SIGTERM, self._old_sigterm)
            self._old_sigterm = None

    # ============================================================ loop
    def run(self) -> int:
        try:
            if not _plain_heap():
                _tune_heap()
            self._open()
            self._settle()
            return self._loop()
        finally:
            self._close()

    def _settle(self) -> None:
        """After start-up: time the collector, freeze what start-up made, close on SIGTERM.

        Start-up leaves some 100,000 objects the collector tracks (modules, imgui's and moderngl's
        wrappers, the catalog, a script's actions) that live as long as the process; without
        gc.freeze() every full collection walks all of them again (measured in docs/reliability.md).
        """
        gc.callbacks.append(self.gc_clock)
        if not _plain_heap():
            gc.collect()
            gc.freeze()
        try:
            self._old_sigterm = signal.signal(signal.SIGTERM, self._on_sigterm)
        except ValueError:  # not the main thread: no handler
            self._old_sigterm = None

    def _on_sigterm(self, signum, frame) -> None:
        self._stop = True

    def _loop(self) -> int:
        glfw, imgui = self.glfw, self.imgui
        deadline = time.monotonic() + self.opts.timeout
        seen = (-1, -1)
        while True:
            idle = (not self.opts.scripted and not self.refiner.continuous and self._calm > 4
                    and not self.render_pending() and not self.recorder.active)
            if idle:
                glfw.wait_events_timeout(self.reloader.interval)  # sleep until input or the next reload poll
            else:
                glfw.poll_events()
            if glfw.window_should_close(self.window) or self._stop:
                break
            tp, tq, u0 = time.perf_counter(), time.thread_time(), thread_usage()
            reloaded = self.reloader.poll()
            poll_s, poll_q = time.perf_counter() - tp, time.thread_time() - tq
            news = (self.backend.events, self.reloader.news)
            if idle and not reloaded and news == seen:
                self.clock.pause()
                if self.trimmer is not None:
                    self.trimmer(time.monotonic())  # at rest, not on the next interaction's first frame
                continue  # nothing happened: the picture on screen is still right
            seen = news
            t0, q0, m0 = time.perf_counter(), time.thread_time(), time.monotonic()
            if self.trimmer is not None:
                # a rebuild frees the old programs' compiler and JIT memory in small pieces that glibc
                # keeps in its arenas, and a long session's arrays, coming and going, leave free memory
                # in the main heap that glibc holds on to: given back after a rebuild and every
                # TRIM_EVERY_S (docs/reliability.md: hot reload, and the viewer soak's slope)
                self.trimmer(m0, force=reloaded)
            if reloaded:
                for t in self.timers.values():
                    t.discard()  # the first frame after a compile is unreliable on any timer (docs/platform.md)
            else:
                t0 -= poll_s  # an ordinary poll (a few stat calls) is the viewer's own CPU time
                q0 -= poll_q
            self.backend.process_inputs()
            qa = time.thread_time()
            if self.runner is not None:
                self.runner.step(self.frame)
            qb = time.thread_time()
            imgui.new_frame()
            panel_rect, view_rect, fb = self._layout()
            self.panel.draw(panel_rect)
            qc = time.thread_time()
            interacting = self._viewport_input(view_rect) or self.panel.widgets.active
            imgui.render()
            qd = time.thread_time()
            now = time.monotonic()
            self._maybe_follow_probe()
            self._key = (self.model.revision, self.orbit, self._viewport_px, self.reloader.generation,
                         self._asset_stamps(now))
            # an image drawn with a stand-in sky (the light dragged under the sky) is drawn again with its
            # own when the drag ends
            dirty = self._key != self._rendered_key or (self.stood_in and not interacting)
            full_pixels = self._viewport_px[0] * self._viewport_px[1]
            qe, ud = time.thread_time(), thread_usage()
            cpu_s, cpu_q = time.perf_counter() - t0, qe - q0
            # a reload's first image comes at the drag resolution (fast), refined right after
            scale = self.refiner.decide(now, dirty, interacting, full_pixels, quick=reloaded)
            if self.recorder.active:
                scale = 1.0  # recording: every frame, at the viewport's full size
            # a recording's frames are each the real thing: no stand-in sky in them (record.py)
            rendered = scale is not None and self._render(scale, dragging=interacting and not self.recorder.active)
            if rendered and self.recorder.active:
                self._record()
            self.presenter.ensure_composite(fb)
            self.presenter.compose((0, 0, *self._viewport_px))
            t2 = time.perf_counter()
            self.backend.render(imgui.get_draw_data())
            self.clock.gl_submit_ms.append((time.perf_counter() - t2) * 1e3)
            self.presenter.to_screen(fb)
            glfw.swap_buffers(self.window)
            t3, q3 = time.perf_counter(), time.thread_time()
            if rendered:
                self.reloader.presented(refined=not self.refiner.coarse)
                self.clock.rendered()
            err = self.ctx.error
            if err != "GL_NO_ERROR":
                self.gl_warning = f"GL error {err} at frame {self.frame} (reported, not fatal)"
            for t in self.timers.values():
                t.collect()
                if rendered:
                    t.frame_end()
            cpu_s += time.perf_counter() - t3  # bookkeeping after the GL work of the frame
            after_q = time.thread_time() - q3  # read once: the phases must add up to cpu_q exactly
            cpu_q += after_q
            self.clock.cpu_ms.append(cpu_s * 1e3)
            # the same spans in this thread's CPU time: what the wall clock adds to it is time the thread
            # waited (a disk's fsync, the scheduler giving the core to another process), not work
            self.thread_ms.append(cpu_q * 1e3)
            # where the thread's time went, for the slowest frames of a report: poll and inputs, the
            # script's actions, the panel, the viewport and imgui's render, the frame's key (the probe
            # camera, the asset files' stamps), the bookkeeping after GL: together the frame's CPU time
            self.phases.note(self.frame, cpu_q * 1e3, ((qa - q0) * 1e3, (qb - qa) * 1e3, (qc - qb) * 1e3,
                                                       (qd - qc) * 1e3, (qe - qd) * 1e3,
                                                       after_q * 1e3),
                             m0 - poll_s if not reloaded else m0, (u0, ud), time.monotonic(), self.panel.parts)
            self.gc_clock.end_frame()
            self._write_screenshots()
            self.clock.tick()
            self._calm = 0 if (interacting or rendered or imgui.get_io().mouse_delta.x or imgui.get_io().mouse_delta.y) else self._calm + 1
            self.frame += 1
            if self.opts.scripted:
                if (self.runner is None or self.runner.done) and self.frame >= (self.opts.frames or 1):
                    break
                if time.monotonic() > deadline:
                    raise WorkFailed(f"scripted run did not finish within {self.opts.timeout:g} s (frame {self.frame})")
        if self.opts.screenshot is not None:
            write_png(self.opts.screenshot, self.presenter.read_composite())
            print(f"wrote {self.opts.screenshot} ({self.presenter.composite.size[0]}x{self.presenter.composite.size[1]}, "
                  f"frame {self.frame}, {self.model.get('material.method', 0)})")
        problems = self.reloader.problems() if self.opts.scripted else []
        for p in problems:  # a scripted run that ends on a broken shader did not do its work
            print(f"glintview: error: {p.program}: {p.message}", file=sys.stderr)
        return 1 if problems else 0

    def _layout(self):
        """(panel rect, viewport rect) in window coordinates, and the framebuffer size."""
        ww, wh = self.backend.window_size
        fw, fh = self.backend.framebuffer_size
        ww, wh, fw, fh = max(ww, 1), max(wh, 1), max(fw, 1), max(fh, 1)
        pw = self.opts.panel_width or int(min(400, max(280, 0.36 * ww)))
        pw = min(pw, ww - 32)
        sx = fw / ww
        self._viewport_px = (max(1, int(round((ww - pw) * sx))), fh)
        self.view_rect = (0, 0, ww - pw, wh)
        return (ww - pw, 0, pw, wh), self.view_rect, (fw, fh)

    # ============================================================ input
    def _viewport_input(self, rect) -> bool:
        imgui = self.imgui
        io = imgui.get_io()
        mx, my = io.mouse_pos.x, io.mouse_pos.y
        x, y, w, h = rect
        inside = x <= mx < x + w and y <= my < y + h
        free = inside and not io.want_capture_mouse
        m = self.model
        hot = m.compare and free and compare.near_divider(mx, my, rect, m.divider)
        if self._drag is None and free:
            for button in (0, 1, 2):
                if imgui.is_mouse_clicked(button):
                    if button == 0 and hot:
                        mode = "divider"
                    elif button == 0 and not io.key_shift:
                        mode = "orbit"
                    else:
                        mode = "pan"
                    self._drag = (mode, button)
                    break
        wheel = io.mouse_wheel if free else 0.0
        if wheel:
            self.move_camera("zoom", wheel, 0.0)
        if self._drag is not None:
            mode, button = self._drag
            if not imgui.is_mouse_down(button):
                self._drag = None
            elif mode == "divider":
                m.set_compare(divider=compare.divider_at(mx, rect))
            elif io.mouse_delta.x or io.mouse_delta.y:
                self.move_camera(mode, io.mouse_delta.x, io.mouse_delta.y)
        if hot or (self._drag is not None and self._drag[0] == "divider"):
            imgui.set_mouse_cursor(imgui.MouseCursor_.resize_ew)
        if not io.want_capture_keyboard and imgui.is_key_pressed(imgui.Key.r, False):
            if io.key_shift:
                self.recorder.toggle()
            else:
                self.reset_camera()
        if not self.presenter.has_image:
            text = "no image: see the shader error in the panel" if self.reloader.problems() else "rendering..."
            size = imgui.calc_text_size(text)
            imgui.get_background_draw_list().add_text(
                imgui.ImVec2(x + (w - size.x) / 2, y + (h - size.y) / 2),
                imgui.get_color_u32(imgui.ImVec4(0.8, 0.8, 0.8, 1.0)), text)
        if m.compare:
            labels = compare.labels(m)
            compare.draw_overlay(imgui.get_background_draw_list(), rect, m.divider, labels,
                                 hot or (self._drag is not None and self._drag[0] == "divider"))
        return self._drag is not None or bool(wheel)

    # ============================================================ methods
    def adopt_catalog(self, catalog) -> None:
        """The method files changed (hot reload): list new methods, drop removed ones, new controls."""
        from glintview.registry import keeping

        in_use = {self.model.get("material.method", i) for i in range(len(SIDES))}
        catalog = keeping(catalog, self.catalog, in_use)
        self.catalog = catalog
        self.registry = catalog.registry
        self.renderer.catalog = catalog
        gone = self.model.adopt(catalog.registry)
        self.panel.methods_changed()
        if gone:
            self.panel.say(f"method file removed: {', '.join(gone)}; showing "
                           f"{catalog.registry['material.method'].default}", False)

    # ============================================================ camera
    def select_camera(self, name: str) -> None:
        scene = self.model.scene_for(0)
        self.orbit = Orbit.from_camera(scene.camera(name))
        self.camera_name = name

    def reset_camera(self) -> None:
        self.select_camera(self.camera_name)

    def move_camera(self, kind: str, a: float, b: float) -> None:
        h = self._viewport_px[1] / max(self._fb_scale(), 1e-9)
        if kind == "orbit":
            self.orbit = self.orbit.rotated(a, b)
        elif kind == "pan":
            self.orbit = self.orbit.panned(a, b, h)
        elif kind == "zoom":
            self.orbit = self.orbit.zoomed(a)
        else:
            raise ValueError(kind)

    def set_fov(self, fov: float) -> None:
        self.orbit = self.orbit.with_fov(fov)

    def _fb_scale(self) -> float:
        return self.backend.framebuffer_size[0] / max(self.backend.window_size[0], 1)

    def _maybe_follow_probe(self) -> None:
        """A probe scene's camera follows probe.* (tilt, extent): so does the view."""
        if not self.model.scene.is_probe:
            return
        cam = self.model.scene_for(0).camera(None)
        if cam != self._probe_camera:
            self._probe_camera = cam
            self.orbit = Orbit.from_camera(cam)

    # ============================================================ rendering
    def render_pending(self) -> bool:
        """A change not yet rendered, a coarse image awaiting refinement, or a stand-in sky awaiting its own."""
        return self._key != self._rendered_key or self.refiner.pending or self.stood_in

    def _render(self, scale: float, dragging: bool = False) -> bool:
        r, m = self.renderer, self.model
        vw, vh = self._viewport_px
        size = (max(1, int(round(vw * scale))), max(1, int(round(vh * scale))))
        cam = self.orbit.camera(VIEW_CAMERA)
        size_changed = r.size != size
        r.resize(size)
        ok, error, stood_in, made_ms = True, None, False, 0.0
        t0 = time.perf_counter()
        for side, box in compare.scissors(m.divider, size, m.compare):
            scene = m.scene_for(side)
            scene = replace(scene, cameras={**scene.cameras, VIEW_CAMERA: cam})
            method = scene.values["material.method"]
            needed = (
                self.reloader.ensure(f"mesh.vert + shade.frag (glints/{method}.glsl)", lambda: r.shading_program(method, scene.values)),
                self.reloader.ensure("mesh.vert + depth.frag", r.depth_program),
                self.reloader.ensure("fullscreen.vert + tonemap.frag", r.tonemap_program),
            )
            if any(h is None for h in needed):
                ok = False
                continue
            r.timer = self.timers[SIDES[side]]
            r.hdr_fbo.scissor = box
            r.ldr_fbo.scissor = box
            try:
                r.render(scene, VIEW_CAMERA, size, dragging=dragging)
                stood_in, made_ms = stood_in or r.stood_in, made_ms + r.made_ms
            except Exception as e:  # never end the loop: say so, keep the last image
                ok, error = False, f"{type(e).__name__}: {e}"
        r.hdr_fbo.scissor = None
        r.ldr_fbo.scissor = None
        r.timer = self.timers["A"]
        self.render_error = error
        if ok or not size_changed:
            self.presenter.keep(r.ldr_fbo)
            self.internal_size = size
            self.footprint = self._centre_footprint() if ok else None
        self._rendered_key = self._key
        self.stood_in = stood_in
        if self.software:
            self.ctx.finish()
        # the cost model of drags is the drawing's: a sky made in this render (0.15 s) would make the next
        # drag start coarser than it needs
        self.refiner.note(scale, size[0] * size[1], (time.perf_counter() - t0) * 1e3 - made_ms)
        self.render_count += 1
        return True

    ASSET_POLL_S = 0.25  # how often the files a scene reads (maps, environment, mesh) are stat-ed

    def _asset_stamps(self, now: float) -> tuple:
        """(path, modification, size) of every file the shown scenes read, so that a saved map,
        environment image or mesh file re-renders like a saved shader (their caches key by it too)."""
        if now - self._assets_polled < self.ASSET_POLL_S:
            return self._assets
        self._assets_polled = now
        paths = set()
        for side in range(2 if self.model.compare else 1):
            scene = self.model.scene_for(side)
            if getattr(scene, "file", None):
                paths.add(scene.file)
            for p in self.registry:
                value = scene.values.get(p.key)
                if p.kind == "file" and value and value not in p.choices:
                    paths.add(value)
        stamps = []
        for path in sorted(paths):
            try:
                st = os.stat(path)
                stamps.append((path, st.st_mtime_ns, st.st_size))
            except OSError:
                stamps.append((path, None, None))
        self._assets = tuple(stamps)
        return self._assets

    def _centre_footprint(self) -> float | None:
        """The centre pixel's texture footprint (uv units^2; the beauty view's alpha), for the panel's readout."""
        if self.model.get("render.view", 0) != "beauty" or self.renderer.size is None:
            return None
        w, h = self.renderer.size
        data = self.renderer.hdr_fbo.read(viewport=(w // 2, h // 2, 1, 1), components=4, dtype="f4")
        return float(np.frombuffer(data, dtype="f4")[3])

    def _record(self) -> None:
        image = self.presenter.read_display()
        if image is not None:
            self.recorder.add(image, compare.labels(self.model) if self.model.compare else None)

    def timers_shown(self) -> dict:
        return {"A": self.timers["A"], "B": self.timers["B"]} if self.model.compare else {"A": self.timers["A"]}

    # ============================================================ files
    def _target(self, path, suffix: str) -> Path:
        path = Path(path)
        if path.suffix.lower() != suffix:
            raise BadInput(f"{path}: expected a file name ending in {suffix}")
        if not path.parent.exists() and path.parent == Path("out"):
            path.parent.mkdir()
        if not path.parent.is_dir():
            raise BadInput(f"{path}: the folder {path.parent} does not exist")
        return path

    def save_preset(self, path, strict: bool = False) -> bool:
        try:
            target = self._target(path, ".toml")
            presets.save(self.model.scene_for(None), self.registry, target, camera=self.orbit.camera(VIEW_CAMERA))
        except BadInput as e:
            self.panel.say(str(e), False)
            if strict:
                raise
            return False
        self.panel.say(f"saved {target}")
        return True

    def load_preset(self, path, strict: bool = False) -> bool:
        try:
            scene = presets.load(path, self.registry)
        except BadInput as e:
            self.panel.say(str(e), False)
            if strict:
                raise
            return False
        self.model.load(scene)
        self.camera_name = scene.default_camera
        self._probe_camera = None
        self.select_camera(self.camera_name)
        self.panel.say(f"loaded {path}")
        return True

    def request_screenshot(self, path, what: str = "window") -> None:
        """Queue a screenshot: a .png of the window or the scene image, or an .exr of the scene image's
        linear HDR (the shading pass of the last frame: both sides when comparing; the view's channels)."""
        try:
            exr = Path(path).suffix.lower() == ".exr"
            self._screenshots.append((self._target(path, ".exr" if exr else ".png"), "scene" if exr else what))
        except BadInput as e:
            self.panel.say(str(e), False)
            if self.opts.scripted:
                raise

    def _write_screenshots(self) -> None:
        for path, what in self._screenshots:
            try:
                if path.suffix.lower() == ".exr":
                    if not self.presenter.has_image or self.renderer.size is None:
                        raise WorkFailed("no scene image yet")
                    image = self.renderer.read_hdr()
                    write_exr(path, view_channels(self.model.get("render.view", 0), image))
                else:
                    image = self.presenter.read_composite() if what == "window" else self.presenter.read_display()
                    if image is None:
                        raise WorkFailed("no scene image yet")
                    write_png(path, image)
                self.panel.say(f"wrote {path} ({image.shape[1]}x{image.shape[0]})")
            except (OSError, WorkFailed, BadInput) as e:
                self.panel.say(f"{path}: {e}", False)
                if self.opts.scripted:
                    raise WorkFailed(f"{path}: cannot write the screenshot: {e}") from e
        self._screenshots.clear()

    # ============================================================ report
    def _uniforms(self, side: int) -> dict:
        method = self.model.get("material.method", side)
        out = {}
        try:
            handle = self.renderer.shading_program(method, self.model.scene_for(side).values)
        except Exception:
            return out
        prog = handle.program
        import moderngl

        for p in self.registry:
            if p.uniform and p.uniform in prog and isinstance(prog[p.uniform], moderngl.Uniform):
                v = prog[p.uniform].value
                out[p.uniform] = list(v) if isinstance(v, tuple) else v
        return out

    def write_report(self, path: Path) -> None:
        image = self.presenter.read_display()
        problems = [{"program": p.program, "message": p.message, "locations": [list(x) for x in p.locations]}
                    for p in self.reloader.problems()]
        data = {
            "frame": self.frame,
            "scene": self.model.scene.label,
            "renderer": self.renderer_name,
            "timer_kind": self.timer_kind,
            "compare": self.model.compare,
            "divider": self.model.divider,
            "values": {s: self.model.as_dict(i) for i, s in enumerate(SIDES)},
            "uniforms": {s: self._uniforms(i) for i, s in enumerate(SIDES)},
            "hints": dict(self.model.hints),
            "problems": problems,
            "methods": self.catalog.method_names,
            "render_error": self.render_error,
            "gl_warning": self.gl_warning,
            "reloads": [{"program": e.program, "ok": e.ok, "when": e.when, "compile_s": e.compile_s, "latency_s": e.latency_s,
                         "refined_s": e.refined_s,
                         "detect_s": None if e.saved is None or e.detected is None else e.detected - e.saved,
                         "error": e.error} for e in self.reloader.events],
            "image": None if image is None else {
                "size": [image.shape[1], image.shape[0]], "mean": float(image.mean()),
                "sha1": hashlib.sha1(image.tobytes()).hexdigest()},
            "timings_ms": {s: {n: median(t.samples[n]) for n in list(t.samples)} for s, t in self.timers.items()},
            "cpu": self.clock.summary(),
            "cpu_ms_last": list(self.clock.cpu_ms),  # per frame, the last one frame - 1
            "gc_ms_last": list(self.gc_clock.ms),  # the collector's pauses in those frames
            "thread_ms_last": list(self.thread_ms),  # the spans of cpu_ms_last in the thread's CPU time
            "slow_phases": self.phases.take(),
            "panel_parts": self.panel.take_totals(),
            "gc": self.gc_clock.summary(),
            "refine": self.refiner.status(),
            "footprint": self.footprint,
            "texels": texels.readout(self.footprint, self.model.scene_for(0).values,
                                     self.renderer.maps.sizes(self.model.scene_for(0).values)),
            "camera": {"preset": self.camera_name, **{k: v for k, v in vars(self.orbit.camera()).items() if k != "name"}},
            # the script's log and edits since the previous report (each report takes its share, so a
            # long run does not hold all of them: the soaks join the reports' shares)
            "script_log": self._take(self.runner.log) if self.runner else [],
            "script_edits": self._take(self.runner.edits) if self.runner else [],
            "resources": {**_resources(), "held": self._held(),
                          "heap_trims": self.trimmer.summary() if self.trimmer is not None else None},
        }
        atomic_write_bytes(path, json.dumps(data, indent=1, default=str).encode("utf-8"))


    def _held(self) -> dict[str, int]:
        """What the viewer's caches hold (its renderer's, and the A/B pair's timer queries): what the live GL
        objects in the same report are made of."""
        held = dict(self.renderer.held())
        held["timer queries"] = sum(t.held() for t in self.timers.values())
        return held

    @staticmethod
    def _take(items: list) -> list:
        out = list(items)
        items.clear()
        return out


PLAIN_HEAP = "GLINTVIEW_VIEWER_PLAIN_HEAP"
# The viewer gives glibc's free heap memory back this often (malloc_trim(0), in the frame's poll phase,
# and on the idle path): in a 20-minute soak at commit f4b1708 resident memory rose 0.135 MB a minute
# while resident memory less glibc's free memory stayed at 373.6 to 373.7 MB: the rise was the free
# memory glibc kept (docs/reliability.md, the findings). A trim of 29 MB free took 3.3 ms, the next ones
# 0.2 to 0.3 ms (a test heap of 4000 arrays of 1 to 100 KB, 600 freed); in the viewer soak (300 rounds)
# 7 trims took 2.2 ms in all, the longest 0.41 ms.
TRIM_EVERY_S = 30.0


def _plain_heap() -> bool:
    """``GLINTVIEW_VIEWER_PLAIN_HEAP=1``: none of the heap settings below (gc.freeze, malloc_trim after a
    rebuild and every TRIM_EVERY_S, large allocations mapped on their own), so that the soaks can measure what they do
    (``python -m glintview.soak.viewer --plain-heap``; docs/reliability.md)."""
    import os

    return os.environ.get(PLAIN_HEAP, "") not in ("", "0")


def _trimmer():
    from glintview.soak import live

    return live.Trimmer(TRIM_EVERY_S, time.monotonic())


def _tune_heap() -> None:
    """Large allocations mapped on their own (glintview/soak/live.py): the viewer's images, skies and
    readbacks come and go at a few MB each; in glibc's heaps they left holes that grew the process
    (measured in docs/reliability.md: the viewer soak)."""
    from glintview.soak import live

    live.mmap_large_allocations()


def _resources() -> dict:
    """Live GL objects and resident memory (glintview/soak/live.py), for soaks of a long run."""
    from glintview.soak import live

    return {"rss_kb": live.rss_kb(), "gl_objects": live.gl_objects(),
            "malloc_kb": live.malloc_kb(), "mappings_kb": live.mappings_kb(), "python": live.python_heap()}
