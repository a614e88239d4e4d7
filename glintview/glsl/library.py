"""Programs built from the shaders tree, cached, and rebuilt when their files change.

:class:`ShaderLibrary` hands out :class:`ProgramHandle` objects: owners keep
the handle, read ``handle.program`` when they draw, and rebuild their VAOs
when ``handle.generation`` moves. A viewer calls :meth:`ShaderLibrary.poll`
every frame; a broken edit leaves the last good program serving and puts the
compiler's complaint, in ``shaders/lib/x.glsl:12`` form, in ``handle.error``.

Why the raw GL calls: moderngl 5.13 leaks the GL program and shader objects
of every compile or link that fails (``ctx.program`` raises without deleting
them). A hot-reload loop fails often, so each build is first compiled and
linked here through the GL entry points of the current context (ctypes, the
same dispatch moderngl uses), whose objects are always deleted; only a
source that links is handed to moderngl. The front end thus runs twice per
successful build; where no such GL library loads, moderngl builds alone (and
leaks on failure, as it does).
"""

from __future__ import annotations

import ctypes
import os
import time
from pathlib import Path
from typing import Mapping

import moderngl

from glintview import rawgl
from glintview.errors import BadInput
from glintview.glsl.errors import ShaderError, locations_in, rewrite_log
from glintview.glsl.preprocess import Source, display, preprocess

STAGES = ("vertex", "fragment")
_GL_ENUM = {"vertex": 0x8B31, "fragment": 0x8B30}  # GL_VERTEX_SHADER, GL_FRAGMENT_SHADER
_COMPILE_STATUS, _LINK_STATUS, _INFO_LOG_LENGTH = 0x8B81, 0x8B82, 0x8B84

Stamp = tuple[int, int, int] | None  # (mtime_ns, size, inode), None while the file is missing


class ProgramHandle:
    """One cached program: the last good ``moderngl.Program`` and its reload state.

    ``program`` always holds the last program that built; ``error`` the
    latest reload failure (None when healthy); ``generation`` counts
    successful rebuilds, so owners know when to rebuild VAOs; ``files`` the
    dependency paths of both stages (what :meth:`ShaderLibrary.poll` stats).
    """

    def __init__(self, vertex: str, fragment: str, defines: Mapping[str, object], program: moderngl.Program, files: frozenset[Path], stamps: dict[Path, Stamp]):
        self.vertex = vertex
        self.fragment = fragment
        self.defines = dict(defines)
        self.program = program
        self.error: str | None = None
        self.generation = 0
        self.files = files
        self._stamps = stamps

    def __repr__(self) -> str:
        state = "ok" if self.error is None else "error"
        return f"<ProgramHandle {self.vertex} + {self.fragment} gen={self.generation} {state}>"


class ShaderLibrary:
    """Builds programs from files under ``root``, caches them, and hot-reloads them."""

    def __init__(self, ctx: moderngl.Context, root: Path):
        self.ctx = ctx
        self.root = Path(root)
        self._handles: dict[tuple, ProgramHandle] = {}
        self._gl = _RawGL.load()
        self._last_poll: float | None = None

    @property
    def handles(self) -> tuple[ProgramHandle, ...]:
        return tuple(self._handles.values())

    def program(self, vertex: str, fragment: str, defines: Mapping[str, object] = {}) -> ProgramHandle:
        """The handle for this pair of files and defines, built on first request.

        Raises :class:`ShaderError` (the rewritten log, naming stage and
        file:line) if the first build fails, :class:`BadInput` for a missing
        file or a bad define; a failed first build is not cached.
        """
        key = (vertex, fragment, frozenset(defines.items()))
        handle = self._handles.get(key)
        if handle is None:
            sources = self._prepare(vertex, fragment, defines)
            files = _files(sources)
            stamps = {p: _stamp(p) for p in files}
            program = self._build(sources)
            handle = self._handles[key] = ProgramHandle(vertex, fragment, defines, program, files, stamps)
        return handle

    def poll(self, min_interval: float = 0.1) -> list[ProgramHandle]:
        """Rebuild the handles whose files changed; return those rebuilt (ok or not).

        Cheap enough for every frame: within ``min_interval`` seconds of the
        last poll it returns at once, otherwise it stats each dependency. A
        file that is missing (an editor saving by rename) counts as unchanged
        until it reappears, unless another file changed, in which case the
        rebuild reports it. Never raises for a shader problem.
        """
        now = time.monotonic()
        if self._last_poll is not None and now - self._last_poll < min_interval:
            return []
        self._last_poll = now
        rebuilt = []
        for handle in self._handles.values():
            current = {p: _stamp(p) for p in handle.files}
            if any(s is not None and s != handle._stamps.get(p) for p, s in current.items()):
                self._rebuild(handle, current)
                rebuilt.append(handle)
        return rebuilt

    def check(self, vertex: str, fragment: str, defines: Mapping[str, object] = {}) -> list[str]:
        """Compile and link without caching; the error messages, empty if it builds."""
        try:
            sources = self._prepare(vertex, fragment, defines)
            checked = self._problems(sources)
            if checked is None:
                self._build(sources).release()
                return []
        except (ShaderError, BadInput) as e:
            return [str(e)]
        return checked[0]

    def release(self) -> None:
        """Release every program this library built, and forget the handles."""
        for handle in self._handles.values():
            handle.program.release()
        self._handles.clear()

    # -- building ---------------------------------------------------------

    def _prepare(self, vertex: str, fragment: str, defines: Mapping[str, object]) -> dict[str, Source]:
        sources: dict[str, Source] = {}
        for stage, rel in zip(STAGES, (vertex, fragment)):
            try:
                sources[stage] = preprocess(self.root, rel, defines)
            except ShaderError as e:
                seen = frozenset().union(*(s.files for s in sources.values()))
                raise ShaderError(f"{stage} shader {display(self.root, rel)} failed to preprocess:\n{e.message}", e.locations, e.files | seen) from e
        return sources

    def _build(self, sources: dict[str, Source]) -> moderngl.Program:
        """A moderngl program from preprocessed ``sources``, or ShaderError."""
        checked = self._problems(sources)
        if checked is not None and checked[0]:
            raise ShaderError("\n".join(checked[0]), checked[1], _files(sources))
        try:
            program = self.ctx.program(vertex_shader=sources["vertex"].text, fragment_shader=sources["fragment"].text)
        except moderngl.Error as e:
            raise self._moderngl_failure(str(e), sources) from e
        if self._gl is not None and not self._gl.IsProgram(program.glo):
            self._gl = None  # the raw calls do not reach moderngl's context: stop trusting them
        return program

    def _problems(self, sources: dict[str, Source]) -> tuple[list[str], list[tuple[str, int]]] | None:
        """Compile and link through raw GL, deleting every object made.

        Returns one report per failing stage (or one for the link), empty if
        the program builds, and the file:line locations the reports name;
        None where raw GL is unavailable (then only moderngl can tell).
        """
        gl = self._gl
        if gl is None:
            return None
        shaders: list[int] = []
        program = 0
        try:
            problems, locations = [], []
            for stage, source in sources.items():
                shader, ok, log = gl.compile(_GL_ENUM[stage], source.text)
                if not shader:  # no context reached through this library: let moderngl build
                    self._gl = None
                    return None
                shaders.append(shader)
                if not ok:
                    problems.append(f"{stage} shader {display(self.root, source.lines[0][0])} failed to compile:\n{rewrite_log(log, source, stage)}")
                    locations += locations_in(log, source)
            if problems:
                return problems, locations
            program, ok, log = gl.link(shaders)
            if not ok:
                return [f"{self._names(sources)} failed to link:\n{log.strip()}"], []
            return [], []
        finally:
            gl.delete(program, shaders)

    def _moderngl_failure(self, message: str, sources: dict[str, Source]) -> ShaderError:
        """ShaderError from moderngl's ``GLSL Compiler failed / fragment_shader / ===`` report."""
        for stage, source in sources.items():
            if f"{stage}_shader\n" in message:
                log = message.split(f"{stage}_shader\n", 1)[1]
                return ShaderError(
                    f"{stage} shader {display(self.root, source.lines[0][0])} failed to compile:\n{rewrite_log(log.lstrip('='), source, stage)}",
                    locations_in(log, source),
                    _files(sources),
                )
        return ShaderError(f"{self._names(sources)} failed to build:\n{message.strip()}", [], _files(sources))

    def _names(self, sources: dict[str, Source]) -> str:
        return "program " + " + ".join(display(self.root, s.lines[0][0]) for s in sources.values())

    def _rebuild(self, handle: ProgramHandle, before: dict[Path, Stamp]) -> None:
        """Re-preprocess and rebuild ``handle``; swap on success, set ``.error`` on failure."""
        try:
            sources = self._prepare(handle.vertex, handle.fragment, handle.defines)
            files = _files(sources)
            stamps = {p: before.get(p) or _stamp(p) for p in files}  # stamps from before the read
            program = self._build(sources)
        except (ShaderError, BadInput) as e:
            handle.error = str(e)
            handle.files = handle.files | getattr(e, "files", frozenset())
            handle._stamps = {p: before[p] if p in before else _stamp(p) for p in handle.files}
            return
        handle.program.release()
        handle.program = program
        handle.files = files
        handle._stamps = stamps
        handle.error = None
        handle.generation += 1


def _files(sources: dict[str, Source]) -> frozenset[Path]:
    return frozenset().union(*(s.files for s in sources.values()))


def _stamp(path: Path) -> Stamp:
    try:
        st = os.stat(path)
    except OSError:
        return None
    return (st.st_mtime_ns, st.st_size, st.st_ino)


class _RawGL:
    """The few GL entry points needed to compile and link a program and delete it again."""

    def __init__(self, lib: ctypes.CDLL):
        u, i, s = ctypes.c_uint, ctypes.c_int, ctypes.c_char_p

        def fn(name, restype, *argtypes):
            return rawgl.function(lib, name, restype, *argtypes)

        self.CreateShader = fn("glCreateShader", u, u)
        self.ShaderSource = fn("glShaderSource", None, u, i, ctypes.POINTER(s), ctypes.POINTER(i))
        self.CompileShader = fn("glCompileShader", None, u)
        self.GetShaderiv = fn("glGetShaderiv", None, u, u, ctypes.POINTER(i))
        self.GetShaderInfoLog = fn("glGetShaderInfoLog", None, u, i, ctypes.POINTER(i), s)
        self.DeleteShader = fn("glDeleteShader", None, u)
        self.CreateProgram = fn("glCreateProgram", u)
        self.AttachShader = fn("glAttachShader", None, u, u)
        self.LinkProgram = fn("glLinkProgram", None, u)
        self.GetProgramiv = fn("glGetProgramiv", None, u, u, ctypes.POINTER(i))
        self.GetProgramInfoLog = fn("glGetProgramInfoLog", None, u, i, ctypes.POINTER(i), s)
        self.DeleteProgram = fn("glDeleteProgram", None, u)
        self.IsProgram = fn("glIsProgram", ctypes.c_ubyte, u)

    @classmethod
    def load(cls) -> _RawGL | None:
        """The GL library's entry points (glvnd's libOpenGL dispatches to the current
        context, EGL or GLX alike), or None where none loads."""
        lib = rawgl.library()
        if lib is None:
            return None
        try:
            return cls(lib)
        except AttributeError:
            return None

    def compile(self, kind: int, text: str) -> tuple[int, bool, str]:
        """``(shader, compiled, log)``; the caller deletes ``shader``."""
        shader = self.CreateShader(kind)
        if not shader:
            return 0, False, ""
        data = text.strip().encode("utf-8")  # as moderngl passes it, so line numbers agree
        self.ShaderSource(shader, 1, (ctypes.c_char_p * 1)(data), (ctypes.c_int * 1)(len(data)))
        self.CompileShader(shader)
        return shader, self._status(self.GetShaderiv, shader, _COMPILE_STATUS), self._log(self.GetShaderiv, self.GetShaderInfoLog, shader)

    def link(self, shaders: list[int]) -> tuple[int, bool, str]:
        """``(program, linked, log)``; the caller deletes ``program``."""
        program = self.CreateProgram()
        for shader in shaders:
            self.AttachShader(program, shader)
        self.LinkProgram(program)
        return program, self._status(self.GetProgramiv, program, _LINK_STATUS), self._log(self.GetProgramiv, self.GetProgramInfoLog, program)

    def delete(self, program: int, shaders: list[int]) -> None:
        if program:
            self.DeleteProgram(program)  # detaches its shaders, so deleting them frees them
        for shader in shaders:
            if shader:
                self.DeleteShader(shader)

    @staticmethod
    def _status(get, name: int, what: int) -> bool:
        value = ctypes.c_int(0)
        get(name, what, ctypes.byref(value))
        return bool(value.value)

    @staticmethod
    def _log(get, info, name: int) -> str:
        length = ctypes.c_int(0)
        get(name, _INFO_LOG_LENGTH, ctypes.byref(length))
        if length.value <= 1:
            return ""
        buffer = ctypes.create_string_buffer(length.value)
        info(name, length.value, None, buffer)
        return buffer.value.decode("utf-8", "replace")
