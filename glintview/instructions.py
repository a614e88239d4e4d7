"""Static instruction counts of a shading program from a real compiler front end.

The talk reports "412 static instructions, 204 within a loop for one cell".
Mesa's release builds print no NIR, so glintview asks glslang for SPIR-V of
the flattened shading program (OpenGL semantics), optimises it with
spirv-opt -O (which inlines every function into main, as a driver would),
and counts the instructions of main and of each loop. Loops are found from
the structured control flow: a block with OpLoopMerge heads a loop that
ends at its merge block, and blocks are laid out in order, so the loop is
the interval of blocks between the two.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

from glintview.errors import WorkFailed
from glintview.glsl.preprocess import preprocess

# instructions that are structure, not work
_NOT_WORK = {"OpLabel", "OpLoopMerge", "OpSelectionMerge", "OpFunction", "OpFunctionEnd", "OpLine", "OpNoLine"}


@dataclass(frozen=True)
class Loop:
    depth: int
    instructions: int  # static instructions inside, nested loops included
    first_line: int


@dataclass(frozen=True)
class Counts:
    total: int  # static instructions of main after inlining and optimisation
    loops: tuple[Loop, ...]

    def per_cell(self) -> int:
        """The largest loop nested in another one (zk16: the body that runs once per texture cell)."""
        nested = [lp.instructions for lp in self.loops if lp.depth == 2]
        return max(nested, default=0)


def available() -> bool:
    return all(shutil.which(t) for t in ("glslangValidator", "spirv-opt", "spirv-dis"))


def _run(cmd: list[str]) -> str:
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    if r.returncode != 0:
        raise WorkFailed(f"{cmd[0]} failed: {(r.stdout + r.stderr).strip()[:2000]}")
    return r.stdout


def count(shaders_root: Path, fragment: str, defines: dict) -> Counts:
    if not available():
        raise WorkFailed("instruction counts need glslangValidator, spirv-opt and spirv-dis "
                         "(Debian packages glslang-tools and spirv-tools)")
    src = preprocess(shaders_root, fragment, defines)
    with tempfile.TemporaryDirectory() as tmp:
        frag, spv, opt = Path(tmp) / "s.frag", Path(tmp) / "s.spv", Path(tmp) / "o.spv"
        frag.write_text(src.text)
        _run(["glslangValidator", "-G", "--auto-map-locations", "--auto-map-bindings", "-o", str(spv), str(frag)])
        # bool uniforms are valid GLSL but not valid OpenGL SPIR-V: skip validation
        _run(["spirv-opt", "-O", "--skip-validation", str(spv), "-o", str(opt)])
        text = _run(["spirv-dis", "--raw-id", str(opt)])
    return parse(text)


_OP = re.compile(r"^\s*(?:%\S+\s*=\s*)?(Op\w+)")


def parse(disassembly: str) -> Counts:
    """Count work instructions of main and of each loop in a SPIR-V disassembly."""
    ops, labels, merges = [], {}, []
    in_function = False  # after spirv-opt -O only main is left: every function is inlined
    for line in disassembly.splitlines():
        m = _OP.match(line)
        if not m:
            continue
        op = m.group(1)
        if op in ("OpFunction", "OpFunctionEnd"):
            in_function = op == "OpFunction"
            continue
        if not in_function:
            continue
        if op == "OpLabel":
            labels[line.split("=")[0].strip()] = len(ops)
        if op == "OpLoopMerge":
            merges.append((len(ops), line.split()[1]))
        ops.append(op)
    work = [0] * (len(ops) + 1)
    for i, op in enumerate(ops):
        work[i + 1] = work[i] + (op not in _NOT_WORK)
    intervals = [(start, labels.get(merge, len(ops))) for start, merge in merges]
    loops = []
    for start, end in intervals:
        depth = sum(1 for s, e in intervals if s <= start and end <= e)
        loops.append(Loop(depth=depth, instructions=work[end] - work[start], first_line=start))
    return Counts(total=work[-1], loops=tuple(loops))
