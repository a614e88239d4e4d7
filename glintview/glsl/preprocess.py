"""Flatten a GLSL file and its ``#include``s into one source, with a line table.

GLSL has no ``#include``, and moderngl's ``ctx.includes`` substitutes a single
level without line information. Mesa also ignores the source-string number of
``#line N S`` (docs/platform.md), so instead of emitting ``#line`` directives the
flattened :class:`Source` carries a table from each output line back to the
file and line it came from; :mod:`glintview.glsl.errors` uses it to turn
compiler logs into ``shaders/lib/x.glsl:12: error: ...``.

Rules:

* the main file starts (after comments and blank lines) with ``#version``;
* ``#include "lib/x.glsl"`` is resolved against the shaders root, not against
  the including file, and may nest;
* each file is included at most once per program (a second ``#include`` of
  it expands to nothing), and a cycle is an error naming the chain;
* defines are injected right after ``#version`` as ``#define NAME VALUE``;
* a define whose value is a quoted path is an *include macro*: ``#include
  NAME`` includes that file (the shading pass includes the selected glint
  method this way), and it is not emitted, since GLSL has no string tokens.

Every other line is copied unchanged, one output line per input line, so
compiler column numbers stay valid too.
"""

from __future__ import annotations

import math
import numbers
import posixpath
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

from glintview.errors import BadInput
from glintview.glsl.errors import ShaderError

_INCLUDE = re.compile(r"^\s*#\s*include\b(.*)$")
_INCLUDE_ARG = re.compile(r'^\s*"([^"]+)"\s*$')
_VERSION = re.compile(r"^\s*#\s*version\b")
_PRAGMA_ONCE = re.compile(r"^\s*#\s*pragma\s+once\s*$")
_IDENTIFIER = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


@dataclass(frozen=True)
class Source:
    """A flattened shader: its text and where each of its lines came from.

    ``lines[i]`` is ``(path relative to the shaders root, 1-based line)`` for
    output line ``i + 1``; injected ``#define`` lines map to the main file's
    ``#version`` line. ``files`` holds the resolved paths of every file read,
    so that a hot reloader knows what to watch.
    """

    text: str
    lines: tuple[tuple[str, int], ...]
    files: frozenset[Path]
    root: Path = field(default=Path("shaders"), compare=False)

    def locate(self, line: int) -> tuple[str, int]:
        """``(relpath, line)`` of 1-based output ``line``, clamped into range."""
        return self.lines[min(max(line, 1), len(self.lines)) - 1]

    def where(self, line: int) -> str:
        """``shaders/lib/x.glsl:12`` for 1-based output ``line``."""
        rel, n = self.locate(line)
        return f"{display(self.root, rel)}:{n}"


def display(root: Path, rel: str) -> str:
    """How messages name a shader file: ``shaders/lib/x.glsl`` (root's name, then rel)."""
    return f"{root.name}/{rel}" if root.name else rel


def preprocess(root: Path, relpath: str, defines: Mapping[str, object] = {}) -> Source:
    """Flatten ``root/relpath`` and its includes, with ``defines`` after ``#version``.

    Raises :class:`BadInput` if the main file does not exist or a define is
    unusable, and :class:`ShaderError` for a bad include or a missing
    ``#version``.
    """
    root = Path(root)
    macros = {name: value[1:-1] for name, value in defines.items() if _is_include_macro(value)}
    define_lines = [_define_line(name, value) for name, value in defines.items() if name not in macros]
    main_rel = _normalise(relpath)
    if main_rel is None:
        raise BadInput(f"shader path {relpath!r} must be relative to the shaders root {root} and stay inside it")
    main = root / main_rel
    if not main.is_file():
        raise BadInput(f"no shader {display(root, main_rel)}: {main} is not a file")
    return _Flattener(root, define_lines, macros).run(main_rel)


def _is_include_macro(value: object) -> bool:
    return isinstance(value, str) and len(value) >= 2 and value[0] == value[-1] == '"'



def _normalise(name: str) -> str | None:
    """``name`` as a clean POSIX path inside the root, or None if it escapes it."""
    rel = posixpath.normpath(name.replace("\\", "/"))
    if posixpath.isabs(rel) or rel == ".." or rel.startswith("../") or rel == ".":
        return None
    return rel


def _define_line(name: str, value: object) -> str:
    if not isinstance(name, str) or not _IDENTIFIER.match(name):
        raise BadInput(f"shader define {name!r} is not a valid GLSL identifier")
    if name.startswith("GL_"):
        raise BadInput(f"shader define {name!r}: names starting with GL_ are reserved by GLSL")
    if value is None:
        return f"#define {name}"
    if isinstance(value, bool):
        text = "1" if value else "0"
    elif isinstance(value, numbers.Integral):
        text = str(int(value))
    elif isinstance(value, numbers.Real):
        if not math.isfinite(value):
            raise BadInput(f"shader define {name}: {value!r} is not a finite number")
        text = repr(float(value))
    elif isinstance(value, str):
        text = value
    else:
        raise BadInput(f"shader define {name}: expected a bool, number, string or None, got {type(value).__name__}")
    if "\n" in text or "\r" in text:
        raise BadInput(f"shader define {name}: the value must fit on one line, got {text!r}")
    return f"#define {name} {text}".rstrip()


def _code(line: str, in_block: bool) -> tuple[str, bool]:
    """``line`` with comments blanked out, and whether a block comment is still open."""
    out = []
    i = 0
    while i < len(line):
        if in_block:
            end = line.find("*/", i)
            if end < 0:
                return "".join(out), True
            in_block, i = False, end + 2
            out.append(" ")
        elif line.startswith("//", i):
            break
        elif line.startswith("/*", i):
            in_block, i = True, i + 2
        else:
            out.append(line[i])
            i += 1
    return "".join(out), in_block


class _Flattener:
    """One preprocessing run: the output so far, the include guard and the include stack."""

    def __init__(self, root: Path, define_lines: list[str], macros: Mapping[str, str] = {}):
        self.root = root
        self.define_lines = define_lines
        self.macros = dict(macros)
        self.text: list[str] = []
        self.lines: list[tuple[str, int]] = []
        self.files: set[Path] = set()
        self.stack: list[tuple[str, Path]] = []

    def run(self, main_rel: str) -> Source:
        self._expand(main_rel, main=True)
        return Source(
            text="\n".join(self.text) + "\n",
            lines=tuple(self.lines),
            files=frozenset(self.files),
            root=self.root,
        )

    def _fail(self, rel: str, line: int, message: str, extra: tuple[Path, ...] = ()) -> ShaderError:
        return ShaderError(
            f"{display(self.root, rel)}:{line}: {message}",
            [(rel, line)],
            files=frozenset(self.files) | frozenset(extra),
        )

    def _read(self, rel: str, path: Path) -> list[str]:
        self.files.add(path)
        try:
            data = path.read_bytes()
        except OSError as e:
            raise ShaderError(f"{display(self.root, rel)}: cannot read: {e.strerror or e}", [(rel, 1)], files=frozenset(self.files)) from e
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError as e:
            line = data[: e.start].count(b"\n") + 1
            raise self._fail(rel, line, "not UTF-8 text") from e
        # GLSL compilers count \r\n as one line; splitlines() would also split on \f etc.
        return text.replace("\r\n", "\n").replace("\r", "\n").split("\n")

    def _expand(self, rel: str, main: bool) -> None:
        path = (self.root / rel).resolve()
        self.stack.append((rel, path))
        source = self._read(rel, path)
        if source and source[-1] == "":
            source.pop()  # the newline that ends the last line starts no line of its own
        in_block = False
        seen_version = not main
        for number, line in enumerate(source, 1):
            code, in_block = _code(line, in_block)
            if not seen_version:
                if not code.strip():
                    if self.text or line.strip():  # leading blank lines are dropped: moderngl strip()s sources
                        self._emit(line, rel, number)
                    continue
                if not _VERSION.match(code):
                    raise self._fail(rel, number, "expected #version before anything else in the main shader file")
                seen_version = True
                self._emit(line, rel, number)
                for define in self.define_lines:
                    self._emit(define, rel, number)
                continue
            if not main and _VERSION.match(code):
                raise self._fail(rel, number, "#version belongs in the main shader file, not in an included one")
            if _PRAGMA_ONCE.match(code):
                self._emit("", rel, number)  # every file is included once anyway
                continue
            include = _INCLUDE.match(code)
            if include:
                self._include(include.group(1), rel, number)
                continue
            self._emit(line, rel, number)
        if not seen_version:
            raise self._fail(rel, max(len(source), 1), "no #version line in the main shader file")
        self.stack.pop()

    def _include(self, argument: str, rel: str, number: int) -> None:
        name = argument.strip()
        if name in self.macros:
            argument = f' "{self.macros[name]}"'
        elif _IDENTIFIER.match(name):
            raise self._fail(rel, number, f"#include {name}: {name} is not an include macro (a define whose value is a quoted path)")
        quoted = _INCLUDE_ARG.match(argument)
        if not quoted:
            raise self._fail(rel, number, f'malformed #include{argument}: expected #include "path/relative/to/{self.root.name}"')
        target = _normalise(quoted.group(1))
        if target is None:
            raise self._fail(rel, number, f'cannot include "{quoted.group(1)}": the path must stay inside {self.root}')
        path = (self.root / target).resolve()
        if any(p == path for _, p in self.stack):
            chain = " -> ".join([r for r, _ in self.stack] + [target])
            raise self._fail(rel, number, f"include cycle: {chain}")
        if path in self.files:
            return  # the include guard: already expanded once in this program
        if not path.is_file():
            raise self._fail(rel, number, f'cannot include "{target}": {path} is not a file', extra=(path,))
        self._expand(target, main=False)

    def _emit(self, line: str, rel: str, number: int) -> None:
        self.text.append(line)
        self.lines.append((rel, number))
