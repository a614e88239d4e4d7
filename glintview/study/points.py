"""The study's points (every method and setting), its settings and its sweeps."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping


from glintview import ruler, stability
from glintview.probe import default_sweep


COST_EXTENT = 2.0 ** 0.5  # cost probe: log2(footprint) mid-way between two levels at 256 px (see measure_costs)
PARALLEL_MIN = 1.6  # a frame whose CPU time is below 1.6 x its wall time ran without all its threads in parallel
DENSITY_RANDOMIZATION = 0.5  # sigma of the log-normal density of the "with density randomisation" point
COST_TILTS = (0.0, 75.0)
MID_TRANSITION = 2.0 ** -0.5  # extent factor that puts the probe's level of detail mid-way between two levels
COUNT_TARGETS = (0.01, 0.0316, 0.1, 0.316, 1.0, 3.16, 10.0, 31.6, 100.0, 316.0, 1e3, 3.16e3, 1e4)
OFFSETS = (0.0, 1.0, 10.0, 100.0, 1e3, 1e4, 1e5)
FLICKER_CONFIGS = (
    ("octave", {}),  # the probe: a whole level (t = 0)
    ("mid-transition", {"probe.extent": 2.0 ** -0.5}),  # t = 1/2: two levels blended equally
    ("tilt 60", {"probe.tilt": 60.0, "light.elevation": 40.0, "light.azimuth": -90.0}),
)
CHART4_KEYS = ("fpp", "zk16", "zk16-weight", "zk16-noswizzle", "zk16-split-noswizzle", "zk16-points-split", "naive",
               "smooth")
LEVEL_BIASES = (-2.0, -1.0, 0.0, 1.0, 2.0)  # level invariance (docs/accuracy.md section 4), methods with a level_bias


# --------------------------------------------------------------------- points
@dataclass(frozen=True)
class StudyPoint:
    key: str  # short id, used in the JSON and the charts
    label: str  # what it is, for the report
    group: str  # zk16 | anisotropy | half-vector grid | ablation | improvement | method
    changes: Mapping[str, object]
    note: str = ""
    fixed_density: bool = True  # False: the exact model's fixed-density assumption does not hold

    @property
    def short(self) -> str:
        return self.key.replace("zk16-", "")


def _mirror_light(tilt: float) -> dict:
    """Light 10 degrees above the view's mirror direction (probe.default_sweep's convention)."""
    return {"probe.tilt": tilt, "light.elevation": min(90.0 - tilt + 10.0, 90.0), "light.azimuth": -90.0}


def study_points(catalog) -> list[StudyPoint]:
    """zk16 at its defaults and every setting and ablation; every other method of the catalog at its defaults."""
    reg = catalog.registry
    known = {p.key for p in reg}
    pts: list[StudyPoint] = []
    if "zk16" in catalog.methods:
        z = "material.zk16."
        m = {"material.method": "zk16"}
        pts.append(StudyPoint("zk16", "zk16 at its defaults (max anisotropy 16, half-vector cells 1 alpha_l, swizzle, "
                              "half-vector offset, coverage=count, level_blend=linear)", "zk16", m))
        for a in (1.0, 2.0, 4.0, 8.0):
            note = "no anisotropic sampling: the footprint is a square of its long side" if a == 1.0 else ""
            pts.append(StudyPoint(f"zk16-aniso{a:g}", f"max anisotropy {a:g}", "anisotropy",
                                  {**m, "material.max_anisotropy": a}, note))
        for h in (0.5, 2.0):
            pts.append(StudyPoint(f"zk16-hv{h:g}", f"half-vector cells {h:g} alpha_l wide", "half-vector grid",
                                  {**m, z + "hv_scale": h}))
        pts += [
            StudyPoint("zk16-noswizzle", "no coherent index swizzle (independent levels)", "ablation",
                       {**m, z + "swizzle": False}),
            StudyPoint("zk16-nohvoffset", "no per-cell half-vector grid offset", "ablation", {**m, z + "hv_jitter": False}),
            StudyPoint("zk16-density", f"density randomisation {DENSITY_RANDOMIZATION:g} (log-normal per cell)", "ablation",
                       {**m, "material.density_randomization": DENSITY_RANDOMIZATION},
                       "the exact model assumes a fixed density: its contrast and zero fraction are judged against "
                       "a law this setting does not follow (the mixture is wider); the bias still holds", False),
            StudyPoint("zk16-weight", "coverage=weight: coverage-weighted average of whole-cell counts (the talk)",
                       "ablation", {**m, z + "coverage": "weight"}),
            StudyPoint("zk16-split", "level_blend=split: the two levels count disjoint shares of the footprint "
                       "(variance-preserving), with the swizzle", "improvement", {**m, z + "level_blend": "split"}),
            StudyPoint("zk16-split-noswizzle", "level_blend=split without the swizzle (independent levels)", "improvement",
                       {**m, z + "level_blend": "split", z + "swizzle": False}),
            StudyPoint("zk16-points", "coverage=points: a partly covered cell's reflecting microdetails placed in it "
                       "and counted inside the footprint", "improvement", {**m, z + "coverage": "points"}),
            StudyPoint("zk16-points-split", "coverage=points with level_blend=split, no swizzle: both improvements",
                       "improvement", {**m, z + "coverage": "points", z + "level_blend": "split", z + "swizzle": False}),
        ]
    for name, method in catalog.methods.items():
        if name != "zk16":
            pts.append(StudyPoint(name, f"{name}: {method.doc}", "method", {"material.method": name}))
    return [p for p in pts if all(k in known for k in p.changes)]


# --------------------------------------------------------------------- settings and sweeps
@dataclass(frozen=True)
class Settings:
    size: int = 128  # accuracy and stability images (pixels square)
    cost_size: int = 256
    cost_rounds: int = 12  # interleaved rounds (two halves: the repeatability) ...
    cost_frames: int = 2  # ... of this many frames per point
    target_se: float = 0.004  # standard error of the bias per sweep point
    transition_octaves: float = 2.0
    transition_per_octave: int = 16
    flicker_frames: int = stability.FLICKER_FRAMES
    sweep_steps: int = stability.SWEEP_STEPS
    quick: bool = False


QUICK = Settings(size=64, cost_size=128, cost_rounds=2, cost_frames=2, target_se=0.01, transition_per_octave=4,
                 flicker_frames=5, quick=True)


def _density_for(values: Mapping, size: int, expected: float) -> float:
    m = ruler.model(values, size)
    return values["material.density"] * expected / m.expected


def accuracy_sweep(values: Mapping, size: int, quick: bool = False) -> list[tuple[str, dict]]:
    """(axis, changes) of the summary-accuracy sweep.

    Full: probe.default_sweep (footprint area over 8 octaves in quarter
    octaves, tilts 30 to 80, uv offsets 1e3 and 1e5, alpha_l / alpha_g 0.05 to
    0.9), plus what docs/accuracy.md section 2 asks beyond it: anisotropy 16 (tilt
    86.4) and the expected counts 0.01 and 1e4. Quick: the same axes, thinly.
    """
    out: list[tuple[str, dict]] = []
    if quick:
        extent = values["probe.extent"]
        out += [("extent", {"probe.extent": extent * 2.0 ** (k / 4.0 - 1.0)}) for k in range(9)]
        out += [("tilt", _mirror_light(t)) for t in (60.0, 80.0)]
        out += [("offset", {"probe.uv_offset": 1e5})]
        out += [("count", {"material.density": _density_for(values, size, n)}) for n in (0.1, 1e3)]
        return out
    for c in default_sweep(values):
        axis = ("extent" if "probe.extent" in c else "tilt" if "probe.tilt" in c else
                "offset" if "probe.uv_offset" in c else "roughness" if "material.micro_roughness" in c else "other")
        out.append((axis, c))
    out.append(("tilt", _mirror_light(math.degrees(math.acos(1.0 / 16.0)))))
    out += [("count", {"material.density": _density_for(values, size, n)}) for n in (0.01, 1e4)]
    return out


def count_sweep(values: Mapping, size: int, quick: bool = False) -> list[dict]:
    targets = COUNT_TARGETS[::3] if quick else COUNT_TARGETS
    return [{"material.density": _density_for(values, size, n)} for n in targets]


def offset_sweep(quick: bool = False) -> list[dict]:
    return [{"probe.uv_offset": o} for o in (OFFSETS[::2] if quick else OFFSETS)]
