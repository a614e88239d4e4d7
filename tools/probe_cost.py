"""Issue 3's benchmark: texture cells per pixel and cost of zk16 relative to the smooth BRDF on the probe.

Run: .venv/bin/python tools/probe_cost.py [SIZE]   (default 512)
Prints cells per pixel (mean, max) at an isotropic and a 16:1 footprint,
and the shade pass's wall time (ctx.finish-bracketed; the honest timer on
llvmpipe) for zk16 and smooth, interleaved in one run, as a ratio.
"""

import math
import statistics
import sys

from glintview.context import info
from glintview.session import Session
from glintview.timing import timer_for

size = int(sys.argv[1]) if len(sys.argv) > 1 else 512
with Session() as s:
    timer = timer_for(s.ctx)
    s.renderer.timer = timer
    base = s.load_scene("probe")
    print(f"{info(s.ctx).describe()}, {size}x{size}, timer: {timer.kind}")
    # extent 0.7: the footprint sits between two levels (at a power of two it
    # would align with exactly one cell of one level: the cheapest case)
    grazing = {"probe.tilt": math.degrees(math.acos(1 / 16)), "light.elevation": 13.6, "light.azimuth": -90.0}
    cases = {"isotropic, on a level": {"probe.tilt": 0.0},
             "isotropic, between": {"probe.tilt": 0.0, "probe.extent": 0.7},
             "16:1, on a level": grazing,
             "16:1, between": {**grazing, "probe.extent": 0.7}}
    for label, changes in cases.items():
        scene = base.with_values(changes)
        s.renderer.render(scene.with_values({"render.view": "cells"}), None, (size, size))
        cells = s.renderer.read_hdr()[..., 0]
        times = {"zk16": [], "smooth": []}
        for rep in range(7):
            for m in times:
                timer.clear()
                s.renderer.render(scene.with_values({"material.method": m}), None, (size, size))
                timer.collect()
                if rep:  # the first frame compiles and warms up
                    times[m].append(timer.samples["shade"][-1])
        zk, sm = statistics.median(times["zk16"]), statistics.median(times["smooth"])
        print(f"{label:<22} cells/pixel mean {cells.mean():5.1f} max {cells.max():4.0f} | shade zk16 {zk:7.2f} ms, "
              f"smooth {sm:6.2f} ms, ratio {zk / sm:5.1f}x")
