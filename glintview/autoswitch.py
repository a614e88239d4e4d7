"""The value ``auto`` of a method's define-switch, resolved from the material.

A define-switch picks a program variant when the program is built, so the
shader cannot decide it per pixel; where the right variant follows from the
material (not from the pixel), the host decides it here, each rule stating
why. A method file offers ``auto`` as the first choice of such a switch.
"""

from __future__ import annotations

from typing import Callable, Mapping


def _fpp_layout(values: Mapping[str, object] | None) -> str:
    """fpp's layout: stratified where independent places would be off by more than 1 / (1 - 1/16).

    A crossed cell's count with independent uniform places has a variance
    too high by up to 1 / (1 - P_g) (shaders/glints/fpp.glsl, step 5); P_g
    is at most (alpha_l / alpha_g)^2 (per axis: the product of the ratios),
    its value at the normal half vector. Below 1/16 the excess is under
    6.7% of the crossed cells' variance (under about 2% of a pixel's), and
    the uniform layout is the cheaper one.
    """
    if values is None:
        return "stratified"
    (gu, gv), (lu, lv) = values["material.roughness"], values["material.micro_roughness"]
    return "stratified" if (lu * lv) / (gu * gv) > 1.0 / 16.0 else "uniform"


def _fpp_density_field(values: Mapping[str, object] | None) -> str:
    """fpp's density field: its code (four corner hashes a cell, a warp a place) only where the density varies.

    A software rasterizer runs a branch's code whether or not a pixel takes
    it, so the field that a density randomisation of 0 leaves at 1 everywhere
    is compiled out rather than skipped.
    """
    if values is None:
        return "bilinear"
    return "bilinear" if values["material.density_randomization"] > 0.0 else "none"


RULES: dict[tuple[str, str], Callable[[Mapping[str, object] | None], str]] = {
    ("fpp", "layout"): _fpp_layout,
    ("fpp", "density_field"): _fpp_density_field,
}


def resolve(method: str, name: str, value, values: Mapping[str, object] | None):
    """``value``, or for ``auto`` the choice the method's rule makes from ``values`` (None: the defaults)."""
    rule = RULES.get((method, name))
    if value != "auto" or rule is None:
        return value
    return rule(values)
