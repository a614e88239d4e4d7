"""Preprocess, compile and link every program and variant; report errors as file:line.

Where glslangValidator (Debian: glslang-tools) is installed, every stage is
also validated by it, a second GLSL front end that checks against the
specification rather than one driver's leniency.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
from pathlib import Path

from glintview import context, paths
from glintview.glsl.errors import ShaderError
from glintview.glsl.library import ShaderLibrary
from glintview.glsl.preprocess import display, preprocess
from glintview.methods import METHOD_DIR
from glintview.programs import all_programs
from glintview.registry import catalog as make_catalog

NAME = "check"
HELP = "compile every program and variant; print file:line errors"

_GLSLANG_LINE = re.compile(r"^(ERROR|WARNING): 0:(\d+): (.*)$")


def configure(p):
    p.add_argument("--shaders", type=Path, help="shader tree to check (default: the project's shaders/)")
    p.add_argument("--no-glslang", action="store_true", help="skip glslangValidator even if installed")


def glslang_errors(root: Path, spec) -> list[str]:
    """glslangValidator's errors for both stages, mapped to file:line."""
    exe = shutil.which("glslangValidator")
    if exe is None:
        return []
    out = []
    for rel, stage in ((spec.vertex, "vert"), (spec.fragment, "frag")):
        src = preprocess(root, rel, spec.defines if stage == "frag" else {})
        with tempfile.NamedTemporaryFile("w", suffix=f".{stage}", delete=False) as f:
            f.write(src.text)
            tmp = f.name
        try:
            res = subprocess.run([exe, tmp], capture_output=True, text=True, timeout=60)
        finally:
            Path(tmp).unlink(missing_ok=True)
        if res.returncode == 0:
            continue
        for line in (res.stdout + res.stderr).splitlines():
            m = _GLSLANG_LINE.match(line.strip())
            if m and m.group(1) == "ERROR":
                f_rel, n = src.locate(int(m.group(2)))
                out.append(f"{display(root, f_rel)}:{n}: error: {m.group(3)} (glslangValidator)")
    return out


def run(args) -> int:
    root = (args.shaders or paths.shaders_root()).resolve()
    catalog = make_catalog(root)
    ctx = context.headless()
    library = ShaderLibrary(ctx, root)
    failures = 0
    try:
        for spec in all_programs(catalog):
            try:
                errors = library.check(spec.vertex, spec.fragment, spec.defines)
            except ShaderError as e:
                errors = [str(e)]
            if not errors and not args.no_glslang:
                errors = glslang_errors(root, spec)
            status = "ok" if not errors else "FAILED"
            print(f"{status:>6}  {spec.label()}")
            for e in errors:
                for line in str(e).splitlines():
                    print(f"        {line}")
            failures += bool(errors)
    finally:
        library.release()
        ctx.release()
    for name, error in catalog.broken.items():  # left out of the programs above: say so here too
        print(f"{'FAILED':>6}  {display(root, f'{METHOD_DIR}/{name}.glsl')} (method declarations; not compiled)")
        print(f"        {error}")
    validator = "with glslangValidator" if shutil.which("glslangValidator") and not args.no_glslang else "driver only"
    total = len(all_programs(catalog))
    broken = f"; {len(catalog.broken)} method file(s) left out" if catalog.broken else ""
    print(f"{total - failures} of {total} programs compile ({validator}){broken}")
    return 1 if failures or catalog.broken else 0
