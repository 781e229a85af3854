"""``write``: learn a text (pen up between strokes), bake it onto a new rig and write the outputs."""

from __future__ import annotations

import time

import bpy

from ..armature_rl import cli as engine_cli
from ..armature_rl.records import record_text
from ..armature_rl.report import plain_table
from ..armature_rl.safe_io import write_text_safely
from .commands import _blender_failures, _write, build_and_bake, say, write_outputs
from .options import OUTPUT_SUFFIXES, add_output_options, add_scene_options, check_numbers, check_outputs


def extend(commands) -> None:
    write = commands.add_parser("write", help="learn to write a text on the board, bake it, save, export")
    engine_cli.add_text_options(write)
    engine_cli.add_learning_options(write)
    write.add_argument("--blend", required=True, help="the .blend to write")
    write.add_argument("--json", help="write the text's record (its pen state per pose) as JSON")
    write.add_argument("--report", help="write a JSON report (settings, the record, outputs)")
    add_scene_options(write)
    add_output_options(write)
    write.set_defaults(handler=_blender_failures(command_write))


def command_write(args) -> int:
    check_numbers(args)
    check_outputs(args, {k: OUTPUT_SUFFIXES[k] for k in ("blend", "fbx", "glb", "render", "svg", "sheet", "video")},
                  ("json", "report"))
    began = time.perf_counter()
    world, params = engine_cli.learning_setup(args)
    if world.rig.board_z is None:
        raise engine_cli.UsageError(f"rig {world.rig.id!r} has no board: write needs a rig with board_z (arm4)")
    text, options = engine_cli.text_setup(args)
    record = engine_cli.run_writing(world, text, options, params, args.seed)
    learned_seconds = time.perf_counter() - began
    print(plain_table([record]) + engine_cli.letters_table(record), end="", flush=True)

    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    say("building the rig and the board")
    arm_obj, baked = build_and_bake(scene, world.rig, [record], args, params, args.seed)
    status = write_outputs(args, scene, arm_obj, world.rig, [record], baked.frames, [], began, learned_seconds,
                           "write")
    if args.json:
        written, failed = {}, []
        _write("json", written, failed, lambda: write_text_safely(args.json, record_text(record), args.force))
        if failed:
            return engine_cli.EXIT_FAILED
        say(f"wrote json: {written['json']}")
    return status
