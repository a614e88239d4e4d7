"""What the viewer shows: the scene, and per side (A, B) the parameter values.

Every change goes through :meth:`ViewerModel.set`, which validates against
the declaration (range, type), keeps the microdetail roughness below the
global roughness on each axis (``params.check_constraints``: alpha_l <
alpha_g) by lowering it and returning a hint instead of failing, and bumps
``revision`` so that the viewer knows to render again. No GL, no imgui.
"""

from __future__ import annotations

from dataclasses import replace

from glintview.errors import BadInput
from glintview.params import Registry, Values, check_constraints
from glintview.scene import Scene

SIDES = ("A", "B")
ROUGHNESS, MICRO = "material.roughness", "material.micro_roughness"
MICRO_MARGIN = 0.98  # alpha_l is held at most at this fraction of alpha_g


def keep_micro_below(roughness, micro, lo: float) -> tuple[tuple[float, float], list[str]]:
    """``micro`` lowered where it is not below ``roughness``; and the axes that were lowered."""
    out, lowered = [], []
    for axis, g, l in zip("uv", roughness, micro):
        if not l < g:
            l = max(lo, g * MICRO_MARGIN)
            lowered.append(axis)
        out.append(l)
    return tuple(out), lowered


class ViewerModel:
    """The scene plus two sets of values (A and B) and the compare settings."""

    def __init__(self, scene: Scene, registry: Registry):
        self.registry = registry
        self.revision = 0
        self.compare = False
        self.editing = 0  # the side the panel edits
        self.divider = 0.5  # A/B split position, fraction of the viewport width
        self.hints: dict[str, str] = {}
        self.load(scene)

    # ------------------------------------------------------------ scene
    def load(self, scene: Scene) -> None:
        """Show ``scene``: both sides take its values."""
        self.scene = scene
        self.values = [scene.values, scene.values]
        self.hints.clear()
        self._scenes: dict[int, tuple[int, Scene]] = {}
        self.touch()

    def adopt(self, registry: Registry) -> list[str]:
        """Take a new registry (the method files changed); returns the methods that are gone.

        Values carry over where the new declaration accepts them; a new
        switch takes its default, a removed one is dropped; a side whose
        method is gone shows the default method.
        """
        self.registry = registry
        defaults = registry.defaults()
        gone: list[str] = []

        def carry(values: Values) -> Values:
            out = {}
            for p in registry:
                try:
                    out[p.key] = p.parse(values[p.key], "viewer") if p.key in values else defaults[p.key]
                except BadInput:
                    out[p.key] = defaults[p.key]
                    if p.key == "material.method":
                        gone.append(values[p.key])
            return Values(out)

        self.scene = replace(self.scene, values=carry(self.scene.values), registry=registry)
        self.values = [carry(v) for v in self.values]
        self._scenes = {}
        self.touch()
        return list(dict.fromkeys(gone))

    def touch(self) -> None:
        self.revision += 1

    def side(self, side=None) -> int:
        """A side index from 0/1, 'A'/'B' or None (the edited side)."""
        if side is None:
            return self.editing
        if isinstance(side, str):
            if side.upper() not in SIDES:
                raise ValueError(f"side {side!r}: expected A or B")
            return SIDES.index(side.upper())
        if side not in (0, 1):
            raise ValueError(f"side {side!r}: expected 0 or 1")
        return side

    def get(self, key: str, side=None):
        return self.values[self.side(side)][key]

    def scene_for(self, side=None) -> Scene:
        """The scene with that side's values (cached until the next change)."""
        i = self.side(side)
        cached = self._scenes.get(i)
        if cached is not None and cached[0] == self.revision:
            return cached[1]
        if self.scene.is_probe:
            s = self.scene.with_values(dict(self.values[i]))  # the probe's plane and camera follow probe.*
        else:
            s = replace(self.scene, values=self.values[i])
        self._scenes[i] = (self.revision, s)
        return s

    # ------------------------------------------------------------ editing
    def set(self, key: str, value, side=None, where: str = "viewer") -> str | None:
        """Set one parameter (raw value, validated here); returns a hint when a constraint acted.

        Raises BadInput for an unknown key or a value the declaration refuses.
        """
        return self.set_many({key: value}, side, where)

    def set_many(self, changes: dict, side=None, where: str = "viewer") -> str | None:
        i = self.side(side)
        parsed = {}
        for key, value in changes.items():
            p = self.registry.get(key, where)
            parsed[p.key] = p.parse(value, where)
        values = self.values[i].replace(parsed)
        hint = None
        micro = self.registry[MICRO]
        new_micro, lowered = keep_micro_below(values[ROUGHNESS], values[MICRO], float(micro.lo))
        if lowered:
            values = values.replace({MICRO: new_micro})
            g = values[ROUGHNESS]
            hint = (
                f"micro roughness held below roughness on {' and '.join(lowered)} "
                f"(alpha_l < alpha_g = {', '.join(f'{x:.3g}' for x in g)}: the glint NDF needs alpha_g^2 - alpha_l^2 > 0)"
            )
            self.hints[MICRO] = hint
        elif MICRO in parsed or ROUGHNESS in parsed:
            self.hints.pop(MICRO, None)
        check_constraints(values, where)  # cannot fail after the clamp; a bug if it does
        if values != self.values[i]:
            self.values[i] = values
            self.touch()
        return hint

    def copy_side(self, src, dst) -> None:
        s, d = self.side(src), self.side(dst)
        if self.values[d] != self.values[s]:
            self.values[d] = self.values[s]
            self.touch()

    def reset_side(self, side=None) -> None:
        """Back to the scene file's values."""
        i = self.side(side)
        if self.values[i] != self.scene.values:
            self.values[i] = self.scene.values
            self.touch()

    def set_compare(self, on: bool | None = None, divider: float | None = None, editing=None) -> None:
        if on is not None and bool(on) != self.compare:
            self.compare = bool(on)
            if not self.compare:
                self.editing = 0
            self.touch()
        if divider is not None:
            d = min(1.0, max(0.0, float(divider)))
            if d != self.divider:
                self.divider = d
                self.touch()
        if editing is not None:
            self.editing = self.side(editing)

    def compare_with(self, method: str) -> None:
        """One click to A/B: the split on, B a copy of A with ``method`` (e.g. zk16, the talk's method)."""
        self.copy_side("A", "B")
        self.set("material.method", method, "B")
        self.set_compare(on=True)

    def as_dict(self, side=None) -> dict:
        """The values as plain JSON types (tuples as lists)."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in self.values[self.side(side)].items()}


def values_equal(a: Values, b: Values) -> bool:
    return dict(a) == dict(b)
