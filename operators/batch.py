"""The batch command line: ``blender --background --command armature_rl ...``.

The extension registers it with `bpy.utils.register_cli_command`; the same
parser and handler (`main`) serve `operators/launcher.py` for the bpy module
from PyPI, which has no Blender binary.  The engine's own commands (learn,
reach, replay, rigs, figures) come along unchanged; this adds the ones that
need Blender: draw, bake and render.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import bpy

from ..armature_rl import cli as engine_cli
from ..armature_rl.alphabet import Task
from ..armature_rl.errors import ArmatureRLError
from ..armature_rl.knowledge import alphabet_document, dumps, load_alphabet, write_text_safely
from ..armature_rl.report import figure_curves, learning_curves_svg, markdown_table, plain_table
from ..armature_rl.rig import load_rig
from . import scene as scene_tools

COMMAND = "armature_rl"
_handle = None


def say(text: str) -> None:
    print(text, flush=True)


def add_scene_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--frames-per-action", type=int, default=6, help="frames between two keys (default 6)")
    parser.add_argument("--gap-frames", type=int, default=12, help="frames between two figures (default 12)")
    parser.add_argument("--interpolation", choices=("CONSTANT", "LINEAR", "BEZIER"), default="LINEAR")
    parser.add_argument("--force", action="store_true", help="overwrite existing output files")


def add_output_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--fbx", help="export FBX with the baked animation")
    parser.add_argument("--glb", help="export glTF binary")
    parser.add_argument("--render", help="render a PNG of the board at the last frame")
    parser.add_argument("--width", type=int, default=960)
    parser.add_argument("--height", type=int, default=720)
    parser.add_argument("--engine", choices=("CYCLES", "WORKBENCH"), default="CYCLES")
    parser.add_argument("--samples", type=int, default=16, help="Cycles samples (default 16)")


def extend(commands) -> None:
    draw = commands.add_parser("draw", help="learn (or load) figures, build the scene, bake, trace, save, export")
    engine_cli.add_learning_options(draw)
    draw.add_argument("--figures", "--figure", dest="figures", help="figure presets, comma separated")
    draw.add_argument("--figure-file", action="append", help="a figure JSON file (repeatable)")
    draw.add_argument("--alphabet", action="store_true", help="the thesis's seven figures")
    draw.add_argument("--from", dest="source", help="reuse a saved alphabet JSON instead of learning")
    draw.add_argument("--blend", required=True, help="the .blend to write")
    draw.add_argument("--report", help="write a JSON report (settings, records, outputs)")
    draw.add_argument("--report-md", help="write the markdown table of the figures")
    draw.add_argument("--curves", help="write the learning curves as SVG")
    draw.add_argument("--save-alphabet", help="write the alphabet knowledge base JSON")
    add_scene_options(draw)
    add_output_options(draw)
    draw.set_defaults(handler=command_draw)

    bake = commands.add_parser("bake", help="bake a saved alphabet onto the rig of an existing .blend")
    bake.add_argument("--from", dest="source", required=True, help="the alphabet JSON")
    bake.add_argument("--blend", required=True, help="the .blend holding an Armature RL rig")
    bake.add_argument("--out", required=True, help="the .blend to write")
    bake.add_argument("--figures", help="only these figures of the alphabet, comma separated")
    bake.add_argument("--rig-object", help="the armature object's name, when the file holds several")
    add_scene_options(bake)
    bake.set_defaults(handler=command_bake)

    render = commands.add_parser("render", help="render a still of the board and its drawing")
    render.add_argument("--blend", required=True, help="the .blend to render")
    render.add_argument("--out", required=True, help="the PNG to write")
    render.add_argument("--frame", type=int, help="the frame (default: the last)")
    render.add_argument("--force", action="store_true")
    render.add_argument("--width", type=int, default=960)
    render.add_argument("--height", type=int, default=720)
    render.add_argument("--engine", choices=("CYCLES", "WORKBENCH"), default="CYCLES")
    render.add_argument("--samples", type=int, default=16)
    render.set_defaults(handler=command_render)


def make_parser() -> argparse.ArgumentParser:
    return engine_cli.make_parser(prog=COMMAND, extend=extend)


def main(argv: list[str] | None = None) -> int:
    return engine_cli.main(argv, make_parser())


def check_numbers(args) -> None:
    for name in ("frames_per_action", "width", "height", "samples"):
        value = getattr(args, name, None)
        if value is not None and value < 1:
            raise engine_cli.UsageError(f"--{name.replace('_', '-')} must be at least 1, got {value}")
    if getattr(args, "gap_frames", 0) < 0:
        raise engine_cli.UsageError(f"--gap-frames must be 0 or more, got {args.gap_frames}")


def open_blend(path: str) -> None:
    source = Path(path)
    if not source.is_file():
        raise engine_cli.UsageError(f"{source}: no such .blend file")
    try:
        bpy.ops.wm.open_mainfile(filepath=str(source), load_ui=False)
    except RuntimeError as error:
        raise ArmatureRLError(f"{source}: cannot be opened as a .blend ({str(error).strip()})") from None


def select_records(records: list[dict], names: str | None) -> list[dict]:
    if not names:
        return records
    by_name = {r["figure"]["name"]: r for r in records}
    chosen = []
    for name in (n.strip() for n in names.split(",") if n.strip()):
        if name not in by_name:
            raise engine_cli.UsageError(f"figure {name!r} is not in the alphabet; it has {', '.join(by_name)}")
        chosen.append(by_name[name])
    return chosen


def check_records_fit(records: list[dict], rig) -> None:
    """Refuse strings learned on another rig or geometry: they would draw elsewhere."""
    mine = rig.summary()
    for record in records:
        theirs = record["rig"]
        if theirs.get("id") != mine["id"] or [round(x, 6) for x in theirs.get("links", [])] != \
                [round(x, 6) for x in mine["links"]] or theirs.get("step_deg") != mine["step_deg"]:
            raise ArmatureRLError(
                f"figure {record['figure']['name']!r} was learned on rig {theirs.get('id')!r} links "
                f"{theirs.get('links')} step {theirs.get('step_deg')}, not on this rig {mine['id']!r} links "
                f"{mine['links']} step {mine['step_deg']}"
            )


def build_and_bake(scene, rig, records: list[dict], args, guides=True):
    arm_obj = scene_tools.build_rig(scene, rig)
    if guides:
        board_guides = [(r["figure"]["name"], r["figure"]["vertices"]) for r in records]
        scene_tools.build_board(scene, rig, arm_obj, guides=board_guides)
    bake_onto(scene, arm_obj, rig, records, args)
    return arm_obj


def bake_onto(scene, arm_obj, rig, records: list[dict], args) -> None:
    say(f"baking {len(records)} figure(s), {args.frames_per_action} frames per action")
    scene_tools.bake_alphabet(arm_obj, rig, records, start_frame=1, frames_per_action=args.frames_per_action,
                              gap_frames=args.gap_frames, interpolation=args.interpolation)
    say("drawing the chalk traces")
    scene_tools.build_traces(scene, arm_obj, rig, records, start_frame=1,
                             frames_per_action=args.frames_per_action, gap_frames=args.gap_frames)


def command_draw(args) -> int:
    check_numbers(args)
    outputs = [args.blend, args.fbx, args.glb, args.render, args.report, args.report_md, args.curves,
               args.save_alphabet]
    engine_cli.refuse_existing(outputs, args.force)
    began = time.perf_counter()
    results = []
    if args.source:
        records = load_alphabet(args.source)
        records = select_records(records, args.figures)
        rig = load_rig(records[0]["rig"]["id"] if records else args.rig, links=args.links, step=args.step)
        if not records:
            raise engine_cli.UsageError(f"{args.source} holds no figures")
        check_records_fit(records, rig)
        say(f"loaded {len(records)} figure(s) from {args.source}")
    else:
        world, params = engine_cli.learning_setup(args)
        rig = world.rig
        if rig.board_z is None:
            raise engine_cli.UsageError(f"rig {rig.id!r} has no board: draw needs a rig with board_z (arm4)")
        tasks = [Task(figure) for figure in engine_cli.figures_from_args(args)]
        records, results = engine_cli.run_learning(world, tasks, params, args.seed)
    learned_seconds = time.perf_counter() - began
    print(plain_table(records), end="")

    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    say("building the rig and the board")
    arm_obj = build_and_bake(scene, rig, records, args)
    scene_tools.frame_camera(scene, arm_obj, rig)
    scene.frame_set(scene.frame_end)

    written = {}
    written["blend"] = str(scene_tools.save_blend_copy(args.blend, force=args.force))
    if args.fbx:
        written["fbx"] = str(scene_tools.export_fbx(args.fbx, arm_obj, force=args.force))
    if args.glb:
        written["glb"] = str(scene_tools.export_glb(args.glb, arm_obj, force=args.force))
    if args.render:
        say(f"rendering {args.render} ({args.engine}, {args.width}x{args.height})")
        written["render"] = str(scene_tools.render_still(scene, args.render, args.width, args.height,
                                                         frame=scene.frame_end, engine=args.engine,
                                                         samples=args.samples, arm_obj=arm_obj,
                                                         force=args.force))
    if args.save_alphabet:
        written["alphabet"] = str(write_text_safely(args.save_alphabet, dumps(alphabet_document(records)),
                                                    args.force))
    if args.report_md:
        table = "# Armature RL: the learned alphabet\n\n" + markdown_table(records)
        written["report_md"] = str(write_text_safely(args.report_md, table, args.force))
    if args.curves:
        if not results:
            raise engine_cli.UsageError("--curves needs learning in this run (not --from)")
        written["curves"] = str(write_text_safely(args.curves, learning_curves_svg(figure_curves(results)),
                                                  args.force))
    if args.report:
        report = {
            "command": "draw",
            "rig": rig.summary(),
            "frames_per_action": args.frames_per_action,
            "gap_frames": args.gap_frames,
            "frame_end": scene.frame_end,
            "learning_seconds": round(learned_seconds, 4),
            "total_seconds": round(time.perf_counter() - began, 4),
            "outputs": written,
            "figures": records,
        }
        written["report"] = str(write_text_safely(args.report, json.dumps(report, indent=1) + "\n", args.force))
    for kind, path in written.items():
        say(f"wrote {kind}: {path}")
    return engine_cli.finish(records)


def find_rig_object(name: str | None):
    rigs = [o for o in bpy.data.objects if o.type == 'ARMATURE' and "armrl_rig" in o]
    if name:
        rigs = [o for o in rigs if o.name == name]
        if not rigs:
            raise engine_cli.UsageError(f"no Armature RL rig named {name!r} in the file")
    if not rigs:
        raise ArmatureRLError("the file holds no Armature RL rig (an armature made by armrl.create_rig)")
    if len(rigs) > 1:
        raise engine_cli.UsageError(
            f"the file holds several rigs ({', '.join(o.name for o in rigs)}); choose one with --rig-object"
        )
    return rigs[0]


def command_bake(args) -> int:
    check_numbers(args)
    engine_cli.refuse_existing([args.out], args.force)
    records = select_records(load_alphabet(args.source), args.figures)
    if not records:
        raise engine_cli.UsageError(f"{args.source} holds no figures")
    open_blend(args.blend)
    arm_obj = find_rig_object(args.rig_object)
    rig = scene_tools.rig_of_object(arm_obj)
    check_records_fit(records, rig)
    scene = bpy.context.scene
    bake_onto(scene, arm_obj, rig, records, args)
    path = scene_tools.save_blend_copy(args.out, force=args.force)
    say(f"wrote blend: {path}")
    return engine_cli.finish(records)


def command_render(args) -> int:
    check_numbers(args)
    engine_cli.refuse_existing([args.out], args.force)
    open_blend(args.blend)
    scene = bpy.context.scene
    rigs = [o for o in bpy.data.objects if o.type == 'ARMATURE' and "armrl_rig" in o]
    frame = args.frame if args.frame is not None else scene.frame_end
    say(f"rendering {args.out} at frame {frame} ({args.engine}, {args.width}x{args.height})")
    path = scene_tools.render_still(scene, args.out, args.width, args.height, frame=frame, engine=args.engine,
                                    samples=args.samples, arm_obj=rigs[0] if rigs else None, force=args.force)
    say(f"wrote render: {path}")
    return engine_cli.EXIT_OK


def _execute(argv: list[str]) -> int:
    return main(list(argv))


def register_cli() -> None:
    global _handle
    if _handle is None and hasattr(bpy.utils, "register_cli_command"):
        _handle = bpy.utils.register_cli_command(COMMAND, _execute)


def unregister_cli() -> None:
    global _handle
    if _handle is not None:
        bpy.utils.unregister_cli_command(_handle)
        _handle = None
