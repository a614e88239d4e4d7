"""Where a glint method's time goes: ablations timed against the method itself, in one run.

Each ablation removes one part of the shading pass (the binomial draws, the
hashing, the point loop, the second level, ...) by a textual substitution in
a temporary copy of shaders/, so that the part's share of the frame is the
time it saves. The substitutions must match the current files exactly: a
stale ablation is an error, never a silent no-op. Frames alternate between
the variants and the minimum over rounds is kept (shared machines are
noisy; docs/bench.md). Removing two parts can save more or less than the
sum of each alone (a software rasterizer runs every branch, and a smaller
shader is scheduled differently), so the shares are read one by one.
"""

from __future__ import annotations

import shutil
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from glintview import paths
from glintview.errors import BadInput

# The binomial draw replaced by its mean, rounded with the draw's own random numbers.
_MEAN_DRAW = ("lib/binomial.glsl", "float binomial_draw(float n, float p, float u, float r) {\n",
              "float binomial_draw(float n, float p, float u, float r) {\n    return floor(n * clamp(p, 0.0, 1.0) + u);\n")
_NO_HASH = ("lib/hash.glsl", "uvec4 pcg4d(uvec4 v) {\n", "uvec4 pcg4d(uvec4 v) {\n    return v * 1664525u + 1013904223u;\n")


@dataclass(frozen=True)
class Ablation:
    name: str
    what: str
    edits: tuple = ()  # (file under shaders/, text, replacement)
    values: dict = field(default_factory=dict)  # parameter changes instead of (or with) edits


ABLATIONS: dict[str, tuple[Ablation, ...]] = {
    "zk16": (
        Ablation("binomial", "each cell's binomial draw replaced by its mean", (_MEAN_DRAW,)),
        Ablation("hashing", "pcg4d replaced by one multiply-add", (_NO_HASH,)),
        Ablation("density", "density randomisation off", values={"material.density_randomization": 0.0}),
        Ablation("second level", "the coarser level not evaluated",
                 (("glints/zk16.glsl", "    if (t > 0.0001) s1 = zk16_level(", "    if (t > 2.0) s1 = zk16_level("),)),
        Ablation("cell walk", "no cell evaluated: the footprint set-up and the shading pass alone",
                 (("glints/zk16.glsl", "    if (t < 0.9999) s0 = zk16_level(", "    if (t < -1.0) s0 = zk16_level("),
                  ("glints/zk16.glsl", "    if (t > 0.0001) s1 = zk16_level(", "    if (t > 2.0) s1 = zk16_level("))),
    ),
    "fpp": (
        Ablation("binomial", "each cell's binomial draw replaced by its mean", (_MEAN_DRAW,)),
        Ablation("hashing", "pcg4d replaced by one multiply-add", (_NO_HASH,)),
        Ablation("density", "density randomisation off", values={"material.density_randomization": 0.0}),
        Ablation("points", "crossed cells place no point (their count is lost)",
                 (("glints/fpp.glsl", "            float placed = min(m, most);",
                   "            float placed = 0.0 * m;"),)),
        Ablation("second level", "one level, share 1",
                 (("glints/fpp.glsl", "    for (int i = 0; i < 2; ++i) {\n        float share",
                   "    for (int i = 0; i < 1; ++i) {\n        float share"),)),
        Ablation("cell walk", "no cell evaluated: the footprint set-up and the shading pass alone",
                 (("glints/fpp.glsl", "    for (int i = 0; i < 2; ++i) {\n        float share",
                   "    for (int i = 0; i < 0; ++i) {\n        float share"),)),
    ),
}


def shaders_copy(ablation: Ablation, root: Path) -> Path:
    """A copy of ``root`` (shaders/) with the ablation's edits applied, in a new temporary folder."""
    out = Path(tempfile.mkdtemp(prefix="glintview-profile-")) / "shaders"
    shutil.copytree(root, out)
    for rel, text, replacement in ablation.edits:
        f = out / rel
        source = f.read_text(encoding="utf-8")
        if source.count(text) != 1:
            shutil.rmtree(out.parent)
            raise BadInput(f"profile: ablation {ablation.name!r}: {rel} no longer holds {text.strip()!r} exactly once "
                           f"(glintview/profile.py is out of date with the shader)")
        f.write_text(source.replace(text, replacement), encoding="utf-8")
    return out


@dataclass
class Share:
    name: str
    what: str
    ms: float  # the frame without the part
    saved_ms: float
    share: float  # saved over the method's whole frame


def profile(scene_name: str, method: str, camera: str | None, size: tuple[int, int], rounds: int = 3,
            ablations: tuple[Ablation, ...] | None = None, progress=None) -> tuple[float, float, list[Share]]:
    """(the method's frame ms, the smooth BRDF's frame ms, the ablations' shares), minima over ``rounds``."""
    from glintview.session import Session

    ablations = ABLATIONS.get(method, ()) if ablations is None else ablations
    if not ablations:
        raise BadInput(f"profile: no ablations are declared for {method!r} (glintview/profile.py: {', '.join(ABLATIONS)})")
    root = paths.shaders_root()
    sessions = []
    try:
        base = Session(shaders_root=root)
        sessions.append(base)
        ctx = base.ctx
        variants = [("method", base, base.load_scene(scene_name, method=method)),
                    ("smooth", base, base.load_scene(scene_name, method="smooth"))]
        for a in ablations:
            s = Session(ctx=ctx, shaders_root=shaders_copy(a, root)) if a.edits else base
            if s is not base:
                sessions.append(s)
            variants.append((a.name, s, s.load_scene(scene_name, method=method).with_values(a.values)))
        best = {name: float("inf") for name, _, _ in variants}
        for name, s, sc in variants:  # compile and upload outside the timing
            s.renderer.render(sc, camera, size)
        ctx.finish()
        for r in range(rounds):
            for name, s, sc in variants:
                ctx.finish()
                t = time.perf_counter()
                s.renderer.render(sc, camera, size)
                ctx.finish()
                best[name] = min(best[name], (time.perf_counter() - t) * 1e3)
            if progress:
                progress(r + 1, rounds)
        full = best["method"]
        shares = [Share(a.name, a.what, best[a.name], full - best[a.name], (full - best[a.name]) / full)
                  for a in ablations]
        return full, best["smooth"], shares
    finally:
        for s in reversed(sessions):
            root_dir = s.shaders_root
            s.close()
            if root_dir != root:
                shutil.rmtree(root_dir.parent, ignore_errors=True)
