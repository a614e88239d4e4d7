"""Parameter checks against values of the wrong type that Python would take for numbers (glintview/params.py)."""

import math

import pytest

from glintview.errors import BadInput
from glintview.params import CORE

NUMBERS = [p for p in CORE if p.kind in ("float", "int")]
VECTORS = [p for p in CORE if p.kind in ("vec2", "vec3", "rgb")]


@pytest.mark.parametrize("p", NUMBERS + VECTORS, ids=lambda p: p.key)
@pytest.mark.parametrize("value", [True, False])
def test_a_boolean_is_not_a_number(p, value):
    # bool is an int in Python: `density = true` in a scene file must not read as 1.0
    with pytest.raises(BadInput, match=p.key.replace(".", r"\.")):
        p.parse(value, "scene.toml")


@pytest.mark.parametrize("p", NUMBERS, ids=lambda p: p.key)
@pytest.mark.parametrize("value", [math.inf, -math.inf, math.nan])
def test_non_finite_values_are_rejected_with_the_key(p, value):
    with pytest.raises(BadInput, match=p.key.replace(".", r"\.")):
        p.parse(value, "scene.toml")


def test_every_number_has_a_finite_range():
    # why an infinity is caught twice (as not finite, then as out of range; see docs/reliability.md)
    for p in NUMBERS + VECTORS:
        assert p.lo is not None and p.hi is not None and math.isfinite(p.lo) and math.isfinite(p.hi), p.key
