"""Shader errors, and compiler logs rewritten from flattened lines to ``file:line``.

Drivers number lines of the flattened source they were given: Mesa writes
``0:LINE(COL): error: msg``, NVIDIA ``0(LINE) : error C1234: msg`` and
glslang/AMD ``ERROR: 0:LINE: msg``. :func:`rewrite_log` maps each such line
through the :class:`~glintview.glsl.preprocess.Source` line table to
``shaders/lib/x.glsl:12: error: msg``, the form editors and terminals jump to.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import TYPE_CHECKING, Iterable

from glintview.errors import WorkFailed

if TYPE_CHECKING:
    from glintview.glsl.preprocess import Source

# Each pattern yields the groups: line, kind, code (may be None), message.
_PATTERNS = (
    # Mesa: 0:12(5): error: `x' undeclared   /   0:1(10): preprocessor error: ...
    re.compile(r"^\s*\d+:(?P<line>\d+)(?:\(\d+\))?:\s*(?P<kind>(?:preprocessor\s+)?(?:error|warning))\s*:\s*(?P<code>)(?P<msg>.*)$", re.I),
    # NVIDIA: 0(12) : error C1008: undefined variable "x"
    re.compile(r"^\s*\d+\((?P<line>\d+)\)\s*:\s*(?P<kind>(?:fatal\s+)?(?:error|warning))\s*(?P<code>C\d+)?\s*:\s*(?P<msg>.*)$", re.I),
    # glslang / AMD: ERROR: 0:12: 'x' : undeclared identifier
    re.compile(r"^\s*(?P<kind>ERROR|WARNING):\s*\d+:(?P<line>\d+):\s*(?P<code>)(?P<msg>.*)$", re.I),
)


class ShaderError(WorkFailed):
    """A shader could not be preprocessed, compiled or linked.

    ``message`` is the whole report, already in ``file:line`` form;
    ``locations`` lists the ``(path relative to the shaders root, line)``
    pairs it names; ``files`` the files involved so far (what a hot reloader
    should watch to notice a fix, a missing include included).
    """

    def __init__(self, message: str, locations: Iterable[tuple[str, int]] = (), files: Iterable[Path] = ()):
        super().__init__(message)
        self.message = message
        self.locations: list[tuple[str, int]] = list(locations)
        self.files: frozenset[Path] = frozenset(files)

    def __str__(self) -> str:
        return self.message


def _parse(line: str, source: Source) -> tuple[str, int, str, str] | None:
    """``(rel, line, kind, message)`` for one driver log line, None if it names no line."""
    for pattern in _PATTERNS:
        m = pattern.match(line)
        if m:
            rel, n = source.locate(int(m["line"]))
            kind = "warning" if "warning" in m["kind"].lower() else "error"
            msg = m["msg"].strip()
            if m["code"]:
                msg = f"{m['code']}: {msg}"
            return rel, n, kind, msg
    return None


def rewrite_log(log: str, source: Source, stage: str = "") -> str:
    """``log`` with each driver ``error``/``warning`` line rewritten to ``shaders/REL:LINE``.

    Lines the patterns do not recognise (link errors, notes) are kept as they
    are; blank lines are dropped. With ``stage`` (``"fragment"``), each
    rewritten line ends with ``(fragment shader)``.
    """
    from glintview.glsl.preprocess import display

    out = []
    for raw in log.splitlines():
        if not raw.strip():
            continue
        parsed = _parse(raw, source)
        if parsed is None:
            out.append(raw.rstrip())
            continue
        rel, n, kind, msg = parsed
        suffix = f" ({stage} shader)" if stage else ""
        out.append(f"{display(source.root, rel)}:{n}: {kind}: {msg}{suffix}")
    return "\n".join(out)


def locations_in(log: str, source: Source) -> list[tuple[str, int]]:
    """The ``(rel, line)`` pairs that ``log`` names, in order, each once."""
    found: dict[tuple[str, int], None] = {}
    for raw in log.splitlines():
        parsed = _parse(raw, source)
        if parsed is not None:
            found[parsed[0], parsed[1]] = None
    return list(found)
