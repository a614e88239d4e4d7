"""Static instruction counts of each method's shading program (SPIR-V via glslang, optimised).

The talk's figure for comparison: 412 static instructions, 204 of them in
the loop that runs once per texture cell.
"""

from glintview import instructions, paths
from glintview.programs import method_define
from glintview.registry import catalog as make_catalog

NAME = "instructions"
HELP = "static instruction counts of the shading programs (needs glslang-tools, spirv-tools)"


def configure(p):
    p.add_argument("--method", action="append", help="method(s) to count (default: all)")


def run(args) -> int:
    cat = make_catalog(paths.shaders_root())
    methods = args.method or cat.method_names
    for m in methods:
        cat.check_method(m, "--method")
    print(f"{'method':<10} {'static (main)':>14} {'per-cell loop':>14} {'loops':>6}")
    for m in methods:
        c = instructions.count(paths.shaders_root(), "shade.frag", method_define(cat, m))
        print(f"{m:<10} {c.total:>14} {c.per_cell():>14} {len(c.loops):>6}")
    print("SPIR-V (glslangValidator -G, spirv-opt -O: every function inlined into main); "
          "the talk: 412 static, 204 per cell (NVIDIA GTX 980 ISA)")
    return 0
