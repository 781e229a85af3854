"""Motion that reads as human (issue 23), measured on what Blender plays: the fine circle, the fine
alphabet and "HELLO WORLD", each baked with the default (HUMAN) timing and with the constant speed.

Run by bench/run.py (`--only motion`) in its own process with the bpy module.  Usage: python
bench/motion_bpy.py [all|quick|smoke] (quick, for `--quick`: the circle learned alone and "HI";
smoke, for `--smoke`: the quarter circle alone and "J", the harness alone); prints one
JSON object on its last line.  The tip is Blender's evaluated hand
at SAMPLES_PER_FRAME sub-frames per frame (`scene.frame_set` with a subframe); speed and curvature
are `armature_rl.motion.timing.sampled_motion`'s: the progress along the path smoothed over 3 units, from a
frame to the next, and that path's curvature.  Chalk is where the tip touches the board with the pen
down, as the traces draw it.
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import sys
import time
from pathlib import Path

import numpy as np

from bpy_setup import run_measured

ROOT = Path(__file__).resolve().parents[1]
SAMPLES_PER_FRAME = 8  # and at every key's frame, where the played path's corners are
# Each setting's figures learned (None: the whole alphabet, measured one by one and together) and text.
# The smoke's text is one curved letter: a straight stroke alone (an "I") has no curvature to fit.
CASES = {"all": (None, "HELLO WORLD"), "quick": (["circle"], "HI"), "smoke": (["quartercircle"], "J")}


def measured(ext, mode: str) -> dict:
    """Each case of ``mode`` learned, then measured as Blender plays it (`measure`)."""
    import bpy

    engine, scene_of = ext.engine, ext.scene
    if mode not in CASES:
        raise SystemExit(f"motion_bpy.py: unknown setting {mode!r} (one of {', '.join(CASES)})")
    figure_names, text = CASES[mode]
    params = engine("params").load_params("fine")
    rig = engine("rig_file").load_rig("arm4", step=params.grid_step)
    names = figure_names or engine("figures").THESIS_FIGURES
    job = engine("job").LearningJob(engine("world").GridWorld(rig),
                                    [engine("tasks").Task(engine("figures").load_figure(n)) for n in names],
                                    params, seed=0)
    job.run()
    alphabet = [engine("records").figure_record(result, rig) for result in job.results]
    writing = engine("text_job")
    options = writing.TextOptions()
    layout = writing.plan_text(rig, text, options)
    word = engine("text_record").writing_record(
        writing.write_text(engine("world").GridWorld(rig), layout, params, 0, options))
    first = names[0]  # the circle, or the smoke's quarter circle: one figure alone
    cases = {first: [r for r in alphabet if r["figure"]["name"] == first],
             **({} if figure_names else {"alphabet": alphabet}), text: [word]}
    result = {name: measure(bpy, engine, scene_of, rig, records) for name, records in cases.items()}
    if mode == "all":
        result["ARM (metarig)"] = {"played": metarig_played(ext, "ARM")}
    return result


def metarig_played(ext, text: str) -> dict:
    """``text`` written on a Rigify metarig's right arm (``write --chain``, fine) on a board turned about
    the vertical, then `played_measures` of its bake as Blender plays it."""
    import math
    import tempfile

    import addon_utils
    import bpy

    addon_utils.enable("rigify", default_set=True)
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.object.armature_human_metarig_add()
    name = bpy.context.active_object.name
    head = bpy.context.active_object.matrix_world @ bpy.context.active_object.pose.bones["upper_arm.R"].head
    bpy.ops.mesh.primitive_plane_add(size=0.7, location=(head.x - 0.05, head.y - 0.3, head.z - 0.1),
                                     rotation=(math.radians(70), math.radians(-25), math.radians(-15)))
    bpy.context.active_object.name = "Board"
    with tempfile.TemporaryDirectory() as folder:
        scene_path, out, record = (str(Path(folder) / f) for f in ("metarig.blend", "out.blend", "text.json"))
        bpy.ops.wm.save_as_mainfile(filepath=scene_path)
        importlib.import_module(f"{ext.module}.batch").main(
            ["write", text, "--open", scene_path, "--armature", name, "--chain", "upper_arm.R:hand.R",
             "--board", "Board", "--seed", "0", "--blend", out, "--json", record])
        bpy.ops.wm.open_mainfile(filepath=out)
        obj = bpy.data.objects[name]
        records = [json.loads(Path(record).read_text())]
    rig = ext.scene("rig").rig_of_object(obj)
    return {**played_measures(bpy, ext.engine, ext.scene, rig, records, obj=obj),
            "complete": bool(records[0]["metrics"]["complete"])}


def main() -> int:
    return run_measured(lambda ext: measured(ext, sys.argv[1] if len(sys.argv) > 1 else "all"))


def play(bpy, engine, scene_of, rig, records, timing: str, interpolation: str = "LINEAR",
         key_tolerance: float | None = None) -> list:
    """Bake ``records`` with ``timing`` onto a fresh rig; per figure, what Blender plays, sampled
    `SAMPLES_PER_FRAME` times a frame and at every key (so the samples hold every corner of the played
    path whatever the timing)."""
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    obj = scene_of("rig").build_rig(scene, rig)
    timeline = engine("timeline")
    # Issue 23's measures are of the learned poses' timing (`played_measures` has the smooth motion's).
    options = timeline.BakeOptions(motion="LEARNED", timing=timing, interpolation=interpolation, traces=False)
    if key_tolerance is not None:
        options = dataclasses.replace(options, key_tolerance=key_tolerance)
    fps = scene.render.fps / scene.render.fps_base
    laid = timeline.lay_out(rig, [engine("records").FigureRecord(r) for r in records], options, fps=fps)
    baked = scene_of("bake").bake(scene, obj, laid, options)
    played = []
    for figure, action in zip(laid, baked.actions):
        times = np.linspace(figure.first, figure.last, int((figure.last - figure.first) * SAMPLES_PER_FRAME) + 1)
        times = np.union1d(times, [t for t in _key_frames(action) if figure.first <= t <= figure.last])
        tip = _tip_at(scene, scene_of, obj, times)
        drawing = engine("chalk")
        contact = figure.contact
        pen = figure.pen_down_at(times)
        down = np.ones(len(times), dtype=bool) if pen is None else pen
        # The chalk at the same places along the path whatever the timing: every learned pose's frame
        # and 3 more inside each move (`key_fit.chalk_times`), where the bake's fit judges it too.
        chalk_times = engine("key_fit").chalk_times(figure.keys()[0])
        chalk_tip = _tip_at(scene, scene_of, obj, chalk_times)
        chalk_pen = figure.pen_down_at(chalk_times)
        chalk_down = np.ones(len(chalk_times), dtype=bool) if chalk_pen is None else chalk_pen
        curves = _curves(action)
        keys = sum(len(curve.keyframe_points) for curve in curves)
        seconds = (figure.last - figure.first) / fps
        played.append({"times": times, "tip": tip, "down": down, "touch": drawing.pen_mask(tip, rig.board_z, contact),
                       "chalk_tip": chalk_tip, "chalk_down": chalk_down,
                       "chalk_touch": drawing.pen_mask(chalk_tip, rig.board_z, contact),
                       "keys_per_second_per_joint": keys / len(curves) / seconds, "seconds": seconds})
    return played


def _tip_at(scene, scene_of, obj, times: np.ndarray, rig=None) -> np.ndarray:
    """Blender's evaluated hand at each of ``times`` (fractional frames); a chain's end effector when
    ``rig`` is a chain's."""
    tip = []
    for frame in times:
        whole = int(np.floor(frame))
        scene.frame_set(whole, subframe=float(frame - whole))
        if rig is not None and rig.chain is not None:
            tip.append(scene_of("chain_posing").evaluated_end(obj, rig, bpy_depsgraph(obj)))
        else:
            tip.append(scene_of("rig").evaluated_hand(obj))
    return np.array(tip)


def bpy_depsgraph(obj):
    import bpy
    return bpy.context.evaluated_depsgraph_get()


def _key_frames(action) -> np.ndarray:
    return np.unique(np.round(np.concatenate([key_frames(curve) for curve in _curves(action)]), 6))


def _curves(action) -> list:
    if hasattr(action, "layers") and len(action.layers):
        return [c for strip in action.layers[0].strips for bag in strip.channelbags for c in bag.fcurves]
    return list(action.fcurves)


def played_measures(bpy, engine, scene_of, rig, records, obj=None) -> dict:
    """Issue 34's measures (`motion.played.played_metrics`) of the default (smooth) bake as Blender plays
    it: the tip once a frame at the scene's rate through Blender's evaluation (frame_set, the last
    bone's tail), the pen as laid out, the keys as the action holds them; and the engine's own
    (``stage``) and the learned path's (``learned``: the LEARNED bake played likewise) beside them.
    ``obj``: a user's chain already in the scene (its rig ``rig``), else a fresh arm."""
    if obj is None:
        bpy.ops.wm.read_homefile(use_empty=True)
        obj = scene_of("rig").build_rig(bpy.context.scene, rig)
    scene = bpy.context.scene
    timeline, played = engine("timeline"), engine("motion.played")
    fps = scene.render.fps / scene.render.fps_base
    result = {}
    for motion in ("SMOOTH", "LEARNED"):
        options = timeline.BakeOptions(motion=motion, traces=False)
        began = time.perf_counter()
        laid = timeline.lay_out(rig, [engine("records").FigureRecord(r) for r in records], options, fps=fps)
        baked = scene_of("bake").bake(scene, obj, laid, options)
        seconds = time.perf_counter() - began
        rows = []
        for figure, action in zip(laid, baked.actions):
            frames = np.arange(figure.first, figure.last + 1, dtype=float)
            tip = _tip_at(scene, scene_of, obj, frames, rig)
            pen = figure.pen_down_at(frames)
            pen = np.ones(len(frames), dtype=bool) if pen is None else pen
            keys = [key_frames(curve) for curve in _curves(action)]
            metrics = played.played_metrics(tip, pen, figure.ideal or (), float(rig.board_z), rig.unit,
                                            figure.contact, fps, keys).to_dict()
            rows.append({**metrics, "bake_seconds": seconds, "frames": len(frames),
                         **({"stage": figure.played.metrics.to_dict(), "contact_kept": figure.played.contact.kept}
                            if figure.played is not None else {})})
        result[motion.lower()] = rows[0] if len(rows) == 1 else rows
    return result


def key_frames(curve) -> np.ndarray:
    co = np.empty(2 * len(curve.keyframe_points), dtype=np.float32)
    curve.keyframe_points.foreach_get("co", co)
    return co[0::2].astype(float)


def measure(bpy, engine, scene_of, rig, records) -> dict:
    timing = engine("timing")
    human = play(bpy, engine, scene_of, rig, records, "HUMAN")
    constant = play(bpy, engine, scene_of, rig, records, "SPEED")
    bezier = play(bpy, engine, scene_of, rig, records, "HUMAN", "BEZIER")
    staircase = play(bpy, engine, scene_of, rig, records, "SPEED", key_tolerance=0.0)  # the bake before the fit
    speeds, curvatures, steadies, moving, jerk = [], [], [], [], []
    for figure in human:
        runs = engine("chalk").contact_runs(figure["down"])
        ups = engine("chalk").contact_runs(~figure["down"])
        for begin, end in runs:
            if end - begin < 8:
                continue
            speed, curvature, steady = timing.sampled_motion(figure["times"][begin:end + 1], figure["tip"][begin:end + 1])
            speeds.append(speed), curvatures.append(curvature), steadies.append(steady)
            moving.append(speed[steady])
        for begin, end in ups:
            if end - begin < 8:
                continue
            speed, _curvature, _steady = timing.sampled_motion(figure["times"][begin:end + 1], figure["tip"][begin:end + 1])
            jerk.append(timing.minimum_jerk_r2(figure["times"][begin:end + 1], speed))
            moving.append(speed[speed > timing.RESTING * np.median(speed)])
    fit = timing.power_law_fit(np.concatenate(speeds), np.concatenate(curvatures), np.concatenate(steadies))
    fit_curved = timing.power_law_fit(np.concatenate(speeds), np.concatenate(curvatures), np.concatenate(steadies),
                                      least_curvature=0.02)
    every = np.concatenate(moving)
    chalk_change, contact, chalk_pairs, staircase_change = [], [], [], []
    for record, a, b, c in zip(records, human, constant, staircase):
        ideal = _ideal(engine, record)
        ma, mb, mc = (_chalk_metrics(engine, x, ideal) for x in (a, b, c))
        chalk_change.append(max(abs(x - y) for x, y in zip(ma, mb)))
        staircase_change.append(max(abs(x - y) for x, y in zip(ma, mc)))
        chalk_pairs.append((ma, mb, mc))
        contact.append(max(abs(_contact(a) - _contact(b)), abs(_contact(a) - _contact(c))))
    return {
        "exponent": fit.exponent, "r2": fit.r2, "samples": fit.samples, "left_out": fit.left_out,
        "exponent_curved": fit_curved.exponent, "r2_curved": fit_curved.r2,
        "pen_up_moves": len(jerk), "pen_up_r2_min": min(jerk) if jerk else None,
        "pen_up_r2_median": float(np.median(jerk)) if jerk else None,
        "max_over_mean_speed": float(every.max() / every.mean()),
        "keys_per_second_per_joint": float(np.mean([f["keys_per_second_per_joint"] for f in human])),
        "keys_per_second_per_joint_bezier": float(np.mean([f["keys_per_second_per_joint"] for f in bezier])),
        "keys_per_second_per_joint_constant": float(np.mean([f["keys_per_second_per_joint"] for f in constant])),
        "seconds": sum(f["seconds"] for f in human), "seconds_constant": sum(f["seconds"] for f in constant),
        "keys_per_second_per_joint_staircase": float(np.mean([f["keys_per_second_per_joint"] for f in staircase])),
        "chalk_gap_max": max(chalk_change), "chalk_gap_staircase_max": max(staircase_change),
        "chalk_metrics": chalk_pairs, "contact_share_change_max": max(contact),
        "played": played_measures(bpy, engine, scene_of, rig, records),
    }


def _contact(figure: dict) -> float:
    return float(np.mean(figure["chalk_touch"][figure["chalk_down"]]))


def _ideal(engine, record: dict) -> list:
    """The ideal figure as polylines in the board plane: a figure's true outline, a text's strokes."""
    if record.get("letters"):
        return [np.asarray(stroke, dtype=float)[:, :2] for letter in record["letters"] for stroke in letter["strokes"]]
    return [engine("figures").figure_from_dict(record["figure"]["definition"]).outline()[:, :2]]


def _chalk_metrics(engine, figure: dict, ideal: list) -> tuple:
    """(chalk to figure max, chalk to figure mean, figure to chalk max) of a played figure."""
    distances = engine("chalk").distances_to_segments
    chalk = figure["chalk_down"] & figure["chalk_touch"]
    both = chalk[:-1] & chalk[1:]
    planar = figure["chalk_tip"][:, :2]
    starts = np.concatenate([line[:-1] for line in ideal])
    ends = np.concatenate([line[1:] for line in ideal])
    to_figure = distances(planar[chalk], starts, ends)
    dense = np.concatenate([engine("figures").densify(line, 0.25) for line in ideal])
    to_chalk = distances(dense, planar[:-1][both], planar[1:][both])
    return float(to_figure.max()), float(to_figure.mean()), float(to_chalk.max())


if __name__ == "__main__":
    sys.exit(main())
