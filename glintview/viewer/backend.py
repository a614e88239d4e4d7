"""imgui-bundle's glfw backend, with window sizes kept from glfw's callbacks.

``GlfwRenderer.process_inputs`` asks glfw for the window and framebuffer
sizes every frame; on X11 each is a round trip to the X server (about
0.15 ms each through the Python binding), most of the viewer's per-frame
CPU budget. Here the sizes come from the resize callbacks instead, and the
viewer's layout reads the same cached values.
"""

from __future__ import annotations

import glfw
from imgui_bundle import imgui
from imgui_bundle.python_backends import compute_fb_scale
from imgui_bundle.python_backends.glfw_backend import GlfwRenderer


class Backend(GlfwRenderer):
    """``events`` counts every input, resize and expose event, so an idle viewer can skip frames."""

    def __init__(self, window):
        self.window_size = tuple(glfw.get_window_size(window))
        self.framebuffer_size = tuple(glfw.get_framebuffer_size(window))
        self.events = 0
        super().__init__(window)
        glfw.set_framebuffer_size_callback(window, self.framebuffer_callback)
        glfw.set_window_refresh_callback(window, self.refresh_callback)

    def resize_callback(self, window, width, height):
        self.events += 1
        self.window_size = (width, height)
        super().resize_callback(window, width, height)

    def framebuffer_callback(self, window, width, height):
        self.events += 1
        self.framebuffer_size = (width, height)

    def refresh_callback(self, window):
        self.events += 1

    def keyboard_callback(self, *args):
        self.events += 1
        super().keyboard_callback(*args)

    def char_callback(self, *args):
        self.events += 1
        super().char_callback(*args)

    def mouse_callback(self, *args, **kwargs):
        self.events += 1
        super().mouse_callback(*args, **kwargs)

    def mouse_button_callback(self, *args):
        self.events += 1
        super().mouse_button_callback(*args)

    def scroll_callback(self, *args):
        self.events += 1
        super().scroll_callback(*args)

    def process_inputs(self):
        io = self.io
        io.display_size = imgui.ImVec2(*self.window_size)
        io.display_framebuffer_scale = imgui.ImVec2(*compute_fb_scale(self.window_size, self.framebuffer_size))
        now = glfw.get_time()
        io.delta_time = max(now - self._gui_time, 1e-3) if self._gui_time else 1.0 / 60.0
        self._gui_time = now
