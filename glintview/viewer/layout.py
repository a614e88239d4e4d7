"""Which parameters the panel shows in which section, read from the declaration alone.

Every parameter of the registry lands in a section by its key: ``material.X``
(the core material), ``material.<method>.X`` (the selected method's own
switches, parsed from ``// @param`` lines), ``light.X``, ``render.X``,
``probe.X`` (probe scenes only) and any other table in a section of its
own, so a parameter added to the declaration appears in the panel without
a line of viewer code. No imgui here.
"""

from __future__ import annotations

from dataclasses import dataclass

from glintview.params import Param, Registry

SECTION_TITLES = {"material": "Material", "light": "Light", "environment": "Environment", "render": "View",
                  "probe": "Probe"}


@dataclass(frozen=True)
class Section:
    key: str  # "material", "material.zk16", "light", ...
    title: str
    params: tuple[Param, ...]


def _hidden(p: Param, values) -> bool:
    """Parameters that do nothing in the current state (the point light's position for a sun)."""
    if values is None:
        return False
    kind = values.get("light.type")
    if p.key == "light.position":
        return kind != "point"
    if p.key in ("light.elevation", "light.azimuth"):
        return kind == "point"
    if p.key == "light.shadow_resolution":
        return not values.get("light.shadows", True)
    if p.key.startswith("environment.") and p.key != "environment.map":
        return values.get("environment.map", "sky") == "none"
    return False


def sections(registry: Registry, method: str, is_probe: bool, values=None) -> list[Section]:
    """The panel's parameter sections, in declaration order within each."""
    groups: dict[str, list[Param]] = {}
    for p in registry:
        table = p.key.rpartition(".")[0]
        if table.startswith("material.") and table != f"material.{method}":
            continue  # another method's switches
        if table == "probe" and not is_probe:
            continue  # only a probe scene has a probe plane
        if _hidden(p, values):
            continue
        groups.setdefault(table, []).append(p)
    order = ["material", f"material.{method}", "light", "environment", "render", "probe"]
    keys = [k for k in order if k in groups] + [k for k in groups if k not in order]
    out = []
    for k in keys:
        if k == f"material.{method}":
            title = f"{method} switches"
        else:
            title = SECTION_TITLES.get(k, k.replace(".", " ").replace("_", " ").title())
        out.append(Section(k, title, tuple(groups[k])))
    return out
