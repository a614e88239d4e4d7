"""The full parameter registry of a shader tree: core parameters plus every method's."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from glintview import methods as methods_mod
from glintview import params
from glintview.errors import BadInput


@dataclasses.dataclass(frozen=True)
class Catalog:
    """What a shader tree offers: its methods and the parameters they all take."""

    shaders_root: Path
    methods: dict
    registry: params.Registry

    @property
    def method_names(self) -> list[str]:
        return list(self.methods)


def catalog(shaders_root: Path) -> Catalog:
    found = methods_mod.discover(shaders_root)
    if not found:
        raise BadInput(f"{shaders_root / methods_mod.METHOD_DIR}: no glint method files (*.glsl) found")
    default = "zk16" if "zk16" in found else next(iter(found))
    method = params.Param(
        "material.method", "choice", default,
        "glint method: a file under shaders/glints/ (smooth is the BRDF glints converge to)",
        choices=tuple(found), uniform=None,
    )
    every = [method, *params.CORE]
    for m in found.values():
        every.extend(m.params)
    return Catalog(shaders_root=shaders_root, methods=found, registry=params.Registry(every))
