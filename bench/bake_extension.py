"""The extension's own bake, timed in the bpy module: is it linear in the animation's length?

Run by bench/run.py in its own process with BLENDER_USER_RESOURCES set to a
temporary folder.  Usage: python bench/bake_extension.py FRAMES [FRAMES ...];
prints one JSON object on its last line of stdout.

For each length, a record of a random walk of one-joint moves on arm4 (every
move inside the joint ranges) is baked by `scene.bake.bake` with its chalk
traces, at 6 frames per action, onto a fresh rig; the median of 3 bakes.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

from bpy_setup import run_measured

ROOT = Path(__file__).resolve().parents[1]
FRAMES_PER_ACTION = 6


def walk(rig, count: int, seed: int = 0) -> str:
    """A string of ``count`` moves that never pushes a joint past its range."""
    import numpy as np

    rng = np.random.default_rng(seed)
    index = [joint.count // 2 for joint in rig.joints]
    digits = []
    for _ in range(count):
        while True:
            action = int(rng.integers(2 * len(index)))
            joint, direction = action // 2, 1 if action % 2 == 0 else -1
            if 0 <= index[joint] + direction < rig.joints[joint].count:
                index[joint] += direction
                digits.append("0123456789"[action])
                break
    return "".join(digits)


def measure(ext, lengths: list) -> dict:
    """A random walk of each length baked 3 times onto a fresh rig: the median seconds, and the ratios."""
    import bpy

    bake = ext.scene("bake")
    timeline = ext.engine("timeline")
    scene_rig = ext.scene("rig")
    engine_rig = ext.engine("rig_file")
    rig = engine_rig.load_rig("arm4")
    options = timeline.BakeOptions(timing="FRAMES", frames_per_action=FRAMES_PER_ACTION)
    results = []
    for frames in lengths:
        actions = walk(rig, max(frames // FRAMES_PER_ACTION, 1))
        start = [j.minimum + j.step * (j.count // 2) for j in rig.joints]
        record = {"figure": {"name": "walk", "vertices": [[0, 0, 63], [0, 0, 63]]}, "actions": actions,
                  "start_pose": start, "segments": [{"actions": actions}], "rig": rig.summary(),
                  "params": {"contact": 1.0}, "seed": 0}
        seconds = []
        for _ in range(3):
            bpy.ops.wm.read_homefile(use_empty=True)
            scene = bpy.context.scene
            obj = scene_rig.build_rig(scene, rig)
            began = time.perf_counter()
            laid = timeline.lay_out(rig, [ext.engine("records").FigureRecord(record)], options)
            baked = bake.bake(scene, obj, laid, options)
            seconds.append(time.perf_counter() - began)
        results.append({"frames": baked.frames[0][1] - baked.frames[0][0], "actions": len(actions),
                        "strokes": len(baked.traces), "seconds_median": statistics.median(seconds)})
    ratio = results[-1]["seconds_median"] / results[0]["seconds_median"] if len(results) > 1 else None
    return {"bakes": results, "ratio": ratio,
            "length_ratio": results[-1]["frames"] / results[0]["frames"] if len(results) > 1 else None}


def main(argv) -> int:
    return run_measured(lambda ext: measure(ext, [int(a) for a in argv[1:]] or [4000, 24000]))


if __name__ == "__main__":
    sys.exit(main(sys.argv))
