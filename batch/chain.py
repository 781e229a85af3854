"""The batch command's ``rig``: a user's bone chain written as a rig preset JSON.

    blender --background --command armature_rl rig --open SCENE.blend --armature OBJECT \\
        --chain FIRST:LAST [--end-effector BONE_OR_OBJECT] [--board OBJECT] [--step DEG] --out RIG.json

The JSON is `Rig.to_dict()` of `scene.chain.read_chain` (``"kinematics": "chain"``): the
engine learns on it in plain Python, with no Blender.
"""

from __future__ import annotations

import argparse
import json
import sys

import bpy

from ..armature_rl import cli as engine_cli
from ..armature_rl.errors import ArmatureRLError
from ..armature_rl.safe_io import write_text_safely
from ..scene.chain import fighting_constraints, read_chain
from .commands import _blender_failures, open_blend, say
from .options import COMMAND, check_outputs


def armature_of(name: str):
    obj = bpy.data.objects.get(name)
    if obj is None or obj.type != 'ARMATURE':
        armatures = [o.name for o in bpy.data.objects if o.type == 'ARMATURE']
        raise engine_cli.UsageError(f"--armature {name!r} is not an armature object of the file; it has "
                                    f"{', '.join(armatures) or 'none'}")
    return obj


def board_of(name: str | None):
    if name is None:
        return None
    obj = bpy.data.objects.get(name)
    if obj is None:
        raise engine_cli.UsageError(f"--board {name!r} is not an object of the file")
    return obj


def add_chain_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--open", dest="scene", required=True, help="the .blend holding the armature")
    parser.add_argument("--armature", required=True, help="the armature object's name")
    parser.add_argument("--chain", required=True, help="FIRST:LAST bone names (e.g. upper_arm.L:forearm.L)")
    parser.add_argument("--end-effector", help="a bone (its tail) or an object (its origin) the hand holds; "
                                               "default: the last bone's tail")
    parser.add_argument("--board", help="a plane object: the task frame faces it, board_z is its distance")


def command_rig(args) -> int:
    if not 0 < args.step <= 90:
        raise engine_cli.UsageError(f"--step {args.step:g}: expected a grid step in degrees above 0, at most 90")
    check_outputs(args, {}, ("out",))
    open_blend(args.scene)
    obj = armature_of(args.armature)
    try:
        rig = read_chain(obj, args.chain, args.end_effector, step=args.step, board=board_of(args.board),
                         rig_id=args.id)
    except ArmatureRLError as error:
        raise ArmatureRLError(f"{args.scene}: {error}") from None
    fighting = fighting_constraints(obj, [b.name for b in rig.chain.bones])
    if fighting:
        print(f"{COMMAND}: warning: these constraints would override keys on the chain (mute them for the bake): "
              f"{'; '.join(fighting)}", file=sys.stderr)
    path = write_text_safely(args.out, json.dumps(rig.to_dict(), indent=1) + "\n", args.force)
    joints = ", ".join(f"{j.name} {j.minimum:g}..{j.maximum:g}" for j in rig.joints)
    say(f"rig {rig.id!r}: {len(rig.chain.bones)} bones, {len(rig.joints)} joints ({joints}); "
        f"{rig.state_count:,} states at {args.step:g} degrees; end effector {rig.chain.end_name}")
    say(f"wrote rig: {path}")
    return engine_cli.EXIT_OK


def extend(commands) -> None:
    rig = commands.add_parser("rig", help="write a rig preset JSON from a bone chain of an armature")
    add_chain_options(rig)
    rig.add_argument("--step", type=float, default=10.0, help="grid step in degrees (default 10)")
    rig.add_argument("--id", help="the rig's id (default OBJECT:FIRST:LAST)")
    rig.add_argument("--out", required=True, help="the rig JSON to write")
    rig.add_argument("--force", action="store_true", help="overwrite an existing file")
    rig.set_defaults(handler=_blender_failures(command_rig))
