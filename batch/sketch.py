"""``draw --strokes-from OBJECT`` and ``draw --svg-in FILE``: a scene's Curve, Text or Grease Pencil
object, or an SVG file, drawn as a text is written (pen up between strokes), baked and written out.

    blender --background --command armature_rl draw --open SCENE.blend --strokes-from Heart --blend OUT.blend
    blender --background --command armature_rl draw --svg-in logo.svg --blend OUT.blend

On our rig the object's world points are read in the rig's frame (the rig of the opened scene, else
where a new one stands: at the origin) and the scene is built anew, as ``write`` builds it; with
``--chain`` (and ``--armature``) the sketch is drawn on the user's chain in their scene, read in the
chain's task frame.  An SVG has no place in the scene: it is read in its own plane, one SVG unit
(a millimetre) a metre's thousandth, and fitted to the reach unless ``--fit`` says otherwise.
``--svg`` stays the output (the chalk's SVG); ``--svg-in`` is the input.
"""

from __future__ import annotations

import time
from pathlib import Path

import bpy
import numpy as np

from ..armature_rl import cli as engine_cli
from ..armature_rl import cli_options as engine_cli_options
from ..armature_rl import cli_write as engine_cli_write
from ..armature_rl.common.errors import ArmatureRLError
from ..armature_rl.files.report import plain_table
from ..armature_rl.cli_sketch import add_sketch_options, planned, run_sketch, sketch_setup
from ..armature_rl.writing.sketch import SKETCH_SPECS
from ..scene.convention import find_rig_object, scene_fps, scene_of
from ..scene.sketch import object_strokes, strokes_in_frame, strokes_in_thesis, svg_strokes
from ..scene.two_arms import world_from_task
from ..scene.user_chain import text_centre
from .chain import bake_on_chain, check_chain_command, open_chain
from .commands import _blender_failures, build_and_bake, keep_learned, open_blend, say, write_outputs
from .options import OUTPUT_SUFFIXES, check_numbers, check_outputs, check_room, refuse_chain_rig, text_path
from .writing import TEXT_OUTPUTS

CENTRE = ("centre_u", "centre_v")  # unset: the spec's on our arm, the board's centre on a chain


def extend_draw(draw) -> None:
    """The sketch options of ``draw``; its handler draws a sketch when one is named, else as before."""
    draw.add_argument("--strokes-from", metavar="OBJECT", help="draw this Curve, Text or Grease Pencil object of "
                      "the --open scene (pen up between its strokes)")
    draw.add_argument("--svg-in", metavar="FILE", help="draw the paths of this SVG file (read by Blender's "
                      "importer; --svg is the chalk's SVG output)")
    draw.add_argument("--keep-svg", action="store_true", help="with --svg-in on a chain: keep the imported "
                      "curves in the scene")
    draw.add_argument("--json", help="with --strokes-from or --svg-in: write the drawing's record as JSON")
    add_sketch_options(draw)
    for action in draw._actions:  # unset: decided by the source (an SVG is fitted) and the board
        if action.dest in CENTRE or action.dest == "fit":
            action.default = None
    before = draw.get_default("handler")

    def handler(args) -> int:
        if args.strokes_from is None and args.svg_in is None:
            given = [engine_cli_options.flag(s.name) for s in SKETCH_SPECS
                     if getattr(args, s.name) not in (None, s.default)] + (["--keep-svg"] if args.keep_svg else [])
            if given or args.json:
                raise engine_cli_options.UsageError(f"{', '.join(given + (['--json'] if args.json else []))}: only with "
                                            f"--strokes-from OBJECT or --svg-in FILE")
            return before(args)
        return _blender_failures(command_draw_sketch)(args)

    draw.set_defaults(handler=handler)


def _refuse_mixed(args) -> None:
    if args.strokes_from and args.svg_in:
        raise engine_cli_options.UsageError("--strokes-from and --svg-in: draw one of them")
    mixed = [flag for flag, value in (("--figures", args.figures), ("--figure-file", args.figure_file),
                                      ("--alphabet", args.alphabet), ("--from", args.source),
                                      ("--curves", args.curves), ("--save-alphabet", args.save_alphabet))
             if value]
    if mixed:
        raise engine_cli_options.UsageError(f"{', '.join(mixed)}: not with a sketch (--strokes-from, --svg-in)")
    if args.strokes_from and not args.scene:
        raise engine_cli_options.UsageError("--strokes-from needs the scene holding the object: --open SCENE.blend")
    if args.size is not None:
        raise engine_cli_options.UsageError("--size is a chain figure's size: a sketch's is --fit-size")


def _sources(args, in_frame, metres: float):
    """(name, strokes in the rig's frame) of the sketch the options name, from the scene open now:
    ``in_frame(world strokes)`` puts an object's in the rig's frame; an SVG's, in its own plane, are
    board points at ``metres`` per unit."""
    if args.svg_in:
        strokes, _kept = svg_strokes(args.svg_in, keep=args.keep_svg)
        return bpy.path.display_name_from_filepath(args.svg_in), [(p / metres, c) for p, c in strokes]
    obj = bpy.data.objects.get(args.strokes_from)
    if obj is None:
        found = [o.name for o in bpy.data.objects if o.type in ("CURVE", "FONT", "GPENCIL", "GREASEPENCIL")]
        raise engine_cli_options.UsageError(f"{args.scene} has no object named {args.strokes_from!r}; its curves, texts and "
                                    f"Grease Pencil objects: {', '.join(found) or 'none'}")
    return obj.name, in_frame(object_strokes(obj, bpy.context.scene))


def _options(args, centre=None):
    if args.fit is None:
        args.fit = "reach" if args.svg_in else "auto"
    for name, value in zip(CENTRE, centre or [next(s.default for s in SKETCH_SPECS if s.name == n) for n in CENTRE]):
        if getattr(args, name) is None:
            setattr(args, name, value)
    return sketch_setup(args)


def command_draw_sketch(args) -> int:
    if args.svg_in:
        args.svg_in = str(Path(args.svg_in).expanduser().absolute())
    _refuse_mixed(args)
    if args.chain:
        return _draw_on_chain(args)
    check_numbers(args)
    check_outputs(args, {k: OUTPUT_SUFFIXES[k] for k in ("blend", "fbx", "bvh", "glb", "render", "svg", "sheet",
                                                         "video")}, TEXT_OUTPUTS)
    began = time.perf_counter()
    world, params = engine_cli.learning_setup(args)
    rig = world.rig
    refuse_chain_rig(rig, "draw")
    if rig.board_z is None:
        raise engine_cli_options.UsageError(f"rig {rig.id!r} has no board: draw needs a rig with board_z (arm4)")
    options = _options(args)
    arm_matrix = None
    if args.scene:
        open_blend(args.scene)
        try:  # the scene's own rig, where it has one: the drawing is read where that arm stands
            arm_matrix = find_rig_object(bpy.context.scene, several="first").matrix_world
        except ArmatureRLError:
            arm_matrix = None
    name, sources = _sources(args, lambda strokes: strokes_in_thesis(strokes, rig, arm_matrix), rig.unit)
    layout = planned(rig, name, sources, options)
    check_room(args, [text_path(layout, options.lift)])
    record = run_sketch(world, layout, options, params, args.seed)
    learned_seconds = time.perf_counter() - began
    print(plain_table([record]) + engine_cli_write.letters_table(record), end="", flush=True)
    kept = keep_learned(args, [record], "json")
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    say("building the rig and the board")
    arm_obj, baked = build_and_bake(scene, rig, [record], args, params, args.seed)
    return write_outputs(args, scene, arm_obj, rig, [record], baked.frames, [], began, learned_seconds, "draw",
                         kept=kept)


def _draw_on_chain(args) -> int:
    """The sketch on a user's chain, in their scene (read in the chain's task frame)."""
    if not (args.scene and args.armature):
        raise engine_cli_options.UsageError("--chain needs --open SCENE.blend and --armature OBJECT")
    check_chain_command(args, TEXT_OUTPUTS)
    began = time.perf_counter()
    _world, params = engine_cli.learning_setup(args)
    chain = open_chain(args, params)
    rig = chain.rig
    options = _options(args, text_centre(chain.centre))
    to_task = np.linalg.inv(world_from_task(chain.obj, rig))
    name, sources = _sources(args, lambda strokes: strokes_in_frame(strokes, to_task), chain.metres)
    layout = planned(rig, name, sources, options)
    check_room(args, [text_path(layout, options.lift)], scene_fps(scene_of(chain.obj)))
    record = run_sketch(chain.world, layout, options, params, args.seed)
    learned_seconds = time.perf_counter() - began
    print(plain_table([record]) + engine_cli_write.letters_table(record), end="", flush=True)
    kept = keep_learned(args, [record], "json", redo=False)
    scene, baked, camera = bake_on_chain(args, chain, [record])
    return write_outputs(args, scene, chain.obj, rig, [record], baked.frames, [], began, learned_seconds, "draw",
                         camera=camera, kept=kept)
