"""The viewer's own framebuffers: the last good scene image, the window composite, the screen.

* ``display``: a copy of the renderer's tonemapped image, taken only after
  a render that succeeded, so a failed render (a shader that never built)
  never replaces the picture on screen.
* ``composite``: an offscreen RGBA8 framebuffer of the window's size; the
  scene image (scaled into the viewport rectangle) and the imgui panel are
  drawn into it, and it is what screenshots read (docs/platform.md: reading the
  default framebuffer leaves a GL error).
* the screen: the composite drawn to the window's default framebuffer.
"""

from __future__ import annotations

import moderngl
import numpy as np

_VERT = """
#version 330 core
out vec2 vUv;
void main() {
    vec2 p = vec2((gl_VertexID << 1) & 2, gl_VertexID & 2);
    vUv = p;
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
"""
_FRAG = """
#version 330 core
uniform sampler2D uImage;
in vec2 vUv;
out vec4 fragColor;
void main() { fragColor = vec4(texture(uImage, vUv).rgb, 1.0); }
"""

BACKGROUND = (0.09, 0.09, 0.10)


class Presenter:
    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self.program = ctx.program(vertex_shader=_VERT, fragment_shader=_FRAG)
        self.vao = ctx.vertex_array(self.program, [])
        self.display = self.display_fbo = None
        self.composite = self.composite_fbo = None
        self.has_image = False

    # ------------------------------------------------------------ targets
    def _ensure_display(self, size: tuple[int, int]) -> None:
        if self.display is not None and self.display.size == size:
            return
        for obj in (self.display_fbo, self.display):
            if obj is not None:
                obj.release()
        self.display = self.ctx.texture(size, 4, dtype="f1")
        self.display.filter = (moderngl.LINEAR, moderngl.LINEAR)
        self.display.repeat_x = self.display.repeat_y = False
        self.display_fbo = self.ctx.framebuffer([self.display])

    def ensure_composite(self, size: tuple[int, int]) -> None:
        if self.composite is not None and self.composite.size == size:
            return
        for obj in (self.composite_fbo, self.composite):
            if obj is not None:
                obj.release()
        self.composite = self.ctx.texture(size, 4, dtype="f1")
        self.composite.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self.composite_fbo = self.ctx.framebuffer([self.composite])

    # ------------------------------------------------------------ frame
    def keep(self, ldr_fbo: moderngl.Framebuffer) -> None:
        """Take the renderer's image as the one to show."""
        self._ensure_display(ldr_fbo.size)
        self.display_fbo.use()  # scissor off: a blit honours the scissor test
        self.display_fbo.scissor = None
        self.ctx.copy_framebuffer(self.display_fbo, ldr_fbo)
        self.has_image = True

    def compose(self, viewport: tuple[int, int, int, int]) -> None:
        """Clear the composite and draw the scene image into ``viewport`` (GL pixels, origin bottom left)."""
        fbo = self.composite_fbo
        fbo.use()
        fbo.scissor = None
        self.ctx.disable(moderngl.BLEND | moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        fbo.clear(*BACKGROUND, 1.0)
        if self.has_image and viewport[2] > 0 and viewport[3] > 0:
            self.ctx.viewport = viewport
            self.display.use(0)
            self.program["uImage"].value = 0
            self.vao.render(moderngl.TRIANGLES, vertices=3)
        self.ctx.viewport = (0, 0, *fbo.size)

    def to_screen(self, size: tuple[int, int]) -> None:
        """Draw the composite into the window's default framebuffer."""
        self.ctx.screen.use()
        self.ctx.viewport = (0, 0, *size)
        self.ctx.disable(moderngl.BLEND | moderngl.DEPTH_TEST)
        self.composite.use(0)
        self.program["uImage"].value = 0
        self.vao.render(moderngl.TRIANGLES, vertices=3)

    # ------------------------------------------------------------ reading
    @staticmethod
    def _read(fbo: moderngl.Framebuffer) -> np.ndarray:
        w, h = fbo.size
        data = fbo.read(components=3, alignment=1)
        return np.frombuffer(data, dtype="u1").reshape(h, w, 3)[::-1].copy()

    def read_composite(self) -> np.ndarray:
        """The whole window (scene + panel), (H, W, 3) uint8, top row first."""
        return self._read(self.composite_fbo)

    def read_display(self) -> np.ndarray | None:
        """The scene image on screen at its internal resolution; None before the first."""
        return self._read(self.display_fbo) if self.has_image else None

    def release(self) -> None:
        for obj in (self.display_fbo, self.display, self.composite_fbo, self.composite, self.vao, self.program):
            if obj is not None:
                obj.release()
