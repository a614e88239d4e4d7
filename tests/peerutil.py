"""Helpers of the peer tests: a test fragment program that includes a method file and calls its internals."""

import shutil

import numpy as np

from conftest import REPO
from glintview.glsl.library import ShaderLibrary
from glintview.renderer import set_uniforms


def run_probe_program(session, tmp_path, method: str, body: str, uniforms: dict, width: int, decls: str = ""):
    """Draw a 1-row program whose main() is ``body`` (it sees ``int i`` = pixel x and writes ``out_``);
    ``decls``: global declarations (uniform arrays of inputs) before it.

    The program includes the method file from a copy of shaders/ (so the
    repository stays untouched) and has the method's textures bound as the
    renderer binds them. Returns the (width, 4) float results.
    """
    root = tmp_path / "shaders"
    if not root.exists():
        shutil.copytree(REPO / "shaders", root)
    (root / "tools" / "peer_probe.frag").write_text(
        "#version 410 core\n#include \"lib/common.glsl\"\n#include \"lib/material.glsl\"\n"
        "#include \"lib/beckmann.glsl\"\n#include \"lib/glint_api.glsl\"\n#include GLINT_METHOD\n"
        + decls + "out vec4 fragColor;\nvoid main() {\n    int i = int(gl_FragCoord.x);\n    vec4 out_ = vec4(0.0);\n"
        + body + "\n    fragColor = out_;\n}\n")
    ctx = session.ctx
    lib = ShaderLibrary(ctx, root)
    try:
        handle = lib.program("fullscreen.vert", "tools/peer_probe.frag", {"GLINT_METHOD": f'"glints/{method}.glsl"'})
        set_uniforms(handle.program, uniforms)
        session.renderer.bind_method_textures(handle.program, method)
        tex = ctx.texture((width, 1), 4, dtype="f4")
        fbo = ctx.framebuffer([tex])
        vao = ctx.vertex_array(handle.program, [])
        try:
            fbo.use()
            ctx.viewport = (0, 0, width, 1)
            vao.render(vertices=3)
            return np.frombuffer(fbo.read(components=4, dtype="f4"), dtype="f4").reshape(width, 4).copy()
        finally:
            vao.release()
            ctx.detect_framebuffer(0).use()
            fbo.release()
            tex.release()
    finally:
        lib.release()
