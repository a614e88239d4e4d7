"""The randomised extreme parameter sweep every method must survive (no NaN, Inf or negative pixel).

Shared by the method tests (test_zk16, test_fpp, test_peers): fixed
corner cases where glint methods blow up (grazing tilts, tiny or huge
densities and footprints, far offsets, lights below the horizon), plus
random points uniform over each parameter's range, from a fixed seed.
"""

import numpy as np

VIEWS = ("beauty", "ndf-ratio", "level", "cells", "expected", "anisotropy", "points")
CORNERS = [
    {"material.micro_roughness": 0.001, "material.roughness": 0.02},
    {"probe.tilt": 89.0, "light.elevation": 2.0, "light.azimuth": -90.0},
    {"probe.tilt": 89.9},
    {"material.density": 1.0},
    {"material.density": 1e14},
    {"material.density": 1e15, "probe.extent": 1e4},
    {"probe.uv_offset": 1e5, "probe.extent": 1e-3},
    {"material.max_anisotropy": 1.0, "probe.tilt": 80.0},
    {"light.elevation": -30.0},
    {"material.density_randomization": 3.0},
]


def extreme_configs(seed: int, random_points: int = 10, max_offset: float = 1e5, extra=()) -> list[dict]:
    """CORNERS, then ``extra``, then ``random_points`` random configurations from ``seed``."""
    rng = np.random.default_rng(seed)
    out = [dict(c) for c in CORNERS] + [dict(c) for c in extra]
    for _ in range(random_points):
        ag = float(rng.uniform(0.02, 1.0))
        out.append({
            "material.roughness": ag, "material.micro_roughness": ag * float(rng.uniform(0.01, 0.95)),
            "material.density": float(10 ** rng.uniform(0, 14)), "probe.tilt": float(rng.uniform(0, 89.9)),
            "probe.extent": float(10 ** rng.uniform(-3, 3)), "light.elevation": float(rng.uniform(-10, 90)),
            "light.azimuth": float(rng.uniform(-180, 180)),
            "probe.uv_offset": float(10 ** rng.uniform(0, np.log10(max_offset))),
            "material.density_randomization": float(rng.uniform(0, 2)),
        })
    return out


def assert_finite_everywhere(session, scene, configs, label: str, size=(32, 32)) -> None:
    """Every view of ``scene`` with each configuration: finite, and never negative where it cannot be."""
    for changes in configs:
        s = scene.with_values(changes)
        for view in VIEWS:
            session.renderer.render(s.with_values({"render.view": view}), None, size)
            img = session.renderer.read_hdr()
            assert np.all(np.isfinite(img)), f"{label} {view} non-finite with {changes}"
            if view in ("beauty", "ndf-ratio"):
                assert img[..., 0].min() >= 0.0, f"{label} {view} negative with {changes}"
