"""The program cache and hot reload, compiled live on the session context (Mesa here).

Every shader tree is written into tmp_path; edits set explicit nanosecond
mtimes with os.utime, so a change is always visible to poll() however fast
the test runs.
"""

import ctypes
import gc
import itertools
import os
from pathlib import Path

import moderngl
import numpy as np
import pytest

from glintview.errors import BadInput
from glintview.glsl import ProgramHandle, ShaderError, ShaderLibrary

VERT = """#version 410
void main() {
    vec2 v = vec2((gl_VertexID << 1) & 2, gl_VertexID & 2);
    gl_Position = vec4(v * 2.0 - 1.0, 0.0, 1.0);
}
"""
FRAG = """#version 410
#include "lib/colour.glsl"
out vec4 fragColour;
void main() {
    fragColour = colour();
}
"""
RED = "vec4 colour() { return vec4(1.0, 0.0, 0.0, 1.0); }\n"
GREEN = "vec4 colour() { return vec4(0.0, 1.0, 0.0, 1.0); }\n"
BROKEN = "// colour\nvec4 colour() {\n    return vec4(1.0, 0.0, 0.0, 1.0) * undeclared;\n}\n"


class Editor:
    """Edits files under a shaders root, giving each write a fresh explicit mtime."""

    def __init__(self, root: Path):
        self.root = root
        self._ns = itertools.count(1_000_000_000_000_000_000, 1_000_000_000)

    def _stamp(self, path: Path) -> None:
        t = next(self._ns)
        os.utime(path, ns=(t, t))

    def write(self, rel: str, text: str) -> None:
        path = self.root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
        self._stamp(path)

    def replace(self, rel: str, text: str) -> None:
        """Save as editors do: write a temporary sibling, then rename it over the file."""
        path = self.root / rel
        tmp = path.with_name(path.name + ".swp")
        tmp.write_text(text)
        self._stamp(tmp)
        os.replace(tmp, path)


@pytest.fixture
def edit(tmp_path) -> Editor:
    editor = Editor(tmp_path / "shaders")
    editor.write("plain.vert", VERT)
    editor.write("colour.frag", FRAG)
    editor.write("lib/colour.glsl", RED)
    return editor


@pytest.fixture
def library(ctx, edit):
    lib = ShaderLibrary(ctx, edit.root)
    yield lib
    lib.release()


def pixel(ctx, program: moderngl.Program) -> tuple[int, ...]:
    """RGBA that ``program`` draws on a 4x4 target (a full-screen triangle, no attributes)."""
    previous = ctx.fbo
    rb = ctx.renderbuffer((4, 4))
    fbo = ctx.framebuffer(color_attachments=[rb])
    vao = ctx.vertex_array(program, [])
    try:
        fbo.use()
        fbo.clear(0.0, 0.0, 0.0, 0.0)
        vao.render(moderngl.TRIANGLES, vertices=3)
        return tuple(int(v) for v in np.frombuffer(fbo.read(components=4), np.uint8)[:4])
    finally:
        (previous or ctx.detect_framebuffer(0)).use()  # moderngl rebinds the last used framebuffer: a released one is a GL error
        vao.release()
        fbo.release()
        rb.release()


class LiveGL:
    """Counts the program and shader objects alive in the current context (glIsProgram/glIsShader)."""

    def __init__(self):
        for name in ("libOpenGL.so.0", "libGL.so.1"):
            try:
                lib = ctypes.CDLL(name)
                break
            except OSError:
                continue
        else:
            pytest.skip("no libOpenGL/libGL to count GL objects with")
        self.is_program, self.is_shader = lib.glIsProgram, lib.glIsShader
        self.create, self.delete = lib.glCreateProgram, lib.glDeleteProgram
        for f in (self.is_program, self.is_shader, self.delete):
            f.argtypes = [ctypes.c_uint]
        self.is_program.restype = self.is_shader.restype = ctypes.c_ubyte
        self.create.restype = ctypes.c_uint

    def count(self) -> tuple[int, int]:
        probe = self.create()  # names only grow on Mesa; scan past the newest one
        self.delete(probe)
        top = probe + 256
        return (
            sum(1 for n in range(1, top) if self.is_program(n)),
            sum(1 for n in range(1, top) if self.is_shader(n)),
        )


def live_moderngl_objects() -> int:
    gc.collect()
    kinds = (moderngl.Program, moderngl.VertexArray, moderngl.Framebuffer, moderngl.Renderbuffer)
    return sum(1 for o in gc.get_objects() if isinstance(o, kinds) and not isinstance(o.mglo, moderngl.InvalidObject))


# -- building and caching -----------------------------------------------------

def test_program_builds_and_is_cached(ctx, library):
    handle = library.program("plain.vert", "colour.frag")
    assert isinstance(handle, ProgramHandle)
    assert handle.error is None and handle.generation == 0
    assert pixel(ctx, handle.program) == (255, 0, 0, 255)
    assert library.program("plain.vert", "colour.frag") is handle
    assert library.program("plain.vert", "colour.frag", {"UNUSED": 1}) is not handle
    root = library.root.resolve()
    assert handle.files == {root / "plain.vert", root / "colour.frag", root / "lib/colour.glsl"}


def test_defines_reach_the_compiler(ctx, library, edit):
    edit.write("level.frag", "#version 410\nout vec4 c;\nvoid main() {\n#if BLUE\n    c = vec4(0.0, 0.0, LEVEL, 1.0);\n#else\n    c = vec4(LEVEL, 0.0, 0.0, 1.0);\n#endif\n}\n")
    assert pixel(ctx, library.program("plain.vert", "level.frag", {"LEVEL": 1.0, "BLUE": True}).program) == (0, 0, 255, 255)
    assert pixel(ctx, library.program("plain.vert", "level.frag", {"LEVEL": 1, "BLUE": False}).program) == (255, 0, 0, 255)


def test_error_in_included_file_names_stage_and_file_line(ctx, library, edit):
    edit.write("lib/colour.glsl", BROKEN)
    gl = LiveGL()
    before = gl.count()
    with pytest.raises(ShaderError) as info:
        library.program("plain.vert", "colour.frag")
    message = str(info.value)
    assert message.startswith("fragment shader shaders/colour.frag failed to compile:\n")
    assert "shaders/lib/colour.glsl:3: error: `undeclared' undeclared (fragment shader)" in message
    assert ("lib/colour.glsl", 3) in info.value.locations
    assert library.handles == ()  # a failed first build is not cached
    assert gl.count() == before  # and leaves no GL object behind


def test_error_in_main_file_below_an_include(library, edit):
    edit.write("colour.frag", FRAG.replace("fragColour = colour();", "fragColour = colour() + nothing;"))
    with pytest.raises(ShaderError, match=r"shaders/colour\.frag:5: error: `nothing' undeclared"):
        library.program("plain.vert", "colour.frag")


def test_moderngl_reports_are_mapped_where_raw_gl_is_unavailable(library, edit, monkeypatch):
    monkeypatch.setattr(library, "_gl", None)  # as where no libOpenGL/libGL loads
    edit.write("lib/colour.glsl", BROKEN)
    with pytest.raises(ShaderError) as info:
        library.program("plain.vert", "colour.frag")
    assert str(info.value).startswith("fragment shader shaders/colour.frag failed to compile:\nshaders/lib/colour.glsl:3: error:")
    assert info.value.locations == [("lib/colour.glsl", 3)]


def test_link_error_is_a_shader_error(library, edit):
    edit.write("out.vert", "#version 410\nout float shade;\nvoid main() { shade = 1.0; gl_Position = vec4(0.0); }\n")
    edit.write("in.frag", "#version 410\nin vec3 shade;\nout vec4 c;\nvoid main() { c = vec4(shade, 1.0); }\n")
    with pytest.raises(ShaderError, match=r"program shaders/out\.vert \+ shaders/in\.frag failed to link"):
        library.program("out.vert", "in.frag")


def test_missing_files_and_bad_defines_are_bad_input(library):
    with pytest.raises(BadInput, match=r"shaders/nope\.frag"):
        library.program("plain.vert", "nope.frag")
    with pytest.raises(BadInput, match="define"):
        library.program("plain.vert", "colour.frag", {"GL_NOPE": 1})


def test_check_compiles_without_caching_or_leaking(library, edit):
    gl = LiveGL()
    before = gl.count()
    assert library.check("plain.vert", "colour.frag") == []
    edit.write("lib/colour.glsl", BROKEN)
    problems = library.check("plain.vert", "colour.frag")
    assert len(problems) == 1 and "shaders/lib/colour.glsl:3: error:" in problems[0]
    missing = library.check("plain.vert", "missing.frag")
    assert len(missing) == 1 and "shaders/missing.frag" in missing[0]
    assert library.handles == ()
    assert gl.count() == before


# -- hot reload ---------------------------------------------------------------

def test_unchanged_files_rebuild_nothing(library):
    handle = library.program("plain.vert", "colour.frag")
    assert library.poll(0) == []
    assert library.poll(0) == []
    assert handle.generation == 0


def test_changed_include_gives_a_new_program(ctx, library, edit):
    handle = library.program("plain.vert", "colour.frag")
    old = handle.program
    edit.write("lib/colour.glsl", GREEN)
    assert library.poll(0) == [handle]
    assert handle.generation == 1 and handle.error is None
    assert handle.program is not old
    assert isinstance(old.mglo, moderngl.InvalidObject)  # the old program was released
    assert pixel(ctx, handle.program) == (0, 255, 0, 255)


def test_broken_edit_keeps_last_good_program_and_a_fix_recovers(ctx, library, edit):
    handle = library.program("plain.vert", "colour.frag")
    good = handle.program
    edit.write("lib/colour.glsl", BROKEN)
    assert library.poll(0) == [handle]
    assert handle.program is good and handle.generation == 0
    assert "shaders/lib/colour.glsl:3: error:" in handle.error
    assert pixel(ctx, handle.program) == (255, 0, 0, 255)  # still serving
    assert library.poll(0) == []  # the broken file is not rebuilt again until it changes
    edit.write("lib/colour.glsl", GREEN)
    assert library.poll(0) == [handle]
    assert handle.error is None and handle.generation == 1
    assert pixel(ctx, handle.program) == (0, 255, 0, 255)


def test_new_includes_are_followed(ctx, library, edit):
    handle = library.program("plain.vert", "colour.frag")
    edit.write("lib/extra.glsl", "vec4 extra() { return vec4(0.0, 0.0, 1.0, 0.0); }\n")
    edit.write("colour.frag", FRAG.replace('"lib/colour.glsl"', '"lib/colour.glsl"\n#include "lib/extra.glsl"').replace("colour();", "colour() + extra();"))
    assert library.poll(0) == [handle]
    assert pixel(ctx, handle.program) == (255, 0, 255, 255)
    assert (edit.root / "lib/extra.glsl").resolve() in handle.files
    edit.write("lib/extra.glsl", "vec4 extra() { return vec4(0.0, 1.0, 0.0, 0.0); }\n")
    assert library.poll(0) == [handle]
    assert handle.generation == 2
    assert pixel(ctx, handle.program) == (255, 255, 0, 255)


def test_a_missing_include_is_watched_until_it_appears(ctx, library, edit):
    handle = library.program("plain.vert", "colour.frag")
    edit.write("colour.frag", FRAG.replace('"lib/colour.glsl"', '"lib/colour.glsl"\n#include "lib/later.glsl"'))
    assert library.poll(0) == [handle]
    assert handle.error.endswith('shaders/colour.frag:3: cannot include "lib/later.glsl": ' + f"{(edit.root / 'lib/later.glsl').resolve()} is not a file")
    edit.write("lib/later.glsl", "// now here\n")
    assert library.poll(0) == [handle]
    assert handle.error is None and handle.generation == 1


def test_save_by_rename_is_noticed(ctx, library, edit):
    handle = library.program("plain.vert", "colour.frag")
    edit.replace("lib/colour.glsl", GREEN)
    assert library.poll(0) == [handle]
    assert pixel(ctx, handle.program) == (0, 255, 0, 255)
    assert not (edit.root / "lib/colour.glsl.swp").exists()


def test_briefly_missing_file_does_not_crash(ctx, library, edit):
    handle = library.program("plain.vert", "colour.frag")
    colour = edit.root / "lib/colour.glsl"
    colour.unlink()  # the moment between an editor's delete and its rename
    assert library.poll(0) == []
    assert handle.error is None and pixel(ctx, handle.program) == (255, 0, 0, 255)
    edit.write("lib/colour.glsl", GREEN)
    assert library.poll(0) == [handle]
    assert handle.error is None and pixel(ctx, handle.program) == (0, 255, 0, 255)


def test_missing_file_while_another_changes_is_an_error_not_a_crash(ctx, library, edit):
    handle = library.program("plain.vert", "colour.frag")
    (edit.root / "lib/colour.glsl").unlink()
    edit.write("colour.frag", FRAG + "// touched\n")
    assert library.poll(0) == [handle]
    assert 'shaders/colour.frag:2: cannot include "lib/colour.glsl"' in handle.error
    assert pixel(ctx, handle.program) == (255, 0, 0, 255)
    edit.write("lib/colour.glsl", GREEN)
    assert library.poll(0) == [handle]
    assert handle.error is None and pixel(ctx, handle.program) == (0, 255, 0, 255)


def test_missing_main_file_on_reload(ctx, library, edit):
    handle = library.program("plain.vert", "colour.frag")
    (edit.root / "colour.frag").unlink()
    edit.write("lib/colour.glsl", GREEN)
    assert library.poll(0) == [handle]
    assert "shaders/colour.frag" in handle.error
    assert pixel(ctx, handle.program) == (255, 0, 0, 255)
    edit.write("colour.frag", FRAG)
    assert library.poll(0) == [handle]
    assert handle.error is None and pixel(ctx, handle.program) == (0, 255, 0, 255)


def test_poll_is_rate_limited(library, edit):
    handle = library.program("plain.vert", "colour.frag")
    assert library.poll(60) == []  # the first poll stats
    edit.write("lib/colour.glsl", GREEN)
    assert library.poll(60) == []  # within a minute of the last: returns at once
    assert library.poll(0) == [handle]


def test_shared_include_rebuilds_every_handle(library, edit):
    a = library.program("plain.vert", "colour.frag")
    b = library.program("plain.vert", "colour.frag", {"OTHER": None})
    edit.write("lib/colour.glsl", GREEN)
    assert set(library.poll(0)) == {a, b}
    assert a.generation == b.generation == 1


def test_200_reload_cycles_leak_no_gl_objects(ctx, library, edit):
    handle = library.program("plain.vert", "colour.frag")
    gl = LiveGL()
    before, before_py = gl.count(), live_moderngl_objects()
    for i in range(200):
        broken = i % 4 == 3
        edit.write("lib/colour.glsl", BROKEN if broken else f"vec4 colour() {{ return vec4({i / 200:.4f}, 1.0, 0.0, 1.0); }}\n")
        assert library.poll(0) == [handle]
        assert (handle.error is not None) == broken
    assert handle.generation == 150
    assert gl.count() == before
    assert live_moderngl_objects() == before_py
    assert pixel(ctx, handle.program) == (252, 255, 0, 255)  # i = 198, the last good edit: 0.99 of full red


def test_release_releases_every_program(ctx, edit):
    gl = LiveGL()
    before = gl.count()
    library = ShaderLibrary(ctx, edit.root)
    handles = [library.program("plain.vert", "colour.frag", {"N": n}) for n in range(3)]
    assert gl.count() != before
    library.release()
    assert gl.count() == before
    assert all(isinstance(h.program.mglo, moderngl.InvalidObject) for h in handles)
    assert library.poll(0) == []
