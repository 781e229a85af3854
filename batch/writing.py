"""``write``: learn a text (pen up between strokes), bake it onto a new rig, or with ``--chain`` onto
a user's bone chain, and write the outputs.

    blender --background --command armature_rl write TEXT --open SCENE.blend --armature OBJECT \\
        --chain FIRST:LAST [--end-effector X] [--board OBJECT] [--letter-height H] --blend OUT.blend

On a chain the text is laid out on the chain's board (the user's plane, or ours in front of the
shoulder), centred where ``draw --chain`` centres figures (the board object's origin) unless
--centre-across / --centre-up say otherwise (in the chain's task frame, 0 in front of the
shoulder), reading correctly from the shoulder's side of the board, where our camera looks.
"""

from __future__ import annotations

import time

import bpy

from ..armature_rl import cli as engine_cli
from ..armature_rl import cli_options as engine_cli_options
from ..armature_rl import cli_write as engine_cli_write
from ..armature_rl.files.report import plain_table
from ..armature_rl.writing.text_job import TEXT_SPECS, plan_text
from ..scene.convention import scene_fps, scene_of
from ..scene.user_chain import text_centre
from .chain import add_chain_options, add_constraints_option, bake_on_chain, check_chain_command, open_chain
from .commands import _blender_failures, build_and_bake, keep_learned, say, write_outputs
from .options import (OUTPUT_SUFFIXES, add_output_options, add_scene_options, check_numbers, check_outputs,
                      check_room, refuse_chain_rig, text_path)

CENTRE = ("centre_u", "centre_v")  # the text options whose default depends on the board (a chain's centre)
TEXT_OUTPUTS = ("json", "report")


def extend(commands) -> None:
    write = commands.add_parser("write", help="learn to write a text on the board, bake it, save, export")
    engine_cli_write.add_text_options(write)
    engine_cli.add_learning_options(write)
    write.add_argument("--blend", required=True, help="the .blend to write")
    write.add_argument("--json", help="write the text's record (its pen state per pose) as JSON")
    write.add_argument("--report", help="write a JSON report (settings, the record, outputs)")
    add_scene_options(write)
    add_output_options(write)
    add_chain_options(write, required=False)  # --open, --armature, --chain...: write on a user's bone chain
    add_constraints_option(write)
    for action in write._actions:  # unset, the text's centre is the spec's on our arm, the board's on a chain
        if action.dest in CENTRE:
            spec = next(s for s in TEXT_SPECS if s.name == action.dest)
            action.default = None
            action.help += f"; on a chain, default the board's centre ({spec.default:g} on our arm)"
    write.set_defaults(handler=_blender_failures(command_write_either))


def command_write_either(args) -> int:
    """``write``: on a user's chain with --chain, else on our own rig."""
    if args.chain:
        if not (args.scene and args.armature):
            raise engine_cli_options.UsageError("--chain needs --open SCENE.blend and --armature OBJECT")
        return command_write_chain(args)
    given = [flag for flag, value in (("--open", args.scene), ("--armature", args.armature),
                                      ("--end-effector", args.end_effector), ("--board", args.board),
                                      ("--camera", args.camera)) if value is not None]
    if given:
        raise engine_cli_options.UsageError(f"{', '.join(given)}: only with --chain FIRST:LAST")
    for name in CENTRE:
        if getattr(args, name) is None:
            setattr(args, name, next(s for s in TEXT_SPECS if s.name == name).default)
    return command_write(args)


def command_write(args) -> int:
    check_numbers(args)
    check_outputs(args, {k: OUTPUT_SUFFIXES[k] for k in ("blend", "fbx", "bvh", "glb", "render", "svg", "sheet", "video")},
                  TEXT_OUTPUTS)
    began = time.perf_counter()
    world, params = engine_cli.learning_setup(args)
    refuse_chain_rig(world.rig, "write")
    if world.rig.board_z is None:
        raise engine_cli_options.UsageError(f"rig {world.rig.id!r} has no board: write needs a rig with board_z (arm4)")
    text, options = engine_cli_write.text_setup(args)
    check_room(args, [text_path(plan_text(world.rig, text, options), options.lift)])
    record = engine_cli_write.run_writing(world, text, options, params, args.seed)
    learned_seconds = time.perf_counter() - began
    print(plain_table([record]) + engine_cli_write.letters_table(record), end="", flush=True)
    kept = keep_learned(args, [record], "json")

    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    say("building the rig and the board")
    arm_obj, baked = build_and_bake(scene, world.rig, [record], args, params, args.seed)
    return write_outputs(args, scene, arm_obj, world.rig, [record], baked.frames, [], began, learned_seconds,
                         "write", kept=kept)


def command_write_chain(args) -> int:
    """``write --chain``: the text learned on the user's chain and baked onto its bones (see the module)."""
    check_chain_command(args, TEXT_OUTPUTS)
    began = time.perf_counter()
    _world, params = engine_cli.learning_setup(args)
    chain = open_chain(args, params)
    for name, value in zip(CENTRE, text_centre(chain.centre)):  # a centre not given: the board's
        if getattr(args, name) is None:
            setattr(args, name, value)
    text, options = engine_cli_write.text_setup(args)
    rig = chain.rig
    say(f"writing on {rig.id!r}: {len(rig.joints)} joints, {rig.state_count:,} states at {rig.step:g} degrees; "
        f"letters {options.letter_height * chain.metres:.3g} m high")
    check_room(args, [text_path(plan_text(rig, text, options), options.lift)], scene_fps(scene_of(chain.obj)))
    record = engine_cli_write.run_writing(chain.world, text, options, params, args.seed)
    learned_seconds = time.perf_counter() - began
    print(plain_table([record]) + engine_cli_write.letters_table(record), end="", flush=True)
    kept = keep_learned(args, [record], "json", redo=False)
    scene, baked, camera = bake_on_chain(args, chain, [record])
    return write_outputs(args, scene, chain.obj, rig, [record], baked.frames, [], began, learned_seconds,
                         "write", camera=camera, kept=kept)
