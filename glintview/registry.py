"""The full parameter registry of a shader tree: core parameters plus every method's."""

from __future__ import annotations

import dataclasses
import difflib
from pathlib import Path
from typing import Iterable

from glintview import methods as methods_mod
from glintview import params
from glintview.errors import BadInput, notice


@dataclasses.dataclass(frozen=True)
class Catalog:
    """What a shader tree offers: its methods and the parameters they all take.

    ``broken``: method files left out because their declarations are
    malformed, by name, with the error (file:line).
    """

    shaders_root: Path
    methods: dict
    registry: params.Registry
    broken: dict = dataclasses.field(default_factory=dict)

    @property
    def method_names(self) -> list[str]:
        return list(self.methods)

    def check_method(self, name: str, where: str) -> str:
        """``name`` if it is a method; else BadInput naming ``where``: broken file, or did you mean."""
        if name in self.methods:
            return name
        if name in self.broken:
            raise BadInput(f"{where} {name}: the method file is broken and was left out: {self.broken[name]}")
        near = difflib.get_close_matches(name, self.method_names, n=1, cutoff=0.6)
        hint = f"; did you mean {near[0]}?" if near else ""
        raise BadInput(f"{where} {name}: unknown glint method; expected one of {', '.join(self.method_names)}"
                       f" (files in {self.shaders_root / methods_mod.METHOD_DIR}){hint}")

    def method_of(self, key: str) -> str | None:
        """The method whose own switch ``key`` is (``material.METHOD.NAME``), else None."""
        parts = key.split(".")
        return parts[1] if len(parts) == 3 and parts[0] == "material" and parts[1] in self.methods else None

    def warn_inert(self, keys: Iterable[str], methods: Iterable[str], where: str = "--set",
                   select: str = "--set material.method={}") -> None:
        """Say so when a given switch belongs to none of the methods that will run: it has no effect.

        ``select``: how the user picks the owning method instead (``{}``: its name).
        """
        running = " and ".join(dict.fromkeys(methods))
        for key in keys:
            owner = self.method_of(key)
            if owner is not None and owner not in methods:
                notice(f"{where} {key}: has no effect while the method is {running}: it is a switch of "
                       f"{owner} (to use it, select that method: {select.format(owner)})")


def catalog(shaders_root: Path) -> Catalog:
    found, broken = methods_mod.discover(shaders_root)
    for name, error in broken.items():
        notice(f"{error} (method {name!r} left out; the other methods work)")
    if not found:
        detail = "".join(f"; {e}" for e in broken.values())
        raise BadInput(f"{shaders_root / methods_mod.METHOD_DIR}: no usable glint method files (*.glsl){detail}")
    return _assemble(shaders_root, found, broken)


def keeping(new: Catalog, old: Catalog, names: Iterable[str]) -> Catalog:
    """``new``, except that a method of ``names`` whose file broke keeps its last good declaration from ``old``.

    The viewer's hot reload: as a broken shader edit leaves the last good
    program serving, a broken ``@param`` edit leaves the method in use
    selectable with its last good switches (the problem is still reported).
    """
    kept = {n: old.methods[n] for n in names if n in new.broken and n not in new.methods and n in old.methods}
    if not kept:
        return new
    found = dict(sorted({**new.methods, **kept}.items()))
    return _assemble(new.shaders_root, found, new.broken)


def _assemble(shaders_root: Path, found: dict, broken: dict) -> Catalog:
    default = next((m for m in ("fpp", "zk16") if m in found), next(iter(found)))
    method = params.Param(
        "material.method", "choice", default,
        "glint method: a file under shaders/glints/ (smooth is the BRDF glints converge to)",
        choices=tuple(found), uniform=None,
    )
    every = [method, *params.CORE]
    for m in found.values():
        every.extend(m.params)
    return Catalog(shaders_root=shaders_root, methods=found, registry=params.Registry(every), broken=broken)
