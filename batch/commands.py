"""The batch commands that need Blender: draw, bake and render."""

from __future__ import annotations

import argparse
import functools
import json
import sys
import time
from dataclasses import asdict
from pathlib import Path

import bpy

from ..armature_rl import cli as engine_cli
from ..armature_rl import cli_options as engine_cli_options
from ..armature_rl import cli_run as engine_cli_run
from ..armature_rl.common.errors import ArmatureRLError, one_line
from ..armature_rl.drawing.tasks import Task
from ..armature_rl.core.params import LearningParams
from ..armature_rl.files.records import FigureRecord, alphabet_text, check_record_fits, load_alphabet, record_text
from ..armature_rl.files.report import figure_curves, learning_curves_svg, markdown_table, plain_table
from ..armature_rl.core.rig import Rig
from ..armature_rl.core.rig_file import load_rig
from ..armature_rl.common.safe_io import write_text_safely
from ..armature_rl.files.svg import drawing_svg
from ..armature_rl.motion.stage import played_summary
from ..armature_rl.motion.timeline import LaidFigure, lay_out
from ..scene.bake import bake
from ..scene.board import add_guides, build_board
from ..scene.convention import find_rig_object, is_ours, scene_fps, scene_of
from ..scene.export import export_bvh, export_fbx, export_glb, save_blend_copy
from ..scene.render import can_denoise, frame_camera, render_still
from ..scene.rig import build_rig, rig_of_object
from ..scene.sheet import render_sheet, render_video
from ..scene.store import adopt_bake
from .options import (COMMAND, OUTPUT_SUFFIXES, absolute_paths, bake_options, check_numbers, check_outputs,
                      check_room, check_video_figure, figure_path, learned_beside, refuse_chain_rig, still_size,
                      video_size)

def say(text: str) -> None:
    print(text, flush=True)

def _blender_failures(handler):
    """Blender's own failures (bpy.ops raise RuntimeError) end the run with one line and exit 1."""
    @functools.wraps(handler)
    def run(args):
        absolute_paths(args)
        try:
            return handler(args)
        except (NotImplementedError, RecursionError):
            raise  # our own bugs: keep the traceback
        except RuntimeError as error:
            print(f"{COMMAND}: Blender failed: {one_line(str(error))}", file=sys.stderr)
            return engine_cli_options.EXIT_FAILED
    return run

def open_blend(path: str) -> None:
    source = Path(path)
    if not source.is_file():
        raise engine_cli_options.UsageError(f"{source}: no such .blend file")
    try:
        bpy.ops.wm.open_mainfile(filepath=str(source), load_ui=False)
    except RuntimeError as error:
        raise ArmatureRLError(f"{source}: cannot be opened as a .blend ({one_line(str(error))})") from None

def select_records(records: list[dict], names: str | None) -> list[dict]:
    if not names:
        return records
    by_name = {FigureRecord(r).name: r for r in records}
    chosen = []
    for name in (n.strip() for n in names.split(",") if n.strip()):
        if name not in by_name:
            raise engine_cli_options.UsageError(f"figure {name!r} is not in the alphabet; it has {', '.join(by_name)}")
        if any(FigureRecord(r).name == name for r in chosen):
            raise engine_cli_options.UsageError(f"figure {name!r} is named twice in --figures")
        chosen.append(by_name[name])
    return chosen

def load_records(source: str, names: str | None) -> list[dict]:
    records = select_records(load_alphabet(source), names)
    if not records:
        raise engine_cli_options.UsageError(f"{source} holds no figures")
    return records

def rig_of_records(records: list[dict], args: argparse.Namespace) -> Rig:
    """The rig the records were learned on: their rig id, link lengths and grid step.

    --links and --step, when given, take the place of the records' (and a
    rig that does not fit is then refused by `check_records_fit`).
    """
    learned = FigureRecord(records[0]).rig
    links = args.links if args.links is not None else learned.get("links")
    step = args.grid_step if args.grid_step is not None else learned.get("step_deg")
    return load_rig(learned["id"], links=links, step=step)

def check_records_fit(records: list[dict], rig: Rig) -> None:
    for record in records:
        check_record_fits(record, rig)

def shared_settings(records: list[dict]) -> tuple:
    """(LearningParams, seed) the records were all learned with, or (None, None)."""
    settings = {json.dumps([r.get("params"), r.get("seed")], sort_keys=True) for r in records}
    if len(settings) != 1:
        return None, None
    first = FigureRecord(records[0])
    try:
        return LearningParams.from_dict(dict(first.params)), first.seed
    except (ArmatureRLError, TypeError, ValueError):
        return None, None

def say_baked(records: list[FigureRecord], frames: list) -> None:
    """Each figure baked: its actions and frames."""
    for record, (first, last) in zip(records, frames):
        say(f"  {record.name}: {len(record.actions)} actions, frames {first}-{last}")

def laid_figures(scene: bpy.types.Scene, rig: Rig, records: list[dict], args: argparse.Namespace) -> list[LaidFigure]:
    """The records laid out on the timeline by the engine, once, at the scene's frame rate: what the
    board's guides, the keys and the traces are made from (refused before the scene changes)."""
    return lay_out(rig, [FigureRecord(r) for r in records], bake_options(args), fps=scene_fps(scene))

def build_and_bake(scene: bpy.types.Scene, rig: Rig, records: list[dict], args: argparse.Namespace,
                   params=None, seed: int | None = None) -> tuple:
    """A new rig (and its board with the figures' guides) in ``scene``, the records baked onto it:
    (the armature object, what `bake` made)."""
    laid = laid_figures(scene, rig, records, args)
    arm_obj = build_rig(scene, rig)
    build_board(scene, rig, arm_obj, guides=[g for figure in laid for g in figure.guides])
    baked = bake_onto(scene, arm_obj, laid, args, params, seed, replace_all=True)
    return arm_obj, baked

def note_played(laid: list[LaidFigure]) -> None:
    """The played motion's measures in each record's ``metrics.played``, beside the learned path's."""
    for figure in (f for f in laid if f.played is not None and isinstance(f.record.data.get("metrics"), dict)):
        figure.record.data["metrics"]["played"] = played_summary(figure.played)

def bake_onto(scene: bpy.types.Scene, arm_obj: bpy.types.Object, laid: list[LaidFigure],
              args: argparse.Namespace, params=None, seed: int | None = None, replace_all: bool = False):
    """The laid figures baked one after another, with their chalk traces (the panel's bake), and the
    scene left as the panel leaves it: the rig chosen, the alphabet filled, the settings used."""
    options = bake_options(args)
    timing = {"HUMAN": f"a person's timing at {options.speed:g} units/s on average",
              "SPEED": f"the hand at {options.speed:g} units/s"}.get(
                  options.timing, f"{options.frames_per_action} frames per action")
    say(f"baking {len(laid)} figure(s) onto {arm_obj.name!r}, {timing}")
    baked = bake(scene, arm_obj, laid, options)
    note_played(laid)
    records = [figure.record for figure in laid]
    adopt_bake(scene, arm_obj, records, baked.frames, params, seed, options, replace_all)
    say_baked(records, baked.frames)
    if baked.removed_traces:
        say(f"removed the traces of figures no longer baked: {', '.join(baked.removed_traces)}")
    say(f"drew {len(baked.traces)} chalk stroke(s)")
    return baked

_seconds: dict = {}  # the seconds each output of the last `_write`s took, by kind


def render_kind(args) -> str:
    """How the stills are rendered, for the log: the engine, and Cycles's samples."""
    if args.engine != "CYCLES":
        return args.engine
    return f"CYCLES, {args.samples} samples" + (", denoised" if args.denoise and can_denoise() else "")


def _write(kind: str, written: dict, failed: list, write) -> None:
    """Write one output; a failure is told on one line and the other outputs still go.
    ``written`` gets the path; `write_outputs` tells each with the seconds it took."""
    began = time.perf_counter()
    try:
        written[kind] = str(write())
        _seconds[kind] = time.perf_counter() - began
    except (ArmatureRLError, OSError, RuntimeError) as error:
        message = one_line(str(error)) if isinstance(error, RuntimeError) else str(error)
        print(f"{COMMAND}: could not write the {kind}: {message}", file=sys.stderr)
        failed.append(kind)

def keep_learned(args, records: list, option: str, learned: bool = True, redo: bool = True) -> dict:
    """The records on disk before the bake and anything else that may fail (issue 36), so no failure
    loses the learning: to ``option``'s file when given (``json``: one record, ``save_alphabet``: an
    alphabet), else, when they were ``learned`` in this run, beside --blend; the path is told, with how
    to redo what follows on our rig (``redo``: `draw --from`, which a chain has not).  {kind: path}, the
    path None when it could not be written (told on one line)."""
    target = getattr(args, option, None)
    if target is None and not learned:
        return {}
    kind = "json" if option == "json" else "alphabet"
    text = record_text(records[0]) if option == "json" else alphabet_text(records)
    written, failed = {}, []
    _write(kind, written, failed, lambda: write_text_safely(
        target if target is not None else learned_beside(args.blend, args.force), text, args.force))
    if failed:
        return {kind: None}
    hint = f": `draw --from {written[kind]}` redoes the rest without learning" if redo else ""
    say(f"wrote {kind}: {written[kind]}" + (f" (what was learned{hint})" if learned else ""))
    return written


def command_draw(args) -> int:
    check_numbers(args)
    if args.source and (args.alphabet or args.figure_file):
        raise engine_cli_options.UsageError("--from takes the figures from the alphabet file: "
                                    "choose among them with --figures, not --alphabet or --figure-file")
    if args.video_figure and not args.video:
        raise engine_cli_options.UsageError("--video-figure chooses what --video shows: name the video too")
    if args.source and args.curves:
        raise engine_cli_options.UsageError("--curves needs learning in this run, not --from")
    check_outputs(args, {k: OUTPUT_SUFFIXES[k] for k in ("blend", "fbx", "bvh", "glb", "render", "svg", "sheet", "video")},
                  ("report", "report_md", "curves", "save_alphabet"))
    began = time.perf_counter()
    results = []
    if args.source:
        records = load_records(args.source, args.figures)
        rig = rig_of_records(records, args)
        refuse_chain_rig(rig, "draw")
        check_records_fit(records, rig)
        check_video_figure(args, [FigureRecord(r).name for r in records])
        say(f"loaded {len(records)} figure(s) from {args.source}")
    else:
        world, params = engine_cli.learning_setup(args)
        rig = world.rig
        refuse_chain_rig(rig, "draw")
        if rig.board_z is None:
            raise engine_cli_options.UsageError(f"rig {rig.id!r} has no board: draw needs a rig with board_z (arm4)")
        tasks = [Task(figure) for figure in engine_cli_options.figures_from_args(args)]
        check_video_figure(args, [task.figure.name for task in tasks])
        check_room(args, [figure_path(task.figure, rig.board_z) for task in tasks])
        records, results = engine_cli_run.run_learning(world, tasks, params, args.seed)
    learned_seconds = time.perf_counter() - began
    print(plain_table(records), end="", flush=True)
    kept = keep_learned(args, records, "save_alphabet", learned=not args.source)

    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    say("building the rig and the board")
    if args.source:  # the settings the records were learned with, when they share them
        params, seed = shared_settings(records)
    else:
        seed = args.seed
    arm_obj, baked = build_and_bake(scene, rig, records, args, params, seed)
    return write_outputs(args, scene, arm_obj, rig, records, baked.frames, results, began, learned_seconds, "draw",
                         kept=kept)

def write_outputs(args, scene, arm_obj, rig: Rig, records: list[dict], frames: list, results: list,
                  began: float, learned_seconds: float, command: str, camera=None, kept: dict | None = None) -> int:
    """Frame the camera and write every output the options name (`draw`, `write`, and both with
    --chain): a failed one is told and the others still go; the exit status as `finish` gives it,
    or failed.  ``camera``: on a user's chain, the camera its renders go through
    (`chain_view.chain_camera`); on our rig, ours, framed for each render's size.  ``kept``: what
    `keep_learned` wrote before the bake ({kind: path}, None where it failed)."""
    kept = kept or {}
    if rig.chain is None:
        frame_camera(scene, arm_obj, rig)
    scene.frame_set(scene.frame_end)

    written, failed = {}, [kind for kind, path in kept.items() if path is None]
    names = [FigureRecord(r).name for r in records]
    _seconds.clear()
    _write("blend", written, failed, lambda: save_blend_copy(args.blend, force=args.force))
    if args.fbx:
        _write("fbx", written, failed, lambda: export_fbx(args.fbx, arm_obj, force=args.force, takes=args.fbx_takes))
    if getattr(args, 'bvh', None):
        _write("bvh", written, failed, lambda: export_bvh(args.bvh, arm_obj, force=args.force))
    if args.glb:
        _write("glb", written, failed, lambda: export_glb(args.glb, arm_obj, force=args.force))
    width, height = still_size(args)
    if args.render:
        say(f"rendering {args.render} ({render_kind(args)}, {width}x{height})")
        _write("render", written, failed, lambda: render_still(
            scene, args.render, width, height, frame=scene.frame_end, engine=args.engine,
            samples=args.samples, arm_obj=arm_obj, force=args.force, camera=camera, denoise=args.denoise))
    if args.sheet:
        say(f"rendering the contact sheet {args.sheet} ({render_kind(args)}, tiles of "
            f"{width // 3}x{height // 3})")
        tiles = [(name, last) for name, (_first, last) in zip(names, frames)]
        _write("sheet", written, failed, lambda: render_sheet(
            scene, args.sheet, arm_obj, rig, tiles, (width // 3, height // 3), engine=args.engine,
            samples=args.samples, force=args.force, camera=camera, denoise=args.denoise))
    if args.video:
        say(f"rendering the video {args.video} (Workbench, {'x'.join(map(str, video_size(args)))})")
        span = dict(zip(names, frames)).get(getattr(args, 'video_figure', None)) \
            if getattr(args, 'video_figure', None) else None
        _write("video", written, failed, lambda: render_video(
            scene, args.video, arm_obj, *video_size(args), frame_step=args.video_step, frames=span, force=args.force,
            camera=camera))
    if args.svg:
        _write("svg", written, failed, lambda: write_text_safely(args.svg, drawing_svg(records, rig), args.force))
    if getattr(args, 'report_md', None):
        table = "# Armature RL: the learned alphabet\n\n" + markdown_table(records)
        _write("report_md", written, failed, lambda: write_text_safely(args.report_md, table, args.force))
    if getattr(args, 'curves', None):
        _write("curves", written, failed, lambda: write_text_safely(
            args.curves, learning_curves_svg(figure_curves(results)), args.force))
    if getattr(args, 'report', None):
        report = {
            "command": command,
            "rig": rig.summary(),
            "bake": asdict(bake_options(args)),
            "frame_end": scene.frame_end,
            "learning_seconds": round(learned_seconds, 4),
            "total_seconds": round(time.perf_counter() - began, 4),
            "outputs": {**{kind: path for kind, path in kept.items() if path is not None}, **written},
            "failed_outputs": list(failed),
            "figures": records,
        }
        _write("report", written, failed, lambda: write_text_safely(
            args.report, json.dumps(report, indent=1) + "\n", args.force))
    for kind, path in written.items():
        say(f"wrote {kind}: {path}" + (f" ({_seconds[kind]:.1f} s)" if _seconds.get(kind, 0) >= 0.05 else ""))
    status = engine_cli_run.finish(records)
    return engine_cli_options.EXIT_FAILED if failed else status

def command_bake(args) -> int:
    check_numbers(args)
    check_outputs(args, {k: OUTPUT_SUFFIXES[k] for k in ("out", "bvh")})
    records = load_records(args.source, args.figures)
    open_blend(args.blend)
    try:
        arm_obj = find_rig_object(None, args.rig_object, hint="choose one with --rig-object")
    except ArmatureRLError as error:
        raise ArmatureRLError(f"{args.blend}: {error}") from None
    rig = rig_of_object(arm_obj)
    check_records_fit(records, rig)
    scene = scene_of(arm_obj)
    laid = laid_figures(scene, rig, records, args)
    if any(is_ours(child, "board") for child in arm_obj.children):
        add_guides(scene, rig, arm_obj, [g for figure in laid for g in figure.guides])
    params, seed = shared_settings(records)
    bake_onto(scene, arm_obj, laid, args, params, seed)
    path = save_blend_copy(args.out, force=args.force)
    say(f"wrote blend: {path}")
    if args.bvh:
        say(f"wrote bvh: {export_bvh(args.bvh, arm_obj, force=args.force)}")
    return engine_cli_run.finish(records)

def command_render(args) -> int:
    check_numbers(args)
    check_outputs(args, {"out": OUTPUT_SUFFIXES["render"]})
    open_blend(args.blend)
    scene = bpy.context.scene
    try:
        arm_obj = find_rig_object(scene, several="first")
    except ArmatureRLError as error:
        raise ArmatureRLError(f"{args.blend}: {error}") from None
    frame = args.frame if args.frame is not None else scene.frame_end
    say(f"rendering {args.out} at frame {frame} ({render_kind(args)}, {args.width}x{args.height})")
    path = render_still(scene, args.out, args.width, args.height, frame=frame, engine=args.engine,
                                    samples=args.samples, arm_obj=arm_obj, force=args.force, denoise=args.denoise)
    say(f"wrote render: {path}")
    return engine_cli_options.EXIT_OK
