"""Glint methods: one GLSL file each under ``shaders/glints/``, found by name.

A method file defines ``GlintResult glint_ndf(GlintInput g)`` (the contract in
``shaders/README.md``) and declares itself in comment lines the host reads::

    // @method One line: what the method is.
    // @param swizzle bool true "coherent index swizzle between levels"
    // @param hv_scale float 1.0 range=0.25:4 scale=log "half-vector cell width over alpha_l"
    // @param blend choice linear choices=linear|variance "how two levels are blended"

Each ``@param`` becomes the parameter ``material.<method>.<name>`` (scene
files: a ``[material.<method>]`` table), fed to the uniform ``p_<name>``
(bool and choice as int: the choice's index), or, with the option
``define``, to the define ``P_<NAME>``: a program variant per value, for
switches whose code should not ride along when it is off. A method that needs
data declares each texture and the Python function that makes it::

    // @texture dict generator=glintview.peers.dictionary:generate nlevels=16 n=192 "what it holds"

(``glintview/textures.py``: made at first use, cached on disk by its
arguments, bound to the sampler uniform ``t_<name>``). Adding a file adds a method:
the renderer, ``check``, the ruler, the viewer and the harness all list
methods from here. A file with a malformed declaration is reported
(file:line) and left out; the other methods work as before.
"""

from __future__ import annotations

import shlex
from dataclasses import dataclass
from pathlib import Path

from glintview.errors import BadInput
from glintview.params import Param

METHOD_DIR = "glints"


@dataclass(frozen=True)
class TextureDecl:
    """A texture a method file declares (``// @texture``): made by ``generator(**args)``, bound to ``t_<name>``."""

    name: str
    generator: str  # "package.module:function"
    args: tuple  # ((key, value), ...) in declaration order
    doc: str
    filter: str = "nearest"  # nearest | linear
    wrap: str = "clamp"  # clamp | repeat
    where: str = ""  # file:line of the declaration, for messages

    @property
    def uniform(self) -> str:
        return f"t_{self.name}"


@dataclass(frozen=True)
class Method:
    name: str
    path: Path
    doc: str
    params: tuple[Param, ...]
    textures: tuple[TextureDecl, ...] = ()

    @property
    def relpath(self) -> str:
        return f"{METHOD_DIR}/{self.path.name}"


# The kinds a method's own switch can have (the core parameters have vectors too).
KINDS = ("float", "int", "bool", "choice")
_TRUE, _FALSE = ("true", "1", "yes", "on"), ("false", "0", "no", "off")


def method_files(shaders_root: Path) -> list[Path]:
    return sorted((shaders_root / METHOD_DIR).glob("*.glsl"))


def discover(shaders_root: Path) -> tuple[dict[str, Method], dict[str, str]]:
    """Every method file under ``shaders_root/glints``, by name (the file's stem), and the broken ones.

    A file whose declarations cannot be read is left out and does not stop
    the others: ``broken`` maps its name to the error (``file:line: ...``).
    """
    found, broken = {}, {}
    for path in method_files(shaders_root):
        try:
            # named as shader errors name files: shaders/glints/NAME.glsl
            found[path.stem] = parse_method(path, f"{shaders_root.name}/{METHOD_DIR}/{path.name}")
        except BadInput as e:
            broken[path.stem] = str(e)
    return found, broken


def parse_method(path: Path, label: str | None = None) -> Method:
    """The method of one file; BadInput at ``label:line`` (default: the path) for a malformed declaration."""
    name = path.stem
    doc = ""
    params = []
    textures = []
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise BadInput(f"{label or path}: cannot read method file: {e.strerror}") from e
    for lineno, line in enumerate(text.splitlines(), 1):
        s = line.strip()
        if not s.startswith("//"):
            continue
        s = s[2:].strip()
        where = f"{label or path}:{lineno}"
        if s.startswith("@method"):
            doc = s[len("@method"):].strip()
        elif s.startswith("@param"):
            params.append(_parse_param(name, s[len("@param"):], where))
        elif s.startswith("@texture"):
            decl = _parse_texture(s[len("@texture"):], where)
            if any(t.name == decl.name for t in textures):
                raise BadInput(f"{where}: @texture {decl.name}: declared twice")
            textures.append(decl)
    return Method(name=name, path=path, doc=doc, params=tuple(params), textures=tuple(textures))


_TEXTURE_OPTIONS = {"filter": ("nearest", "linear"), "wrap": ("clamp", "repeat")}


def _literal(text: str):
    """A generator argument: int, float, true/false, else the string itself."""
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def _tokens(spec: str, where: str, tag: str, least: int, usage: str) -> list[str]:
    """A declaration's words (shell-like quoting), at least ``least`` of them, or BadInput at ``where``."""
    try:
        tokens = shlex.split(spec)
    except ValueError as e:
        raise BadInput(f"{where}: {tag}: {e}") from e
    if len(tokens) < least:
        raise BadInput(f"{where}: {tag}: expected {usage}")
    return tokens


def _parse_texture(spec: str, where: str) -> TextureDecl:
    usage = 'NAME generator=MODULE:FUNCTION [ARG=VALUE ...] [filter=nearest|linear] [wrap=clamp|repeat] "DOC"'
    tname, *rest, doc = _tokens(spec, where, "@texture", 3, usage)
    if not tname.isidentifier():
        raise BadInput(f"{where}: @texture {tname!r}: the name must be an identifier (it becomes the uniform t_NAME)")
    generator = None
    args, options = [], {}
    for opt in rest:
        k, sep, v = opt.partition("=")
        if not sep or not k:
            raise BadInput(f"{where}: @texture {tname}: {opt!r} is not KEY=VALUE; expected {usage}")
        if k == "generator":
            generator = v
        elif k in _TEXTURE_OPTIONS:
            if v not in _TEXTURE_OPTIONS[k]:
                raise BadInput(f"{where}: @texture {tname}: {k}={v!r}; expected one of {', '.join(_TEXTURE_OPTIONS[k])}")
            options[k] = v
        else:
            args.append((k, _literal(v)))
    if generator is None:
        raise BadInput(f"{where}: @texture {tname}: no generator=MODULE:FUNCTION")
    from glintview import textures  # the generator must exist now, so a typo is reported with its line

    try:
        textures.generator_of(generator)
    except BadInput as e:
        raise BadInput(f"{where}: @texture {tname}: {e}") from None
    return TextureDecl(name=tname, generator=generator, args=tuple(args), doc=doc, where=where, **options)


def _parse_param(method: str, spec: str, where: str) -> Param:
    pname, kind, default, *rest, doc = _tokens(
        spec, where, "@param", 4, 'NAME KIND DEFAULT [range=LO:HI] [scale=log] [choices=A|B] "DOC"')
    if kind not in KINDS:
        raise BadInput(f"{where}: @param {pname}: unknown kind {kind!r}; expected one of {', '.join(KINDS)}")
    options = {}
    as_define = False
    for opt in rest:
        k, sep, v = opt.partition("=")
        if opt == "define":
            as_define = True
            continue
        if not sep or k not in ("range", "scale", "choices", "unit"):
            raise BadInput(f"{where}: @param {pname}: unknown option {opt!r}; expected range=, scale=, choices=, unit= "
                           f"or define")
        options[k] = v
    lo = hi = None
    if "range" in options:
        try:
            lo, hi = (float(x) for x in options["range"].split(":"))
        except ValueError:
            raise BadInput(f"{where}: @param {pname}: range must read LO:HI, got {options['range']!r}") from None
    choices = tuple(options["choices"].split("|")) if "choices" in options else ()
    value: object = default
    if kind == "bool":
        if default.lower() not in _TRUE + _FALSE:
            raise BadInput(f"{where}: @param {pname}: default {default!r} is not a bool; expected true or false")
        value = default.lower() in _TRUE
    elif kind in ("float", "int"):
        try:
            value = float(default) if kind == "float" else int(default)
        except ValueError:
            raise BadInput(f"{where}: @param {pname}: default {default!r} is not a {kind}") from None
    try:
        return Param(
            key=f"material.{method}.{pname}", kind=kind, default=value, doc=doc, lo=lo, hi=hi,
            scale=options.get("scale", "linear"), unit=options.get("unit", ""),
            uniform=None if as_define else f"p_{pname}", define=f"P_{pname.upper()}" if as_define else None,
            choices=choices,
        )
    except (AssertionError, BadInput) as e:
        raise BadInput(f"{where}: @param {pname}: invalid declaration ({e})") from None
