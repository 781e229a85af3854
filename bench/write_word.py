"""Writing a word, learned and baked, timed: the writing issue's target ("HELLO WORLD" on two
lines learned and baked in at most 10 s on 2 cores, goal 3 s).

Run by bench/run.py in its own process with the bpy module (BLENDER_USER_RESOURCES in a temporary
folder).  Usage: python bench/write_word.py TEXT; prints one JSON object on its last line: the
learning's and the bake's seconds (cold: the first text this process learns), the text's metrics
and the peak resident memory.  The bake is the batch command's: `scene.bake.bake` with the chalk
traces onto a fresh rig, at the default timing.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from bpy_setup import run_measured

ROOT = Path(__file__).resolve().parents[1]


def peak_rss_bytes() -> int:
    with open("/proc/self/status", encoding="ascii") as stream:
        for line in stream:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
    return 0


def measure(ext, text: str) -> dict:
    """``text`` learned cold and baked: the seconds of each stage, the metrics and the memory."""
    import bpy

    engine, scene_of = ext.engine, ext.scene
    baseline = peak_rss_bytes()
    began = time.perf_counter()
    params = engine("params").load_params("fine")
    rig = engine("rig_file").load_rig("arm4", step=params.grid_step)
    writing = engine("text_job")
    options = writing.TextOptions()
    layout = writing.plan_text(rig, text, options)
    planned = time.perf_counter()
    result = writing.write_text(engine("world").GridWorld(rig), layout, params, 0, options)
    record = engine("text_record").writing_record(result)
    learned = time.perf_counter()
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    obj = scene_of("rig").build_rig(scene, rig)
    timeline = engine("timeline")
    laid = timeline.lay_out(rig, [engine("records").FigureRecord(record)], timeline.BakeOptions())
    scene_of("board").build_board(scene, rig, obj, guides=laid[0].guides)
    baked = scene_of("bake").bake(scene, obj, laid, timeline.BakeOptions())
    done = time.perf_counter()
    drawing = record["metrics"]["drawing"]
    return {
        "text": text, "lines": list(layout.lines), "letters": len(layout.letters),
        "plan_seconds": planned - began, "learn_seconds": learned - planned, "bake_seconds": done - learned,
        "total_seconds": done - began, "complete": record["metrics"]["complete"],
        "actions": len(record["actions"]), "frames": baked.frames[0][1] - baked.frames[0][0],
        "strokes_drawn": len(baked.traces), "strokes": sum(len(letter.strokes) for letter in layout.letters),
        "reused_segments": record["metrics"]["reused_segments"], "segments": len(record["segments"]),
        "drawing": drawing, "baseline_rss_bytes": baseline, "peak_rss_bytes": peak_rss_bytes()}


def main(argv) -> int:
    text = argv[1] if len(argv) > 1 else "HELLO WORLD"
    return run_measured(lambda ext: measure(ext, text))


if __name__ == "__main__":
    sys.exit(main(sys.argv))
