"""Every program glintview builds, with its variants: what ``glintview check`` compiles."""

from __future__ import annotations

from dataclasses import dataclass, field

from glintview import autoswitch
from glintview.registry import Catalog


@dataclass(frozen=True)
class ProgramSpec:
    vertex: str
    fragment: str
    defines: dict = field(default_factory=dict)

    def label(self) -> str:
        extra = "".join(f" {k}={v}" for k, v in self.defines.items())
        return f"{self.vertex} + {self.fragment}{extra}"


def method_define(catalog: Catalog, method: str, values=None) -> dict:
    """The defines of a method's program: its file, and its define-switches at ``values`` (default: defaults)."""
    if method not in catalog.methods:
        catalog.check_method(method, "material.method")
    out = {"GLINT_METHOD": f'"{catalog.methods[method].relpath}"'}
    for p in catalog.methods[method].params:
        if p.define:
            value = autoswitch.resolve(method, p.name, values[p.key] if values is not None else p.default, values)
            out[p.define] = p.define_value(value)
    return out


def method_variants(catalog: Catalog, method: str) -> list[dict]:
    """The default variant, and one per other value of each define-switch."""
    variants = [method_define(catalog, method)]
    for p in catalog.methods[method].params:
        if p.define:
            others = [c for c in p.choices if c not in (p.default, "auto")] if p.kind == "choice" else \
                     ([not p.default] if p.kind == "bool" else [])
            for value in others:
                v = {**variants[0], p.define: p.define_value(value)}
                if v not in variants:  # auto resolves to one of the others
                    variants.append(v)
    return variants


def feature_variant() -> dict:
    """Every look-development feature on at once (maps, shadows, environment: glintview.renderer.feature_defines)."""
    from glintview import maps

    return {m.define: 1 for m in maps.MAPS} | {"SHADOWS": 1, "ENVIRONMENT": 1}


def all_programs(catalog: Catalog) -> list[ProgramSpec]:
    specs = [ProgramSpec("mesh.vert", "shade.frag", d) for m in catalog.methods for d in method_variants(catalog, m)]
    specs += [ProgramSpec("mesh.vert", "shade.frag", method_define(catalog, m) | feature_variant()) for m in catalog.methods]
    specs += [ProgramSpec("mesh.vert", "depth.frag", {"SHADOW_PASS": 1})]
    specs += [ProgramSpec("fullscreen.vert", "tools/footprint.frag", method_define(catalog, m)) for m in catalog.methods]
    specs += [
        ProgramSpec("mesh.vert", "depth.frag"),
        ProgramSpec("fullscreen.vert", "tonemap.frag"),
        ProgramSpec("fullscreen.vert", "background.frag"),
        ProgramSpec("fullscreen.vert", "tools/environment.frag"),
        ProgramSpec("fullscreen.vert", "tools/binomial.frag"),
        ProgramSpec("fullscreen.vert", "tools/cell_hash.frag"),
        ProgramSpec("fullscreen.vert", "tools/u01.frag"),
    ]
    return specs
