"""The ``write`` command's pieces: the text options (from TEXT_SPECS), the layout they give, the
writing run, and the per-letter table it prints.
"""

from __future__ import annotations

import argparse

from .core.params import LearningParams
from .files.records import FigureRecord
from .core.world import GridWorld
from .writing.text_job import TEXT_SPECS, TextOptions, plan_text, write_text
from .writing.glyphs import DEFAULT_GLYPH_SET
from .cli_options import add_spec_option
from .cli_run import TerminalProgress


def add_text_options(parser: argparse.ArgumentParser) -> None:
    """The text to write and how it is laid out (from TEXT_SPECS), with the learning options."""
    parser.add_argument("text", help="the text; '\\n' (backslash n) breaks a line, and long lines break "
                        "between words at the line width")
    for spec in TEXT_SPECS:
        add_spec_option(parser, spec, default=spec.default)
    parser.add_argument("--glyphs", default=DEFAULT_GLYPH_SET, help=f"glyph set (default {DEFAULT_GLYPH_SET})")


def text_setup(args: argparse.Namespace) -> tuple[str, TextOptions]:
    """The text (its '\\n' made line breaks) and its validated options."""
    options = TextOptions(**{spec.name: getattr(args, spec.name) for spec in TEXT_SPECS}, glyphs=args.glyphs)
    return args.text.replace("\\n", "\n"), options.validate()


def run_writing(world: GridWorld, text: str, options: TextOptions, params: LearningParams, seed: int,
                quiet: bool = False) -> dict:
    """Lay the text out (refused before learning where it is out of reach), learn it with terminal
    progress and return its record."""
    from .writing.text_record import writing_record

    layout = plan_text(world.rig, text, options)
    return writing_record(write_text(world, layout, params, seed, options,
                                     progress=None if quiet else TerminalProgress()))


def letters_table(record: dict) -> str:
    """Per letter: the pen-down path's largest and mean distance from its strokes."""
    view = FigureRecord(record)
    drawing = view.drawing
    sketch = view.kind == "sketch"  # a sketch's "letters" are its strokes, numbered
    rows = [("stroke" if sketch else "letter", "line", "path max", "path mean", "strokes max", "contact")]
    for number, (letter, entry) in enumerate(zip(view.letters, drawing["letters"]), start=1):
        shown = [entry[k] for k in ("path_to_strokes_max", "path_to_strokes_mean", "strokes_to_path_max")]
        rows.append((str(number) if sketch else letter["char"], str(letter["line"] + 1),
                     *("-" if v is None else f"{v:.2f}" for v in shown),
                     f"{entry['contact_share']:.0%}"))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    summary = (f"stray chalk with the pen up: {'YES' if drawing['stray_chalk'] else 'no'} (farthest "
               f"touch from a stroke {drawing['stray_distance_max']:.2f}); learned in "
               f"{view.metrics['seconds']:.1f} s\n")
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows) + "\n" + summary
