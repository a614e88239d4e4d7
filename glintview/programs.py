"""Every program glintview builds, with its variants: what ``glintview check`` compiles."""

from __future__ import annotations

from dataclasses import dataclass, field

from glintview.registry import Catalog


@dataclass(frozen=True)
class ProgramSpec:
    vertex: str
    fragment: str
    defines: dict = field(default_factory=dict)

    def label(self) -> str:
        extra = "".join(f" {k}={v}" for k, v in self.defines.items())
        return f"{self.vertex} + {self.fragment}{extra}"


def method_define(catalog: Catalog, method: str) -> dict:
    return {"GLINT_METHOD": f'"{catalog.methods[method].relpath}"'}


def all_programs(catalog: Catalog) -> list[ProgramSpec]:
    specs = [ProgramSpec("mesh.vert", "shade.frag", method_define(catalog, m)) for m in catalog.methods]
    specs += [ProgramSpec("fullscreen.vert", "tools/footprint.frag", method_define(catalog, m)) for m in catalog.methods]
    specs += [
        ProgramSpec("mesh.vert", "depth.frag"),
        ProgramSpec("fullscreen.vert", "tonemap.frag"),
        ProgramSpec("fullscreen.vert", "tools/binomial.frag"),
        ProgramSpec("fullscreen.vert", "tools/cell_hash.frag"),
        ProgramSpec("fullscreen.vert", "tools/u01.frag"),
    ]
    return specs
