"""Every GL context glintview makes is made here: headless EGL, or a glfw window.

The timing code asks ``info(ctx)`` whether the renderer is a software
rasterizer, since GPU timer queries do not measure rasterisation there
(docs/platform.md).
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import os
from dataclasses import dataclass

import moderngl

from glintview import egl
from glintview.errors import BadInput, WorkFailed

DEVICE_ENV = "GLCONTEXT_DEVICE_INDEX"  # glcontext's own: the EGL device of a headless context
LIBGL_ENV = "GLCONTEXT_LINUX_LIBGL"  # glcontext's own: the library moderngl's GL functions come from
LIBEGL_ENV = "GLCONTEXT_LINUX_LIBEGL"
# renderer strings of software rasterizers (zink over lavapipe names llvmpipe in its string)
SOFTWARE_RENDERERS = ("llvmpipe", "softpipe", "swrast", "lavapipe", "software rasterizer", "basic render driver")

GL_REQUIRE = 410  # doubles (GLSL 4.00) place far-from-origin cells exactly


@dataclass(frozen=True)
class ContextInfo:
    renderer: str
    version: str
    vendor: str

    @property
    def is_software(self) -> bool:
        name = self.renderer.lower()
        return any(s in name for s in SOFTWARE_RENDERERS)

    def describe(self) -> str:
        kind = "software" if self.is_software else "hardware"
        return f"{self.renderer} ({self.version}, {kind})"


def _first_loadable(names, load) -> str | None:
    for name in dict.fromkeys(names):
        if not name:
            continue
        try:
            load(name)
            return name
        except OSError:
            continue
    return None


def gl_library(find=ctypes.util.find_library, load=ctypes.CDLL) -> str | None:
    """The GL library moderngl takes its functions from under EGL.

    glcontext's default is ``find_library('GL')``: libGL.so.1, which comes
    with GLX (Debian's libgl1) and which a headless image may lack. glvnd's
    libOpenGL.so.0 (libopengl0) serves an EGL context as well. The first
    that loads wins; None if neither does.
    """
    return _first_loadable((find("GL"), "libOpenGL.so.0", find("OpenGL")), load)


def egl_library(find=ctypes.util.find_library, load=ctypes.CDLL) -> str | None:
    """libEGL: glcontext's default when ``find_library`` finds none is ``libEGL.so``, a development
    symlink; libraries unpacked on LD_LIBRARY_PATH (tools/gpu_bench.sh) are seen only by dlopen."""
    return _first_loadable((find("EGL"), "libEGL.so.1"), load)


def device_request(device: int | None = None) -> tuple[int | None, str]:
    """The EGL device asked for: ``device`` (the bench's --device), else GLCONTEXT_DEVICE_INDEX; and how it was named."""
    if device is not None:
        return device, f"--device {device}"
    text = os.environ.get(DEVICE_ENV, "").strip()
    if not text:
        return None, ""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise BadInput(f"{DEVICE_ENV}={text}: expected an EGL device index, 0 or more")
    return value, f"{DEVICE_ENV}={value}"


@contextlib.contextmanager
def _env(name: str, value: str | None):
    """``name`` set to ``value`` for the block (glcontext reads its settings from the environment first)."""
    if value is None:
        yield
        return
    old = os.environ.get(name)
    os.environ[name] = value
    try:
        yield
    finally:
        if old is None:
            os.environ.pop(name, None)
        else:
            os.environ[name] = old


def headless(device: int | None = None) -> moderngl.Context:
    """A standalone EGL context (no display needed), on EGL device ``device`` (None: GLCONTEXT_DEVICE_INDEX, else 0)."""
    index, named = device_request(device)
    if index is not None:
        found = egl.devices()
        if found is not None and index >= len(found):
            listed = "; ".join(d.describe() for d in found) or "none"
            raise BadInput(f"{named}: no such EGL device; expected 0 to {len(found) - 1} ({listed})"
                           if found else f"{named}: EGL lists no devices")
    settings = {}
    libgl = os.environ.get(LIBGL_ENV) or gl_library()
    libegl = os.environ.get(LIBEGL_ENV) or egl_library()
    if libgl:
        settings["libgl"] = libgl
    if libegl:
        settings["libegl"] = libegl
    try:
        with _env(DEVICE_ENV, None if device is None else str(device)):
            return moderngl.create_standalone_context(backend="egl", require=GL_REQUIRE, **settings)
    except Exception as e:  # moderngl raises plain Exception with the EGL reason
        if "requested device index" in str(e):
            raise BadInput(f"{named}: {e}") from None
        missing = [what for what, lib in (("GL: libopengl0 or libgl1", libgl), ("EGL: libegl1", libegl)) if not lib]
        hint = f" (no library found for {' and '.join(missing)})" if missing else ""
        raise WorkFailed(f"cannot create a headless OpenGL {GL_REQUIRE // 100}.{GL_REQUIRE % 100 // 10} context "
                         f"through EGL: {e}{hint}") from e


def gpu_hints() -> list[str]:
    """Signs that this machine has a GPU (so a software renderer means its driver was not found)."""
    out = [f"{p} exists" for p in ("/dev/nvidia0", "/dev/dri/renderD128") if os.path.exists(p)]
    if os.environ.get("__EGL_VENDOR_LIBRARY_FILENAMES"):
        out.append("__EGL_VENDOR_LIBRARY_FILENAMES is set")
    return out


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
