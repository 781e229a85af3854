"""The engine's part of drawing a sketch, timed: projection, fit to the reach, simplify, cut and order
(`writing.sketch.plan_sketch`) for drawings of 2,000 source points on arm4 (issue 35's target: at most
0.2 s).  Usage: python bench/sketch_plan.py [REPEATS]; prints one JSON object on its last line: per
drawing the median seconds, the strokes after simplifying and the pen-up travel."""

from __future__ import annotations

import json
import math
import os
import statistics
import sys
import time

import numpy as np

from armature_rl.core.rig_file import load_rig
from armature_rl.writing.sketch import SketchOptions, plan_sketch

POINTS = 2000


def drawings() -> dict:
    """Three drawings of POINTS source points each, in the thesis frame, some off the board."""
    t = np.linspace(0.0, 2 * math.pi, POINTS, endpoint=False)
    heart = np.column_stack([16 * np.sin(t) ** 3, 13 * np.cos(t) - 5 * np.cos(2 * t) - 2 * np.cos(3 * t)
                             - np.cos(4 * t) - 30, np.full(POINTS, 40.0)])
    spiral_t = np.linspace(0.0, 6 * math.pi, POINTS)
    spiral = np.column_stack([(2 + 1.5 * spiral_t) * np.cos(spiral_t), (2 + 1.5 * spiral_t) * np.sin(spiral_t) - 30,
                              np.full(POINTS, 63.0)])
    rng = np.random.default_rng(0)
    scribbles = []  # wandering lines: each a step of 0.5 turning a little at a time
    for u in np.linspace(-40, 40, 40):
        heading = np.cumsum(rng.normal(0, 0.3, POINTS // 40))
        steps = 0.5 * np.column_stack([np.cos(heading), np.sin(heading), np.zeros(len(heading))])
        scribbles.append((np.cumsum(steps, axis=0) + [u, rng.uniform(-45, -15), 63.0], False))
    return {"heart (1 closed, kept)": [(heart, True)], "spiral (1 open, fitted)": [(spiral * [4, 4, 1], False)],
            "40 scribbles": scribbles}


def main(argv) -> int:
    repeats = int(argv[1]) if len(argv) > 1 else 5
    rig = load_rig("arm4")
    plan_sketch(rig, "warm", drawings()["heart (1 closed, kept)"])  # the atlas and imports, once
    out = {}
    for name, sources in drawings().items():
        times, cpu = [], []
        for _ in range(repeats):
            began, began_cpu = time.perf_counter(), time.process_time()
            layout = plan_sketch(rig, name, sources, SketchOptions())
            times.append(time.perf_counter() - began)
            cpu.append(time.process_time() - began_cpu)
        out[name] = {"source_points": int(sum(len(p) for p, _ in sources)), "seconds": round(statistics.median(times), 4),
                     "cpu_seconds": round(statistics.median(cpu), 4),
                     "strokes": len(layout.letters), "fitted": layout.fitted, "travel": round(layout.travel(), 1)}
        print(f"{name}: {out[name]['seconds'] * 1000:.0f} ms ({out[name]['cpu_seconds'] * 1000:.0f} ms of CPU), "
              f"{out[name]['strokes']} strokes", file=sys.stderr)
    # The machine's load: on a shared machine the wall time is the CPU time times the queue.
    print(json.dumps({"sketch_plan": out, "target_seconds": 0.2, "load_average": list(os.getloadavg())}))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
