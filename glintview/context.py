"""Every GL context glintview makes is made here: headless EGL, or a glfw window.

The timing code asks ``info(ctx)`` whether the renderer is a software
rasterizer, since GPU timer queries do not measure rasterisation there
(PLATFORM.md).
"""

from dataclasses import dataclass

import moderngl

from glintview.errors import WorkFailed

GL_REQUIRE = 410  # doubles (GLSL 4.00) place far-from-origin cells exactly


@dataclass(frozen=True)
class ContextInfo:
    renderer: str
    version: str
    vendor: str

    @property
    def is_software(self) -> bool:
        name = self.renderer.lower()
        return any(s in name for s in ("llvmpipe", "softpipe", "swrast", "lavapipe"))

    def describe(self) -> str:
        kind = "software" if self.is_software else "hardware"
        return f"{self.renderer} ({self.version}, {kind})"


def headless() -> moderngl.Context:
    """A standalone EGL context (no display needed)."""
    try:
        return moderngl.create_standalone_context(backend="egl", require=GL_REQUIRE)
    except Exception as e:  # moderngl raises plain Exception with the EGL reason
        raise WorkFailed(f"cannot create a headless OpenGL {GL_REQUIRE // 100}.{GL_REQUIRE % 100 // 10} context through EGL: {e}") from e


def info(ctx: moderngl.Context) -> ContextInfo:
    return ContextInfo(
        renderer=ctx.info.get("GL_RENDERER", "?"),
        version=ctx.info.get("GL_VERSION", "?"),
        vendor=ctx.info.get("GL_VENDOR", "?"),
    )


def window(width: int, height: int, title: str = "glintview", visible: bool = True):
    """A glfw window with a core-profile context, and the moderngl context on it.

    Returns ``(window, ctx)``. The caller owns both: ``ctx.release()``, then
    ``glfw.destroy_window(window)`` and ``glfw.terminate()``.
    """
    import glfw

    glfw.ERROR_REPORTING = "ignore"  # failures are reported as WorkFailed below, not as Python warnings
    if not glfw.init():
        raise WorkFailed("cannot initialise glfw: is there a display (DISPLAY, or xvfb-run)?")
    glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, GL_REQUIRE // 100)
    glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, GL_REQUIRE % 100 // 10)
    glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
    glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, True)
    glfw.window_hint(glfw.VISIBLE, visible)
    win = glfw.create_window(width, height, title, None, None)
    if not win:
        glfw.terminate()
        raise WorkFailed(f"cannot open a {width}x{height} OpenGL {GL_REQUIRE // 100}.{GL_REQUIRE % 100 // 10} core window")
    glfw.make_context_current(win)
    ctx = moderngl.create_context(require=GL_REQUIRE)
    return win, ctx
