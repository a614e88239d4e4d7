"""``make mutate``: do the tests fail when the code is wrong? One-line mutants of plausible bugs, measured.

    python -m glintview.soak.mutate [--jobs 2] [--only NAME ...] [-o docs/reliability.md]

Each mutant of :data:`MUTANTS` names a file, the exact text of one line in
it (leading and trailing blanks aside; it must occur exactly once), the text
that replaces it, and the tests that should notice (a pytest selection). The
committed tree (``git archive HEAD``) is unpacked into a scratch folder, one
copy per worker; a worker applies a mutant to its copy, runs the selection
there with this interpreter (the project's venv), and restores the file. The
working tree is never touched, so uncommitted edits in it neither leak into a
run nor get overwritten. A mutant is *killed* when its selection fails (or
runs past the time limit) and *survives* when it passes.

Before any mutant, the union of the selections runs on the unmutated copy: a
failure there is an error of the harness (a kill would mean nothing), as is
an original line that is not found exactly once, or a copy that imports
glintview from anywhere but itself.

The kill rate and every survivor, with the reason it survives
(:data:`SURVIVES`), go into the report (docs/reliability.md) between the
markers ``BEGIN`` and ``END``; the rest of that file (what ``make soak``
writes) is kept as it is.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import datetime
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
BEGIN = "<!-- make mutate: begin (glintview/soak/mutate.py rewrites this section) -->"
END = "<!-- make mutate: end -->"
TIMEOUT_S = 900  # one mutant's selection; past it the mutant counts as killed (a hang is a failure)


@dataclass(frozen=True)
class Mutant:
    name: str
    area: str  # what part of the model it breaks (the list)
    file: str
    original: str  # the exact line, leading and trailing blanks aside
    replacement: str
    tests: tuple[str, ...]  # a pytest selection
    bug: str  # the plausible bug it stands for


ZK16 = "tests/test_zk16.py"
FPP = "tests/test_fpp.py"
FOOT = "tests/test_footprint.py"
BIN = "tests/test_binomial.py"
HASH = ("tests/test_hash.py", "tests/test_hash_reference.py")
RULER = "tests/test_ruler.py"
TIMING = "tests/test_timing.py"
RENDER = ("tests/test_render.py", "tests/test_brdf_known_answers.py")
PARAMS = ("tests/test_params_types.py", "tests/test_scene_files.py", "tests/test_bad_input.py", "tests/test_cli_inputs.py")

MUTANTS: tuple[Mutant, ...] = (
    # -- the sampler: lib/binomial.glsl
    Mutant("binomial-ratio", "sampler", "shaders/lib/binomial.glsl",
           "float q = p / (1.0 - p);", "float q = p / (1.0 + p);", (BIN,),
           "the odds p/(1-p) of the pmf recurrence written with the wrong sign"),
    Mutant("binomial-recurrence", "sampler", "shaders/lib/binomial.glsl",
           "pmf *= (m - k) / (k + 1.0) * q;", "pmf *= (m - k + 1.0) / (k + 1.0) * q;", (BIN,),
           "an off-by-one in the pmf recurrence"),
    Mutant("binomial-stochastic-round", "sampler", "shaders/lib/binomial.glsl",
           "float m = floor(n + r);", "float m = floor(n);", (BIN,),
           "a fractional count truncated instead of rounded stochastically (biased low)"),
    Mutant("binomial-variance", "sampler", "shaders/lib/binomial.glsl",
           "float var = mean * (1.0 - p);", "float var = mean;", (BIN,),
           "the Poisson variance n p for the binomial's n p (1 - p)"),
    Mutant("binomial-skew", "sampler", "shaders/lib/binomial.glsl",
           "float x = mean + sqrt(var) * z + (1.0 - 2.0 * p) * (z * z - 1.0) * (1.0 / 6.0);",
           "float x = mean + sqrt(var) * z;", (BIN,),
           "the normal branch without its skewness (Cornish-Fisher) term"),
    Mutant("binomial-rounding", "sampler", "shaders/lib/binomial.glsl",
           "return max(0.0, ceil(x - 0.5));", "return max(0.0, floor(x));", (BIN,),
           "the normal branch truncating instead of rounding (biased by -1/2)"),
    Mutant("binomial-quantile-scale", "sampler", "shaders/lib/binomial.glsl",
           "return 1.41421356237 * erfinv_(2.0 * u - 1.0);", "return erfinv_(2.0 * u - 1.0);", (BIN,),
           "the normal quantile without its sqrt(2)"),
    Mutant("binomial-mirror-draw", "sampler", "shaders/lib/binomial.glsl",
           "if (p > 0.5) return m - binomial_walk(m, 1.0 - p, 1.0 - u);",
           "if (p > 0.5) return m - binomial_walk(m, 1.0 - p, u);", (BIN,),
           "the mirrored walk (p > 1/2) fed u instead of 1 - u"),
    # -- the hash: lib/hash.glsl
    Mutant("hash-xorshift", "hash", "shaders/lib/hash.glsl",
           "v ^= v >> 16u;", "// the xorshift left out", HASH,
           "pcg4d without the xorshift between its two rounds"),
    Mutant("hash-lcg-increment", "hash", "shaders/lib/hash.glsl",
           "v = v * 1664525u + 1013904223u;", "v = v * 1664525u;", HASH,
           "the LCG step without its increment"),
    Mutant("hash-u01-bits", "hash", "shaders/lib/hash.glsl",
           "return float(x >> 9u) * (1.0 / 8388608.0) + (1.0 / 16777216.0);",
           "return float(x >> 8u) * (1.0 / 8388608.0) + (1.0 / 16777216.0);", HASH,
           "u01 keeping 24 bits for a 23-bit mantissa scale (values up to 2)"),
    Mutant("hash-u01-offset", "hash", "shaders/lib/hash.glsl",
           "return float(x >> 9u) * (1.0 / 8388608.0) + (1.0 / 16777216.0);",
           "return float(x >> 9u) * (1.0 / 8388608.0);", HASH,
           "u01 without the half-step offset: 0 is reached (log(0) in the quantile)"),
    # -- the footprint: lib/footprint.glsl
    Mutant("footprint-anisotropy-clamp", "footprint", "shaders/lib/footprint.glsl",
           "minor = max(max(minor, major / max(max_aniso, 1.0)), 1e-30);", "minor = max(minor, 1e-30);", (FOOT, ZK16),
           "the maximum-anisotropy clamp removed (issue 14's survivor)"),
    Mutant("footprint-lod-major", "footprint", "shaders/lib/footprint.glsl",
           "f.lod = log2(minor);", "f.lod = log2(f.major);", (FOOT, ZK16),
           "the level chosen from the long side (a blurred, too coarse level)"),
    Mutant("footprint-minor-dot", "footprint", "shaders/lib/footprint.glsl",
           "float minor = major > 0.0 ? abs(dx.x * dy.y - dx.y * dy.x) / major : 0.0;",
           "float minor = major > 0.0 ? abs(dx.x * dy.x + dx.y * dy.y) / major : 0.0;", (FOOT, ZK16),
           "the short side from the dot product of the derivatives, not their cross product (area)"),
    Mutant("footprint-shear", "footprint", "shaders/lib/footprint.glsl",
           "float root = sqrt(hd * hd + b * b);", "float root = sqrt(hd * hd);", (FOOT, ZK16),
           "the principal axes without the off-diagonal term (a rotated footprint's sides wrong)"),
    Mutant("footprint-cell-extent", "footprint", "shaders/lib/footprint.glsl",
           "w.r = 0.5 * (abs(w.e1.x) + abs(w.e1.y));", "w.r = 0.5;", (FOOT, ZK16),
           "a cell's half extent along a turned axis taken as 1/2 (cells at 45 degrees missed)"),
    Mutant("footprint-floor-division", "footprint", "shaders/lib/footprint.glsl",
           "ivec2 o = f.base >> L;          // arithmetic shift: floor division", "ivec2 o = f.base / (1 << L);", (FOOT, ZK16),
           "a coarser level's cell by division, which truncates toward zero at negative coordinates"),
    # -- the biscale model: lib/biscale.glsl
    Mutant("biscale-alpha-mu-sum", "biscale model", "shaders/lib/biscale.glsl",
           "b.alpha_mu = sqrt(max(b.alpha_g * b.alpha_g - b.alpha_l * b.alpha_l, vec2(1e-12)));",
           "b.alpha_mu = sqrt(max(b.alpha_g * b.alpha_g + b.alpha_l * b.alpha_l, vec2(1e-12)));", (ZK16, FPP),
           "alpha_mu^2 = alpha_g^2 + alpha_l^2 (issue 14's survivor; it only moves the grid stretch)"),
    Mutant("biscale-peak-cos", "biscale model", "shaders/lib/biscale.glsl",
           "b.peak = 1.0 / (PI * b.alpha_l.x * b.alpha_l.y * c2 * c2);",
           "b.peak = 1.0 / (PI * b.alpha_l.x * b.alpha_l.y * c2);", (ZK16, FPP),
           "D_l(0) with cos^2 instead of cos^4 of the half vector"),
    Mutant("biscale-gauss-half", "biscale model", "shaders/lib/biscale.glsl",
           "b.p = wm.z > 0.0 ? (b.alpha_l.x * b.alpha_l.y) / (b.alpha_g.x * b.alpha_g.y) * exp(-dot(r, r)) : 0.0;",
           "b.p = wm.z > 0.0 ? (b.alpha_l.x * b.alpha_l.y) / (b.alpha_g.x * b.alpha_g.y) * exp(-0.5 * dot(r, r)) : 0.0;",
           (ZK16, FPP), "P_g with the Gaussian convention exp(-x^2/2) where Beckmann has exp(-x^2)"),
    Mutant("biscale-slope-alpha-l", "biscale model", "shaders/lib/biscale.glsl",
           "vec2 r = (-wm.xy / max(wm.z, 1e-6)) / b.alpha_g;", "vec2 r = (-wm.xy / max(wm.z, 1e-6)) / b.alpha_mu;",
           (ZK16, FPP), "P_g's slope scaled by alpha_mu instead of alpha_g"),
    # -- coverage and blend rules: glints/zk16.glsl, glints/fpp.glsl
    Mutant("zk16-count-normaliser", "coverage and blend", "shaders/glints/zk16.glsl",
           "s.n += nw;", "s.n += n;", (ZK16, FOOT),
           "the count rule divided by every cell's full count, not the covered share"),
    Mutant("zk16-count-as-weight", "coverage and blend", "shaders/glints/zk16.glsl",
           "s.k += binomial_draw(nw, b.p, u, round_r);", "s.k += w * binomial_draw(n, b.p, u, round_r);",
           (ZK16, FOOT), "the count rule (default) computing the weight rule's estimate"),
    Mutant("zk16-blend-swapped", "coverage and blend", "shaders/glints/zk16.glsl",
           "frac = t < 0.9999 ? (t > 0.0001 ? mix(x0, x1, t) : x0) : x1;",
           "frac = t < 0.9999 ? (t > 0.0001 ? mix(x1, x0, t) : x0) : x1;", (ZK16, FOOT),
           "the level blend's weights swapped (a jump at every level boundary)"),
    Mutant("zk16-blend-choice", "coverage and blend", "shaders/glints/zk16.glsl",
           "bool split = p_level_blend == 1;", "bool split = p_level_blend == 0;", (ZK16, FOOT),
           "the level_blend choice read by the wrong index (linear runs split, split runs linear)"),
    Mutant("zk16-points-square", "coverage and blend", "shaders/glints/zk16.glsl",
           "k += (abs(dot(dp, e1)) <= a && abs(dot(dp, e2)) <= h) ? 1.0 : 0.0;",
           "k += (abs(dot(dp, e1)) <= a && abs(dot(dp, e2)) <= a) ? 1.0 : 0.0;", (ZK16, FOOT),
           "the points rule testing a square of the long side, not the footprint rectangle"),
    Mutant("fpp-inside-test", "coverage and blend", "shaders/glints/fpp.glsl",
           "if (da + r <= a && db + r <= h) {   // the whole cell is inside",
           "if (da <= a && db <= h) {   // the whole cell is inside", (FPP,),
           "a cell counted whole when its centre is inside, not the whole cell"),
    Mutant("fpp-placed-scale", "coverage and blend", "shaders/glints/fpp.glsl",
           "s.k += inside * (m / placed);", "s.k += inside;", (FPP,),
           "a capped cell's placed points not scaled back to its count"),
    Mutant("fpp-share-round", "coverage and blend", "shaders/glints/fpp.glsl",
           "float np = floor(n * share + u01(rnd.y));   // the share's microdetails: E[n'] = share n",
           "float np = floor(n * share);", (FPP,),
           "a level's share of the microdetails truncated, not rounded stochastically"),
    Mutant("fpp-level-share", "coverage and blend", "shaders/glints/fpp.glsl",
           "float share = i == 0 ? 1.0 - t : t;", "float share = i == 0 ? t : 1.0 - t;", (FPP,),
           "the two levels' shares swapped"),
    Mutant("fpp-grid-scale", "coverage and blend", "shaders/glints/fpp.glsl",
           "float sigma = exp2(lambda - 0.5 * log2(max(uDensity, 1e-30)));",
           "float sigma = exp2(0.5 * log2(max(uDensity, 1e-30)) - lambda);", (FPP,),
           "the grid's rescaling to a power-of-4 density inverted"),
    # -- BRDF assembly: shade.frag, lib/beckmann.glsl
    Mutant("shade-diffuse-crest", "BRDF assembly", "shaders/shade.frag",
           "float diffuse_cos = wi.z > 0.0 ? wi.z : max(dot(ng, wi_world), 0.0);",
           "float diffuse_cos = max(wi.z, 0.0);", (*RENDER, "tests/test_shading.py", "tests/test_shading_crests.py"),
           "the diffuse body by the shading normal alone (black crests where it turns from the light)"),
    Mutant("shade-point-falloff", "BRDF assembly", "shaders/shade.frag",
           "radiance /= d2;", "radiance /= sqrt(d2);", (*RENDER, "tests/test_shading.py"),
           "a point light falling off with the distance, not its square"),
    Mutant("beckmann-fresnel-power", "BRDF assembly", "shaders/lib/beckmann.glsl",
           "return f0 + (1.0 - f0) * (m2 * m2 * m);", "return f0 + (1.0 - f0) * (m2 * m2);", RENDER,
           "Schlick's Fresnel with the 4th power for the 5th"),
    Mutant("beckmann-lambda-sin", "BRDF assembly", "shaders/lib/beckmann.glsl",
           "float a = abs(w.z) / (sqrt(a2) * sqrt(sin2));  // 1 / (alpha tan theta)",
           "float a = abs(w.z) / sqrt(a2);", RENDER,
           "Smith's a = 1 / (alpha tan theta) without the sine"),
    Mutant("beckmann-d-cos", "BRDF assembly", "shaders/lib/beckmann.glsl",
           "return beckmann_p22(-wm.xy / wm.z, alpha) / (c2 * c2);",
           "return beckmann_p22(-wm.xy / wm.z, alpha) / c2;", RENDER,
           "the Beckmann D with cos^2 instead of cos^4 of the half vector"),
    Mutant("beckmann-g-separable", "BRDF assembly", "shaders/lib/beckmann.glsl",
           "return 1.0 / (1.0 + beckmann_lambda(wo, alpha) + beckmann_lambda(wi, alpha));",
           "return 1.0 / ((1.0 + beckmann_lambda(wo, alpha)) * (1.0 + beckmann_lambda(wi, alpha)));", RENDER,
           "the separable Smith G for the height-correlated one"),
    # -- the ruler: glintview/ruler.py
    Mutant("ruler-sigma-binomial", "ruler", "glintview/ruler.py",
           "return math.sqrt((1.0 - self.P_g) / (self.N * self.P_g)) if self.expected > 0 else math.inf",
           "return math.sqrt(1.0 / (self.N * self.P_g)) if self.expected > 0 else math.inf", (RULER, ZK16),
           "sigma_exact without the (1 - P_g) factor (issue 14's survivor: the Poisson limit)"),
    Mutant("ruler-area-tilt", "ruler", "glintview/ruler.py",
           "area = (extent / width) ** 2 / math.cos(tilt)", "area = (extent / width) ** 2 * math.cos(tilt)",
           (RULER, ZK16), "a tilted pixel's footprint area shrunk by the cosine instead of grown"),
    Mutant("ruler-peak-alpha-g", "ruler", "glintview/ruler.py",
           "return p22(slope, alpha_g) / p22((0.0, 0.0), alpha_l)", "return p22(slope, alpha_g) / p22((0.0, 0.0), alpha_g)",
           (RULER, ZK16), "P_g normalised by D_g's peak instead of D_l's"),
    Mutant("ruler-p-zero-poisson", "ruler", "glintview/ruler.py",
           "return math.exp(self.N * math.log1p(-self.P_g))", "return math.exp(-self.N * self.P_g)",
           (RULER, ZK16), "P(X = 0) by the Poisson limit exp(-N P_g) for (1 - P_g)^N"),
    Mutant("ruler-block-mean", "ruler", "glintview/ruler.py",
           "means = x[: bh * block, : bw * block].reshape(bh, block, bw, block).mean(axis=(1, 3))",
           "means = x[: bh * block, : bw * block].reshape(bh, block, bw, block).mean(axis=(1, 2))",
           (RULER, ZK16), "batch means over the wrong axes (rows of one block with columns of all)"),
    # -- parameter checks: glintview/params.py
    Mutant("params-micro-equal", "parameter checks", "glintview/params.py",
           "if not l < g:", "if not l <= g:", PARAMS,
           "alpha_l = alpha_g accepted (alpha_mu = 0: a degenerate microdetail distribution)"),
    Mutant("params-one-axis", "parameter checks", "glintview/params.py",
           'for axis, g, l in zip("uv", ag, al):', 'for axis, g, l in zip("u", ag, al):', PARAMS,
           "the micro-roughness check of the u axis only"),
    Mutant("params-upper-bound", "parameter checks", "glintview/params.py",
           "if (self.lo is not None and v < self.lo) or (self.hi is not None and v > self.hi):",
           "if self.lo is not None and v < self.lo:", PARAMS,
           "the range check without its upper bound"),
    Mutant("params-bool-number", "parameter checks", "glintview/params.py",
           "if isinstance(v, bool) or not isinstance(v, (int, float)):", "if not isinstance(v, (int, float)):",
           PARAMS, "true and false accepted as the numbers 1 and 0 (bool is an int in Python)"),
    Mutant("params-finite", "parameter checks", "glintview/params.py",
           "if not math.isfinite(v):", "if math.isnan(v):", PARAMS,
           "infinities let through to the range check"),
    # -- timers: glintview/timing.py
    Mutant("timing-wall-unit", "timers", "glintview/timing.py",
           "self.samples[name].append((time.perf_counter() - t0) * 1e3)",
           "self.samples[name].append(time.perf_counter() - t0)", (TIMING,),
           "WallTimer recording seconds instead of milliseconds (issue 14's survivor)"),
    Mutant("timing-gpu-unit", "timers", "glintview/timing.py",
           "self.samples[name].append(ns / 1e6)", "self.samples[name].append(ns / 1e3)", (TIMING,),
           "GpuTimer converting nanoseconds to microseconds"),
    Mutant("timing-discard", "timers", "glintview/timing.py",
           "self.skipping = self._skip_next or bool(new)", "self.skipping = bool(new)", (TIMING,),
           "discard() not dropping the next frame (a recompile's draw timed)"),
    Mutant("timing-first-frame", "timers", "glintview/timing.py",
           "new = set(programs) - self._seen", "new = set(programs) - self._seen - set(programs)", (TIMING,),
           "the first frame of a new program counted (it includes compiling it)"),
)

# Why a mutant survives the suite, for those measured to survive; anything that survives without an
# entry here is reported as an undeclared survivor (a gap in the tests to close, or an entry to write).
SURVIVES: dict[str, str] = {
    "params-finite": "equivalent in effect: every number parameter has a finite range (tests/test_params_types.py "
                     "checks that), so an infinity the finiteness check lets through is caught by the range check "
                     "as out of range, with the same exit 2 and the key named; NaN is still caught, by isnan. Only "
                     "the message's wording differs (\"out of range\" added), which no test pins.",
}


def locate(text: str, original: str) -> list[int]:
    """Indices of the lines of ``text`` equal to ``original``, leading and trailing blanks aside."""
    want = original.strip()
    return [i for i, line in enumerate(text.split("\n")) if line.strip() == want]


def apply(text: str, m: Mutant) -> str:
    """``text`` with the mutant's line replaced (its indentation kept); ValueError unless found exactly once."""
    hits = locate(text, m.original)
    if len(hits) != 1:
        raise ValueError(f"{m.name}: {m.file}: the original line is found {len(hits)} times, not once: "
                         f"{m.original!r}")
    lines = text.split("\n")
    line = lines[hits[0]]
    lines[hits[0]] = line[: len(line) - len(line.lstrip())] + m.replacement
    return "\n".join(lines)


def check_list(read) -> list[str]:
    """Problems of the list itself (``read(path)`` gives a file's text): names, lines, selections."""
    problems = []
    names = [m.name for m in MUTANTS]
    problems += [f"{n}: the name is used twice" for n in sorted({n for n in names if names.count(n) > 1})]
    problems += [f"SURVIVES names {n}, which is not a mutant" for n in SURVIVES if n not in names]
    for m in MUTANTS:
        if m.original.strip() == m.replacement.strip():
            problems.append(f"{m.name}: the replacement is the original")
        if not m.tests:
            problems.append(f"{m.name}: no tests selected")
        try:
            apply(read(m.file), m)
        except (OSError, KeyError) as e:
            problems.append(f"{m.name}: {m.file}: cannot read it ({e})")
        except ValueError as e:
            problems.append(str(e))
        for t in m.tests:
            if not read.exists(t.split("::")[0]):
                problems.append(f"{m.name}: the selection {t} names no file")
    return problems


class Tree:
    """Files of a folder, for :func:`check_list`."""

    def __init__(self, root: Path):
        self.root = Path(root)

    def __call__(self, path: str) -> str:
        return (self.root / path).read_text(encoding="utf-8")

    def exists(self, path: str) -> bool:
        return (self.root / path).exists()


class GitHead:
    """Files as committed at HEAD, for :func:`check_list` (the tree ``make mutate`` copies)."""

    def __init__(self, root: Path = REPO, rev: str = "HEAD"):
        self.root, self.rev = Path(root), rev
        out = subprocess.run(["git", "ls-tree", "-r", "--name-only", rev], cwd=root, capture_output=True,
                             text=True, check=True).stdout
        self.files = set(out.splitlines())

    def __call__(self, path: str) -> str:
        if path not in self.files:
            raise KeyError(f"not in {self.rev}")
        return subprocess.run(["git", "show", f"{self.rev}:{path}"], cwd=self.root, capture_output=True,
                              check=True).stdout.decode("utf-8")

    def exists(self, path: str) -> bool:
        return path in self.files or any(f.startswith(path.rstrip("/") + "/") for f in self.files)


@dataclass
class Outcome:
    mutant: Mutant
    killed: bool
    seconds: float
    how: str  # the first failing test, "timeout", or the passing summary
    error: str = ""  # a harness error (the mutant could not be applied)


def unpack(rev: str, dest: Path) -> None:
    dest.mkdir(parents=True)
    archive = subprocess.run(["git", "archive", rev], cwd=REPO, capture_output=True, check=True).stdout
    subprocess.run(["tar", "-x", "-C", str(dest)], input=archive, check=True)


def pytest_cmd(selection) -> list[str]:
    return [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", "--no-header",
            *selection]


def environment(copy: Path) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(copy) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    return env


def imports_itself(copy: Path) -> str | None:
    """None if the copy imports glintview from itself, else where it imports it from."""
    out = subprocess.run([sys.executable, "-c", "import glintview; print(glintview.__file__)"], cwd=copy,
                         env=environment(copy), capture_output=True, text=True)
    where = out.stdout.strip()
    return None if out.returncode == 0 and Path(where).resolve().is_relative_to(copy.resolve()) else (where or out.stderr)


def first_failure(output: str) -> str:
    for line in output.splitlines():
        if line.startswith(("FAILED ", "ERROR ")):
            return line.split(" - ")[0][:160]
    tail = [ln for ln in output.strip().splitlines() if ln.strip()]
    return tail[-1][:160] if tail else "(no output)"


def run_one(m: Mutant, copy: Path, timeout: float = TIMEOUT_S) -> Outcome:
    path = copy / m.file
    original = path.read_bytes()
    t0 = time.perf_counter()
    try:
        try:
            path.write_text(apply(original.decode("utf-8"), m), encoding="utf-8")
        except ValueError as e:
            return Outcome(m, False, 0.0, "", error=str(e))
        try:
            p = subprocess.run(pytest_cmd(m.tests), cwd=copy, env=environment(copy), capture_output=True,
                               text=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            return Outcome(m, True, time.perf_counter() - t0, f"timeout after {timeout:.0f} s")
        out = p.stdout + p.stderr
        if p.returncode == 0:
            return Outcome(m, False, time.perf_counter() - t0, first_failure(out))
        if p.returncode not in (1,):  # 2: interrupted/collection error, 3: internal, 4: usage, 5: no tests
            return Outcome(m, True, time.perf_counter() - t0, f"pytest exit {p.returncode}: {first_failure(out)}")
        return Outcome(m, True, time.perf_counter() - t0, first_failure(out))
    finally:
        path.write_bytes(original)  # the copy restored


_COPY: Path | None = None


def _init_worker(copies, lock_dir):
    """Each worker process takes one copy of its own (a lock file per copy)."""
    global _COPY
    for c in copies:
        try:
            fd = os.open(Path(lock_dir) / (Path(c).name + ".lock"), os.O_CREAT | os.O_EXCL)
            os.close(fd)
            _COPY = Path(c)
            return
        except FileExistsError:
            continue
    raise RuntimeError("more workers than copies")


def _run_in_worker(m: Mutant) -> Outcome:
    return run_one(m, _COPY)


def run(mutants, jobs: int = 2, rev: str = "HEAD", progress=None, folder=None):
    """Outcomes of ``mutants`` (in their order) and the baseline's seconds; RuntimeError on a harness error."""
    problems = check_list(GitHead(REPO, rev))
    if problems:
        raise RuntimeError("the mutant list does not match " + rev + ":\n  " + "\n  ".join(problems))
    jobs = max(1, min(jobs, 2, len(mutants)))
    with tempfile.TemporaryDirectory(prefix="glintview-mutate-", dir=folder) as d:
        d = Path(d)
        base = d / "copy0"
        unpack(rev, base)
        copies = [base] + [d / f"copy{i}" for i in range(1, jobs)]
        for c in copies[1:]:
            shutil.copytree(base, c, symlinks=True)
        where = imports_itself(base)
        if where is not None:
            raise RuntimeError(f"the scratch copy imports glintview from {where}, not from itself")
        selection = sorted({t for m in mutants for t in m.tests})
        if progress:
            progress(f"mutate: the unmutated suite first ({len(selection)} selections)")
        t0 = time.perf_counter()
        p = subprocess.run(pytest_cmd(selection), cwd=base, env=environment(base), capture_output=True, text=True)
        baseline_s = time.perf_counter() - t0
        if p.returncode != 0:
            raise RuntimeError(f"the selected tests fail without a mutant ({first_failure(p.stdout + p.stderr)}):"
                               f" fix them first\n{(p.stdout + p.stderr)[-3000:]}")
        results: dict[str, Outcome] = {}
        locks = d / "locks"
        locks.mkdir()
        started = time.perf_counter()
        with concurrent.futures.ProcessPoolExecutor(jobs, initializer=_init_worker,
                                                    initargs=([str(c) for c in copies], str(locks))) as pool:
            futures = {pool.submit(_run_in_worker, m): m for m in mutants}
            for fut in concurrent.futures.as_completed(futures):
                o = fut.result()
                results[o.mutant.name] = o
                if progress:
                    killed = sum(r.killed for r in results.values())
                    progress(f"mutate: {len(results)} of {len(mutants)} mutants, {killed} killed, "
                             f"{len(results) - killed} survived, {time.perf_counter() - started:.0f} s "
                             f"(last: {o.mutant.name} {'killed' if o.killed else 'SURVIVED'})")
        return [results[m.name] for m in mutants], baseline_s


def section(outcomes, command: str, started, seconds: float, baseline_s: float, rev: str, load0, load1) -> str:
    killed = [o for o in outcomes if o.killed]
    survivors = [o for o in outcomes if not o.killed]
    n = len(outcomes)
    lines = [BEGIN, "", "## Mutation testing (`make mutate`)", "",
             "Generated by `make mutate` (glintview/soak/mutate.py): each mutant is one line of the committed "
             "tree changed into a plausible bug, in a scratch copy; the tests selected for it run there, and it is "
             "killed when they fail. The mutants, their lines and their tests are declared in "
             "glintview/soak/mutate.py (MUTANTS); tests/test_soak_mutate.py checks in `make test` that every "
             "original line is in its file exactly once.", "",
             f"- command: {command}",
             f"- date: {started:%Y-%m-%d %H:%M} UTC, {seconds / 60:.1f} minutes (the unmutated selections first: "
             f"{baseline_s:.0f} s), tree {rev}",
             f"- load average (1 min): {load0:.2f} at the start, {load1:.2f} at the end",
             f"- **kill rate: {len(killed)} of {n} ({100 * len(killed) / max(n, 1):.0f}%)**; "
             f"{len(survivors)} survived", "",
             "| mutant | area | file | bug | tests | result |", "| --- | --- | --- | --- | --- | --- |"]
    for o in outcomes:
        m = o.mutant
        res = f"killed ({o.seconds:.0f} s): {o.how}" if o.killed else f"**survived** ({o.seconds:.0f} s)"
        lines.append(f"| {m.name} | {m.area} | {m.file} | {m.bug} | {' '.join(m.tests)} | {_cell(res)} |")
    lines += ["", "### Survivors, and why they survive", ""]
    if not survivors:
        lines.append("None.")
    for o in survivors:
        m = o.mutant
        why = SURVIVES.get(m.name, "**not explained yet**: no test kills it and no reason is declared "
                                   "(glintview/soak/mutate.py SURVIVES)")
        lines.append(f"- **{m.name}** ({m.file}: `{m.original.strip()}` to `{m.replacement.strip()}`): {why}")
    lines += ["", END]
    return "\n".join(lines) + "\n"


def _cell(s: str) -> str:
    return s.replace("|", "\\|")


def splice(doc: str, part: str) -> str:
    """``doc`` with its mutation section (between BEGIN and END) replaced by ``part``, or ``part`` added
    before the "## Not built yet" heading (or at the end) if it has none."""
    if BEGIN in doc and END in doc:
        head, rest = doc.split(BEGIN, 1)
        _, tail = rest.split(END, 1)
        return head + part.rstrip("\n") + tail
    marker = "\n## Not built yet"
    if marker in doc:
        head, tail = doc.split(marker, 1)
        return head.rstrip("\n") + "\n\n" + part + marker + tail
    return doc.rstrip("\n") + ("\n\n" if doc.strip() else "") + part


def kept_section(doc: str) -> str | None:
    """The mutation section of ``doc`` (BEGIN to END, inclusive), for a writer of the rest of the file."""
    if BEGIN in doc and END in doc:
        start = doc.index(BEGIN)
        return doc[start: doc.index(END, start) + len(END)] + "\n"
    return None


def main(argv=None) -> int:
    from glintview.output import atomic_write_bytes
    from glintview.soak.__main__ import load, progress

    ap = argparse.ArgumentParser(prog="python -m glintview.soak.mutate", description=__doc__.split("\n\n")[0])
    ap.add_argument("--jobs", type=int, default=2, help="worker processes (at most 2)")
    ap.add_argument("--only", nargs="*", default=None, help="run these mutants only (the report is not written)")
    ap.add_argument("--rev", default="HEAD", help="the committed tree to copy (default HEAD)")
    ap.add_argument("--list", action="store_true", help="list the mutants and exit")
    ap.add_argument("-o", "--output", default="docs/reliability.md")
    args = ap.parse_args(argv)
    if args.list:
        for m in MUTANTS:
            print(f"{m.name:28} {m.file:30} {' '.join(m.tests)}")
        return 0
    mutants = MUTANTS
    if args.only:
        unknown = [n for n in args.only if n not in {m.name for m in MUTANTS}]
        if unknown:
            print(f"mutate: unknown mutant {', '.join(unknown)} (see --list)", file=sys.stderr)
            return 2
        mutants = tuple(m for m in MUTANTS if m.name in args.only)
    line = "python -m glintview.soak.mutate " + " ".join(sys.argv[1:] if argv is None else argv)
    command = f"`make mutate` (`{line.strip()}`)" if os.environ.get("MAKELEVEL") else f"`{line.strip()}`"
    started = datetime.datetime.now(datetime.timezone.utc)
    load0 = load()
    try:
        outcomes, baseline_s = run(mutants, args.jobs, args.rev, progress)
    except RuntimeError as e:
        progress("")
        print(f"mutate: error of the harness: {e}", file=sys.stderr)
        return 1
    progress("")
    seconds = (datetime.datetime.now(datetime.timezone.utc) - started).total_seconds()
    rev = subprocess.run(["git", "rev-parse", "--short", args.rev], cwd=REPO, capture_output=True,
                         text=True).stdout.strip() or args.rev
    killed = sum(o.killed for o in outcomes)
    for o in outcomes:
        print(f"  {o.mutant.name:28} {'killed' if o.killed else 'SURVIVED':8} {o.seconds:5.0f} s  {o.how}")
    print(f"mutate: {killed} of {len(outcomes)} killed ({100 * killed / max(len(outcomes), 1):.0f}%) in "
          f"{seconds:.0f} s")
    if args.only is None:
        out = Path(args.output)
        doc = out.read_text(encoding="utf-8") if out.exists() else ""
        part = section(outcomes, command, started, seconds, baseline_s, rev, load0, load())
        atomic_write_bytes(out, splice(doc, part).encode("utf-8"))
        print(f"mutate: {out}")
    undeclared = [o.mutant.name for o in outcomes if not o.killed and o.mutant.name not in SURVIVES]
    if undeclared:
        print(f"mutate: survivors without a reason in SURVIVES: {', '.join(undeclared)}", file=sys.stderr)
    return 1 if undeclared else 0


if __name__ == "__main__":
    sys.exit(main())
