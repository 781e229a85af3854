"""``clap``: both arms of a user's character learn to bring their hands together in front of the chest
(a two-limb task, the thesis's future work), baked onto the armature so the hands meet on one frame.

    blender --background --command armature_rl clap --open SCENE.blend --armature OBJECT \\
        --chains upper_arm.L:hand.L,upper_arm.R:hand.R [--end-effectors A,B] [--point X,Y,Z] \\
        --blend OUT.blend [--json CLAP.json]
"""

from __future__ import annotations

import json
import os
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..armature_rl import cli as engine_cli
from ..armature_rl import cli_options as engine_cli_options
from ..armature_rl.common.errors import ArmatureRLError
from ..armature_rl.files.records import FigureRecord
from ..armature_rl.files.report import plain_table
from ..armature_rl.common.safe_io import write_text_safely
from ..armature_rl.motion.timeline import lay_out
from ..armature_rl.limbs.two_limbs import Limb, arrival_starts, learn_reaches, reach_params
from ..scene.chain import read_chain
from ..scene.convention import fit_name, scene_fps, scene_of
from ..scene.export import save_blend_copy
from ..scene.presets import preset_folders
from ..scene.two_arms import bake_arms, clap_point, hands_at, inside_body, metres_per_unit, point_problem, start_pose, to_task
from ..scene.user_chain import STEP, prepare_chain_bake
from .chain import add_constraints_option, armature_of, refuse_fighting
from .commands import _blender_failures, keep_learned, open_blend, say
from .options import COMMAND, add_scene_options, bake_options, check_outputs


def extend(commands) -> None:
    clap = commands.add_parser("clap", help="both arms of a character learn to clap: the hands meet in front "
                                            "of the chest on one frame")
    engine_cli.add_learning_options(clap, preset="tuned")
    clap.add_argument("--open", dest="scene", required=True, help="the .blend holding the armature")
    clap.add_argument("--armature", required=True, help="the armature object's name")
    clap.add_argument("--chains", required=True,
                      help="the two arms, FIRST:LAST,FIRST:LAST (e.g. upper_arm.L:hand.L,upper_arm.R:hand.R)")
    clap.add_argument("--end-effectors", help="the two hands' end effectors, A,B (bones or objects; default "
                                              "each chain's last bone's tail)")
    clap.add_argument("--point", type=engine_cli_options.COORDINATES,
                      help="where the hands meet, X,Y,Z in world metres (default in front of the chest)")
    clap.add_argument("--blend", required=True, help="the .blend to write")
    clap.add_argument("--json", help="write the clap (its point, frame, the hands' distance, both records)")
    add_constraints_option(clap)
    add_scene_options(clap)  # the bake's settings; its timing is always a fixed number of frames per action
    clap.set_defaults(handler=_blender_failures(command_clap))


def _pair(text: str | None, what: str) -> list:
    if text is None:
        return [None, None]
    parts = [part.strip() for part in text.split(",")]
    if len(parts) != 2 or not all(parts):
        raise engine_cli_options.UsageError(f"{what} takes two, separated by a comma, got {text!r:.80}")
    return parts


def _json_text(document: dict) -> str:
    return json.dumps(document, indent=1) + "\n"


def _keep_learned(args, records: list, document: dict) -> str | None:
    """Both arms' records on disk before the bake (issue 36), so no failure after the learning loses it:
    the clap's document without the bake's measures to --json when given, else the two records as an
    alphabet beside --blend (``OUT.learned.json``, as `keep_learned` does for draw and write).  The
    --json path written, else None."""
    if not args.json:
        keep_learned(args, records, "save_alphabet", redo=False)
        return None
    try:
        path = write_text_safely(args.json, _json_text(document), args.force)
    except (ArmatureRLError, OSError) as error:
        print(f"{COMMAND}: could not write the json: {error}", file=sys.stderr)
        return None
    say(f"wrote json: {path} (what was learned)")
    return str(path)


def command_clap(args) -> int:
    chains = _pair(args.chains, "--chains")
    effectors = _pair(args.end_effectors, "--end-effectors")
    if args.point is not None and len(args.point) != 3:
        raise engine_cli_options.UsageError("--point takes three numbers X,Y,Z")
    options = replace(bake_options(args), timing="FRAMES").validate()
    if Path(args.scene).is_file() and Path(args.blend).is_file() and os.path.samefile(args.scene, args.blend):
        raise engine_cli_options.UsageError(f"--blend {args.blend} is the file --open reads: writing it would replace "
                                    f"your scene")
    check_outputs(args, {"blend": (".blend",)}, ("json",))
    began = time.perf_counter()
    _world, params = engine_cli.learning_setup(args)
    params = reach_params(params, preset_folders())
    open_blend(args.scene)
    obj = armature_of(args.armature)
    try:
        rigs = [read_chain(obj, chain, effector, step=params.grid_step or STEP)
                for chain, effector in zip(chains, effectors)]
    except ArmatureRLError as error:
        raise ArmatureRLError(f"{args.scene}: {error}") from None
    for rig in rigs:
        refuse_fighting(obj, rig, args)
    shared = {b.name for b in rigs[0].chain.bones} & {b.name for b in rigs[1].chain.bones}
    if shared:
        raise engine_cli_options.UsageError(f"the two chains share bones ({', '.join(sorted(shared))}): give each arm its own")
    point = np.asarray(args.point, dtype=float) if args.point is not None else clap_point(obj, rigs)
    where = f"--point {','.join(f'{c:g}' for c in point)}" if args.point is not None else "the clap's point"
    problem = point_problem(obj, rigs, point)
    if problem is not None:
        raise engine_cli_options.UsageError(f"{where} {problem}; give a --point in front of the chest")
    inside = inside_body(obj, point)
    if inside is not None:
        print(f"{COMMAND}: warning: {where} {inside}: the hands may meet inside the body", file=sys.stderr)
    names = [fit_name(f"clap {rig.chain.bones[0].name}") for rig in rigs]
    limbs = [Limb(name, rig, start_pose(rig), to_task(obj, rig, point)) for name, rig in zip(names, rigs)]
    for name, rig, _start, goal in limbs:
        say(f"{name}: {len(rig.joints)} joints, {rig.state_count:,} states at {rig.step:g} degrees; the point "
            f"is {np.linalg.norm(goal) * metres_per_unit(obj, rig):.3g} m from the shoulder")
    results = learn_reaches(limbs, params, args.seed)
    records = [r.record for r in results]
    learned = time.perf_counter() - began
    print(plain_table(records), end="", flush=True)
    # Both hands on the point on one frame: the arm with fewer actions starts later by the difference.
    starts, meet = arrival_starts([len(FigureRecord(r).actions) for r in records], options.frames_per_action,
                                  options.start_frame)
    tolerance = sum(r["segments"][0]["goal_radius"] * metres_per_unit(obj, rig) for r, rig in zip(records, rigs))
    document = {"task": "clap", "point": [round(float(c), 6) for c in point], "frame": meet,
                "tolerance": round(tolerance, 6), "start_frames": starts, "arms": records}
    kept = _keep_learned(args, records, document)

    for line in prepare_chain_bake(obj, rigs, mute=True).lines():
        say(line)
    fps = scene_fps(scene_of(obj))
    bake_arms(obj, [lay_out(rig, [FigureRecord(record)], replace(options, start_frame=int(start), motion="LEARNED"), fps)[0]
                    for rig, record, start in zip(rigs, records, starts)], options)
    hands = hands_at(obj, rigs, meet)
    apart = float(np.linalg.norm(hands[0] - hands[1]))
    met = all(r.reached for r in results) and apart <= tolerance + 1e-6
    say(f"the hands meet at frame {meet}, {apart * 100:.1f} cm apart (tolerance {tolerance * 100:.1f} cm: the two "
        f"goal regions' radii); learned in {learned:.1f} s")
    path = save_blend_copy(args.blend, force=args.force)
    say(f"wrote blend: {path}")
    if args.json:  # the learned part written before the bake (``kept``), now with what the bake measured
        document.update(distance=round(apart, 6), met=met)
        say(f"wrote json: {write_text_safely(args.json, _json_text(document), args.force or kept is not None)}")
    if not met:
        print(f"not completed: the hands are {apart * 100:.1f} cm apart at frame {meet} "
              f"(tolerance {tolerance * 100:.1f} cm)", file=sys.stderr)
        return engine_cli_options.EXIT_FAILED
    return engine_cli_options.EXIT_OK
