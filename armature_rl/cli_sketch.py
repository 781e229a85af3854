"""The engine's ``draw-strokes`` command: a strokes JSON file drawn on the board as a text is written.

``python -m armature_rl draw-strokes FILE.json [--fit auto|keep|reach] [--size N] ...``; the file
is `writing.sketch.strokes_from_data`'s document.  The Blender layer's ``draw --strokes-from`` reads
the same options (`add_sketch_options`, `sketch_setup`).
"""

from __future__ import annotations

import argparse
import sys

from .cli import add_learning_options, learning_setup
from .cli_options import add_spec_option
from .cli_run import TerminalProgress, check_outputs, emit_json, finish
from .cli_write import letters_table
from .core.rig import Rig
from .core.world import GridWorld
from .core.params import LearningParams
from .files.records import record_text
from .files.report import plain_table
from .writing.sketch import SKETCH_SPECS, SketchLayout, SketchOptions, draw_sketch, load_strokes, plan_sketch


def add_sketch_options(parser: argparse.ArgumentParser) -> None:
    """How a drawing is placed and simplified (from SKETCH_SPECS)."""
    for spec in SKETCH_SPECS:
        add_spec_option(parser, spec, default=spec.default)


def sketch_setup(args: argparse.Namespace) -> SketchOptions:
    return SketchOptions(**{spec.name: getattr(args, spec.name) for spec in SKETCH_SPECS}).validate()


def planned(rig: Rig, name: str, sources, options: SketchOptions) -> SketchLayout:
    """The sketch laid out, its placement's note (fitted though not asked to) on stderr."""
    layout = plan_sketch(rig, name, sources, options)
    if layout.note:
        print(f"note: {layout.note}", file=sys.stderr)
    return layout


def run_sketch(world: GridWorld, layout: SketchLayout, options: SketchOptions, params: LearningParams, seed: int,
               quiet: bool = False) -> dict:
    """Learn the laid-out sketch with terminal progress and return its record."""
    from .writing.text_record import writing_record

    return writing_record(draw_sketch(world, layout, params, seed, options,
                                      progress=None if quiet else TerminalProgress()))


def command_draw_strokes(args: argparse.Namespace) -> int:
    check_outputs(args, ("json",), stdout=("json",), inputs=("strokes",))
    world, params = learning_setup(args)
    options = sketch_setup(args)
    name, sources = load_strokes(args.strokes)
    layout = planned(world.rig, name, sources, options)
    record = run_sketch(world, layout, options, params, args.seed, quiet=args.json == "-")
    emit_json(record_text(record), args.json, args.force)
    if args.json != "-":
        print(plain_table([record]), end="")
        print(letters_table(record), end="")
    return finish([record])


def add_draw_strokes_command(commands) -> None:
    draw = commands.add_parser("draw-strokes", help="draw the strokes of a JSON file on the board, pen up between "
                               "them (a curve, a sketch, an SVG's paths)")
    draw.add_argument("strokes", help='a JSON file: {"name": ..., "strokes": [{"points": [[x, y, z], ...], '
                      '"closed": false}, ...]} (thesis frame; [u, v] points are on the board)')
    add_sketch_options(draw)
    add_learning_options(draw)
    draw.add_argument("--json", help="write the drawing's record as JSON to a file or -")
    draw.add_argument("--force", action="store_true", help="overwrite an existing output file")
    draw.set_defaults(handler=command_draw_strokes)
