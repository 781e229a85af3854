"""The batch commands on a user's bone chain: ``rig`` writes it as a rig preset JSON, ``draw --chain``
learns figures on it and bakes them onto the user's armature.

    blender --background --command armature_rl rig --open SCENE.blend --armature OBJECT \\
        --chain FIRST:LAST [--end-effector BONE_OR_OBJECT] [--board OBJECT] [--step DEG] --out RIG.json
    blender --background --command armature_rl draw --open SCENE.blend --armature OBJECT \\
        --chain FIRST:LAST [--end-effector BONE_OR_OBJECT] [--board OBJECT] [--size METERS] \\
        --figures circle,hline --blend OUT.blend

The rig JSON is `Rig.to_dict()` of `scene.chain.read_chain` (``"kinematics": "chain"``): the
engine learns on it in plain Python, with no Blender.

``draw --chain`` learns with ``--preset fine`` unless told otherwise, as on our arm (its corridor
holds a 6-DOF arm's figures: the metarig's alphabet completes).  Without ``--board`` the board is our own plane at
the thesis's z = 63 in the chain's task frame (straight in front of the shoulder, 0.45 of the chain's
length away); with one, the user's plane.  Each figure is centred on the board (the middle of its
outline's bounds on the board's origin) at ``--size`` metres (a circle's or arc's diameter, a
line's length, a polyline's larger extent), or by default at the largest of the thesis's size
(1, 0.9, ... 0.1 of it) whose every vertex the grid reaches within the tolerance; a figure out of
reach is refused before learning, saying by how much.  Active constraints that would override the
keys (an IK) are muted for the bake, and named; they stay muted in the file written, so it plays
the bake.  A user's active action keeps playing from an NLA track below ours.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from dataclasses import dataclass
from typing import NamedTuple
from pathlib import Path

import bpy

from ..armature_rl import cli as engine_cli
from ..armature_rl import cli_options as engine_cli_options
from ..armature_rl import cli_run as engine_cli_run
from ..armature_rl.common.errors import ArmatureRLError
from ..armature_rl.drawing.placement import COMMAND_LINE_HINTS, figure_size
from ..armature_rl.drawing.tasks import Task
from ..armature_rl.files.report import plain_table
from ..armature_rl.common.safe_io import write_text_safely
from ..armature_rl.core.world import GridWorld
from ..scene.bake import bake
from ..scene.board import add_guides, build_chain_board
from ..scene.chain import read_chain
from ..scene.chain_view import chain_camera
from ..scene.convention import scene_fps, scene_of
from ..scene.presets import preset_folders
from ..scene.user_chain import (BOARD_Z, STEP, board_centre, fighting_constraints, place_on_chain, prepare_chain_bake,
                                 remember_chain)
from .commands import (_blender_failures, command_draw, keep_learned, laid_figures, note_played, open_blend, say,
                       say_baked, write_outputs)
from .options import (COMMAND, OUTPUT_SUFFIXES, bake_options, check_numbers, check_outputs, check_room,
                      check_video_figure, figure_path)

# draw's and write's files that --chain writes (and the text outputs); the renders go through the
# user's camera or ours (`scene.chain_view`).
CHAIN_OUTPUTS = ("blend", "fbx", "bvh", "glb", "svg", "render", "sheet", "video")


def armature_of(name: str):
    obj = bpy.data.objects.get(name)
    if obj is None or obj.type != 'ARMATURE':
        armatures = [o.name for o in bpy.data.objects if o.type == 'ARMATURE']
        raise engine_cli_options.UsageError(f"--armature {name!r} is not an armature object of the file; it has "
                                    f"{', '.join(armatures) or 'none'}")
    return obj


def board_of(name: str | None):
    if name is None:
        return None
    obj = bpy.data.objects.get(name)
    if obj is None:
        raise engine_cli_options.UsageError(f"--board {name!r} is not an object of the file")
    return obj


def add_chain_options(parser: argparse.ArgumentParser, required: bool = True, camera: bool = True) -> None:
    parser.add_argument("--open", dest="scene", required=required, help="the .blend holding the armature")
    parser.add_argument("--armature", required=required, help="the armature object's name")
    parser.add_argument("--chain", required=required, help="FIRST:LAST bone names (e.g. upper_arm.L:forearm.L)")
    parser.add_argument("--end-effector", help="a bone (its tail) or an object (its origin) the hand holds; "
                                               "default: the last bone's tail")
    parser.add_argument("--board", help="a plane object: the task frame faces it, board_z is its distance")
    if camera:
        parser.add_argument("--camera", help="with --render, --sheet, --video: the camera object to render through "
                                             "(default: the scene's camera, else ours behind the shoulder)")


CONSTRAINT_CHOICES = ("mute", "stop")


def add_constraints_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--constraints", choices=CONSTRAINT_CHOICES, default="mute",
                        help="constraints on the chain that would override the keys (an active IK): mute them "
                             "for the bake (default), or stop before learning")


def refuse_fighting(obj, rig, args) -> None:
    """With --constraints stop, refuse before any learning a chain whose constraints would override the keys."""
    fighting = fighting_constraints(obj, [b.name for b in rig.chain.bones])
    if fighting and getattr(args, "constraints", "mute") == "stop":
        raise engine_cli_options.UsageError(f"these constraints would override the bake's keys: {'; '.join(map(str, fighting))} "
                                    f"(mute them, or give --constraints mute)")


def command_rig(args) -> int:
    if not 0 < args.step <= 90:
        raise engine_cli_options.UsageError(f"--step {args.step:g}: expected a grid step in degrees above 0, at most 90")
    check_outputs(args, {}, ("out",))
    open_blend(args.scene)
    obj = armature_of(args.armature)
    try:
        board = board_of(args.board)
        # Without --board, the board draw --chain makes (z = 63 in front of the shoulder): the rig
        # written then learns figures with `learn --rig`, as draw does on the chain.
        rig = read_chain(obj, args.chain, args.end_effector, step=args.step, board=board, rig_id=args.id,
                         board_z=None if board is not None else BOARD_Z)
    except ArmatureRLError as error:
        raise ArmatureRLError(f"{args.scene}: {error}") from None
    fighting = fighting_constraints(obj, [b.name for b in rig.chain.bones])
    if fighting:
        print(f"{COMMAND}: warning: these constraints would override keys on the chain (mute them for the bake): "
              f"{'; '.join(map(str, fighting))}", file=sys.stderr)
    path = write_text_safely(args.out, json.dumps(rig.to_dict(), indent=1) + "\n", args.force)
    joints = ", ".join(f"{j.name} {j.minimum:g}..{j.maximum:g}" for j in rig.joints)
    say(f"rig {rig.id!r}: {len(rig.chain.bones)} bones, {len(rig.joints)} joints ({joints}); "
        f"{rig.state_count:,} states at {args.step:g} degrees; end effector {rig.chain.end_name}")
    say(f"wrote rig: {path}")
    return engine_cli_options.EXIT_OK


def check_chain_command(args, text_outputs: tuple) -> None:
    """The checks ``draw --chain`` and ``write --chain`` make before any work: flags that do not go
    with a chain, numbers out of range, and every output (none may replace the scene read)."""
    refused = [engine_cli_options.flag(dest) for dest in ("source",) if getattr(args, dest, None)]
    if args.rig != "arm4" or args.links is not None:
        refused += ["--rig", "--links"]
    if refused:
        raise engine_cli_options.UsageError(f"{', '.join(refused)}: not with --chain (it learns on the chain of --open's "
                                    f"armature)")
    check_numbers(args)
    if Path(args.scene).is_file() and Path(args.blend).is_file() and os.path.samefile(args.scene, args.blend):
        raise engine_cli_options.UsageError(f"--blend {args.blend} is the file --open reads: writing it would replace "
                                    f"your scene")
    check_outputs(args, {k: OUTPUT_SUFFIXES[k] for k in CHAIN_OUTPUTS}, text_outputs)


@dataclass
class OpenedChain:
    """A user's chain read from the file --open names: its armature, board (None: ours is made),
    rig, world, the board's centre in the task frame and the camera renders go through (None: no
    render asked for)."""

    obj: object
    board: object
    rig: object
    world: GridWorld
    centre: tuple
    camera_name: str | None

    @property
    def metres(self) -> float:
        """World metres per task unit."""
        return self.rig.chain.unit * self.obj.matrix_world.to_scale()[0]


def open_chain(args, params) -> OpenedChain:
    """Open --open's file and read the chain on the learning's grid; refused before any learning: a
    wrong armature, board or camera, the chain's own faults, constraints with --constraints stop."""
    open_blend(args.scene)
    obj = armature_of(args.armature)
    board = board_of(args.board)
    camera = getattr(args, "camera", None)
    if camera is not None:
        found = bpy.data.objects.get(camera)
        if found is None or found.type != 'CAMERA':
            cameras = [o.name for o in bpy.data.objects if o.type == 'CAMERA']
            raise engine_cli_options.UsageError(f"--camera {camera!r} is not a camera object of the file; it has "
                                        f"{', '.join(cameras) or 'none'}")
    try:
        rig = read_chain(obj, args.chain, args.end_effector, step=params.grid_step or STEP, board=board,
                         board_z=None if board is not None else BOARD_Z)
    except ArmatureRLError as error:
        raise ArmatureRLError(f"{args.scene}: {error}") from None
    refuse_fighting(obj, rig, args)
    return OpenedChain(obj, board, rig, GridWorld(rig), board_centre(obj, rig, board), camera)


class ChainBake(NamedTuple):
    """What `bake_on_chain` made: the scene, what `bake` made, and the camera renders go through
    (None when no render is asked for)."""

    scene: object
    baked: object
    camera: object


def bake_on_chain(args, chain: OpenedChain, records: list) -> ChainBake:
    """The records baked onto the user's chain, on their board (ours made where they gave none), with
    the constraints muted and the user's action kept."""
    obj, rig = chain.obj, chain.rig
    scene = scene_of(obj)
    laid = laid_figures(scene, rig, records, args)
    guides = [g for figure in laid for g in figure.guides]
    remember_chain(obj, rig, chain.centre, chain.board)
    if chain.board is None:
        build_chain_board(scene, rig, obj, chain.centre, guides)
    else:
        add_guides(scene, rig, obj, guides)
    for line in prepare_chain_bake(obj, [rig], mute=True).lines():
        say(line)
    baked = bake(scene, obj, laid, bake_options(args))
    note_played(laid)
    say_baked([figure.record for figure in laid], baked.frames)
    say(f"drew {len(baked.traces)} chalk stroke(s)")
    camera = None
    if any(getattr(args, kind, None) for kind in ("render", "sheet", "video")):
        camera = chain_camera(scene, obj, rig, chain.board, chain.camera_name)
        say(f"rendering through camera {camera.name!r}"
            + (" (ours, behind the shoulder)" if camera.get("armrl_role") == "camera" else ""))
    return ChainBake(scene, baked, camera)


def command_draw_chain(args) -> int:
    """``draw --chain``: learn the figures on the chain, bake them onto the user's armature (see the module)."""
    check_chain_command(args, ("report", "report_md", "curves", "save_alphabet"))
    if args.size is not None and not 0 < args.size <= 100:
        raise engine_cli_options.UsageError(f"--size {args.size:g}: expected metres above 0, at most 100")
    began = time.perf_counter()
    _world, params = engine_cli.learning_setup(args)
    figures = engine_cli_options.figures_from_args(args)
    check_video_figure(args, [figure.name for figure in figures])
    chain = open_chain(args, params)
    obj, rig = chain.obj, chain.rig
    figures = place_on_chain(obj, chain.world, figures, params, preset_folders(), chain.centre, args.size,
                             COMMAND_LINE_HINTS)
    for figure in figures:
        say(f"{figure.name}: {figure_size(figure) * chain.metres:.3g} m on the board")
    check_room(args, [figure_path(figure, rig.board_z) for figure in figures], scene_fps(scene_of(obj)))
    say(f"learning on {rig.id!r}: {len(rig.joints)} joints, {rig.state_count:,} states at {rig.step:g} degrees")
    records, results = engine_cli_run.run_learning(chain.world, [Task(figure) for figure in figures], params, args.seed)
    learned_seconds = time.perf_counter() - began
    print(plain_table(records), end="", flush=True)
    kept = keep_learned(args, records, "save_alphabet", redo=False)
    scene, baked, camera = bake_on_chain(args, chain, records)
    return write_outputs(args, scene, obj, rig, records, baked.frames, results, began, learned_seconds, "draw",
                         camera=camera, kept=kept)


def command_draw_either(args) -> int:
    """``draw``: on a user's chain with --chain, else on our own rig (`command_draw`)."""
    if args.chain:
        if not (args.scene and args.armature):
            raise engine_cli_options.UsageError("--chain needs --open SCENE.blend and --armature OBJECT")
        return command_draw_chain(args)
    given = [flag for flag, value in (("--open", args.scene), ("--armature", args.armature),
                                      ("--end-effector", args.end_effector), ("--board", args.board),
                                      ("--size", args.size), ("--camera", args.camera)) if value is not None]
    if given:
        raise engine_cli_options.UsageError(f"{', '.join(given)}: only with --chain FIRST:LAST")
    return command_draw(args)


def extend_draw(draw: argparse.ArgumentParser) -> None:
    """The chain options of ``draw``."""
    add_chain_options(draw, required=False)
    add_constraints_option(draw)
    draw.add_argument("--size", type=float, help="with --chain: each figure's size on the board in metres (a "
                                                 "circle's diameter, a line's length); default the largest "
                                                 "reachable up to the thesis's")
    draw.set_defaults(handler=_blender_failures(command_draw_either))


def extend(commands) -> None:
    rig = commands.add_parser("rig", help="write a rig preset JSON from a bone chain of an armature")
    add_chain_options(rig, camera=False)
    rig.add_argument("--step", type=float, default=STEP, help=f"grid step in degrees (default {STEP:g})")
    rig.add_argument("--id", help="the rig's id (default OBJECT:FIRST:LAST)")
    rig.add_argument("--out", required=True, help="the rig JSON to write")
    rig.add_argument("--force", action="store_true", help="overwrite an existing file")
    rig.set_defaults(handler=_blender_failures(command_rig))
