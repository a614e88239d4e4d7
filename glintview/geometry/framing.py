"""Camera positions that frame a mesh: for a mesh file, which comes with no cameras of its own.

The mesh's bounding sphere is centred on its bounding box with the radius of
its farthest vertex. Each view looks at the centre from far enough that the
sphere fills the vertical field of view with a 10% margin (the image is at
least as wide as it is high, so it fits across too):
``distance = 1.1 r / sin(fov / 2)``. The views, as the shipped scenes name
theirs (+z up; -y is the front of a glTF asset read with up = "y"):

- ``isotropic``: three-quarter, from the front right and 30 degrees above:
  the default, most of the surface at moderate angles;
- ``grazing``: from the front, 8 degrees above: long footprints, where glint
  methods differ most.
"""

from __future__ import annotations

import math

import numpy as np

FOV = 45.0
MARGIN = 1.1
VIEWS = {"isotropic": (-60.0, 30.0), "grazing": (-90.0, 8.0)}  # (azimuth from +x toward +y, elevation), degrees


def bounding_sphere(positions: np.ndarray) -> tuple[np.ndarray, float]:
    p = np.asarray(positions, dtype=np.float64)
    centre = (p.min(axis=0) + p.max(axis=0)) / 2.0
    return centre, float(np.sqrt(np.max(np.sum((p - centre) ** 2, axis=1))))


def views(positions: np.ndarray) -> dict[str, tuple[tuple[float, ...], tuple[float, ...], float]]:
    """name -> (eye, target, vertical fov in degrees)."""
    centre, radius = bounding_sphere(positions)
    distance = MARGIN * radius / math.sin(math.radians(FOV / 2.0))
    out = {}
    for name, (azimuth, elevation) in VIEWS.items():
        a, e = math.radians(azimuth), math.radians(elevation)
        direction = np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
        eye = centre + distance * direction
        out[name] = (tuple(float(x) for x in eye), tuple(float(x) for x in centre), FOV)
    return out
