"""The batch command line: ``blender --background --command armature_rl ...``.

The extension registers it with `bpy.utils.register_cli_command`; the same
parser and handler (`main`) serve `tools/launcher.py` for the bpy module
from PyPI, which has no Blender binary.  The engine's own commands (learn,
reach, replay, rigs, figures) come along unchanged; this adds the ones that
need Blender: draw (on our rig or a user's bone chain), write, bake, render and rig.
"""

from __future__ import annotations

import argparse

import bpy

from ..armature_rl import cli as engine_cli
from ..armature_rl.motion.timeline import MAX_FRAME
from . import chain, clap, sketch, writing
from .commands import _blender_failures, command_bake, command_render
from .options import COMMAND, IMAGE_SIZE, SAMPLES, add_bvh_option, add_denoise_option, add_output_options, add_scene_options, whole

_handle = None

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
    chain.extend_draw(draw)  # --open, --armature, --chain...: draw on a user's bone chain
    sketch.extend_draw(draw)  # --strokes-from, --svg-in: a scene's curve, text, Grease Pencil or an SVG

    bake = commands.add_parser("bake", help="bake a saved alphabet onto the rig of an existing .blend")
    bake.add_argument("--from", dest="source", required=True, help="the alphabet JSON")
    bake.add_argument("--blend", required=True, help="the .blend holding an Armature RL rig")
    bake.add_argument("--out", required=True, help="the .blend to write")
    bake.add_argument("--figures", help="only these figures of the alphabet, comma separated")
    bake.add_argument("--rig-object", help="the armature object's name, when the file holds several")
    add_bvh_option(bake)
    add_scene_options(bake)
    bake.set_defaults(handler=_blender_failures(command_bake))

    render = commands.add_parser("render", help="render a still of the board and its drawing")
    render.add_argument("--blend", required=True, help="the .blend to render")
    render.add_argument("--out", required=True, help="the PNG to write")
    render.add_argument("--frame", type=whole(0, MAX_FRAME), help="the frame (default: the last)")
    render.add_argument("--force", action="store_true")
    render.add_argument("--width", type=whole(*IMAGE_SIZE), default=960)
    render.add_argument("--height", type=whole(*IMAGE_SIZE), default=720)
    render.add_argument("--engine", choices=("CYCLES", "WORKBENCH"), default="CYCLES")
    render.add_argument("--samples", type=whole(*SAMPLES), default=16)
    add_denoise_option(render)
    render.set_defaults(handler=_blender_failures(command_render))

    chain.extend(commands)  # rig: a user's bone chain as a rig preset
    writing.extend(commands)  # write: a text, pen up between strokes
    clap.extend(commands)  # clap: two arms of a user's character, hands meeting on one frame

def make_parser() -> argparse.ArgumentParser:
    return engine_cli.make_parser(prog=COMMAND, extend=extend)

def main(argv: list[str] | None = None) -> int:
    return engine_cli.main(argv, make_parser())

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
