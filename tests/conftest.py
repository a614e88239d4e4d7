"""Shared fixtures: one headless GL context for the whole session (as moderngl's own
suite does: hundreds of contexts in one process leak and crash), with the GL error
checked before and after every test that uses it."""

import shutil
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
# Tests that run a viewer under Xvfb through xvfb-run: marked, and skipped with the reason where it is missing
# (.ci/run installs it: Debian packages xvfb and xauth).
UNDER_XVFB = [
    pytest.mark.window,
    pytest.mark.skipif(shutil.which("xvfb-run") is None, reason="xvfb-run is not installed: no display for the viewer"),
]
FAILURES = REPO / "tests" / "failures"  # images written by tests that fail, for a look


def save_failure_image(name: str, x) -> str:
    """Write a measurement image (X = D~ / D_g) as a PNG under tests/failures/ and return its path.

    Grey levels show X / (1 + X) (0 black, 1 mid-grey), so a smeared, biased
    or patterned image can be seen at a glance when a statistical test fails.
    """
    import numpy as np
    from PIL import Image

    FAILURES.mkdir(exist_ok=True)
    x = np.nan_to_num(np.asarray(x, dtype=np.float64), nan=0.0, posinf=1e30)
    img = (255 * x / (1.0 + x)).clip(0, 255).astype(np.uint8)
    path = FAILURES / f"{name}.png"
    Image.fromarray(img[::-1] if img.ndim == 2 else img).save(path)
    return str(path)


class Lent:
    """The shared session, lent to a command for one ``with`` block (it stays open afterwards):
    stands in for the command's own ``open_session()`` in in-process CLI tests."""

    def __init__(self, session):
        self.session = session

    def __enter__(self):
        return self.session

    def __exit__(self, *exc):
        return False


@pytest.fixture(scope="session")
def gl_session():
    from glintview import context

    ctx = context.headless()
    yield ctx
    ctx.release()


@pytest.fixture
def ctx(gl_session):
    """The session context, GL error checked before and after, state reset after.

    The standalone context stays current for the whole process (no ``with
    ctx:``: leaving a nested ``with`` makes no context current at all, and
    every later GL call fails); window tests run in processes of their own.
    """
    assert gl_session.error == "GL_NO_ERROR", "a previous test left a GL error"
    yield gl_session
    assert gl_session.error == "GL_NO_ERROR"
    gl_session.disable(gl_session.DEPTH_TEST | gl_session.BLEND | gl_session.CULL_FACE)
    gl_session.gc_mode = None


def pytest_collection_modifyitems(items):
    for item in items:
        if "ctx" in getattr(item, "fixturenames", ()) or "gl_session" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.gl)


@pytest.fixture(scope="session")
def session(gl_session):
    """A glintview Session (library, catalog, renderer) on the shared context."""
    from glintview.session import Session

    s = Session(ctx=gl_session)
    yield s
    s.close()


def render_fullscreen(ctx, library, fragment: str, uniforms: dict, size=(256, 256), defines=None):
    """Draw ``fragment`` (a program of shaders/) over a float target; return its (H, W, 4) pixels."""
    import numpy as np

    from glintview.renderer import set_uniforms

    handle = library.program("fullscreen.vert", fragment, defines or {})
    set_uniforms(handle.program, uniforms)
    tex = ctx.texture(size, 4, dtype="f4")
    fbo = ctx.framebuffer([tex])
    vao = ctx.vertex_array(handle.program, [])
    try:
        fbo.use()
        ctx.viewport = (0, 0, *size)
        vao.render(vertices=3)
        data = np.frombuffer(fbo.read(components=4, dtype="f4"), dtype="f4").reshape(size[1], size[0], 4).copy()
    finally:
        vao.release()
        ctx.detect_framebuffer(0).use()  # never leave a released framebuffer bound
        fbo.release()
        tex.release()
    return data


@pytest.fixture(autouse=True)
def _gl_error_check(request):
    """Tests that render through the shared ``session`` get the same GL error check as ``ctx`` users."""
    if "session" not in request.fixturenames or "ctx" in request.fixturenames:
        yield
        return
    gl = request.getfixturevalue("gl_session")
    assert gl.error == "GL_NO_ERROR", "a previous test left a GL error"
    yield
    assert gl.error == "GL_NO_ERROR"


@pytest.fixture
def env_cache(tmp_path, monkeypatch):
    """The environment's caches for one test: a cache folder of its own, and no in-process copies."""
    from glintview.environment import cache

    monkeypatch.setenv("GLINTVIEW_CACHE_DIR", str(tmp_path / "cache"))
    cache.forget_memory()
    yield
    cache.forget_memory()
