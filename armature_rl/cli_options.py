"""The command line's options: their types and help from the parameter specs, the rig options, the
figures the options name, the exit codes and the one-line usage error (`cli.py` builds the parser).
"""

from __future__ import annotations

import argparse
from typing import Callable

from .common.errors import ArmatureRLError
from .drawing.figures import THESIS_FIGURES, figure_from_dict, load_figure
from .core.params import ParamSpec
from .core.params import spec as param_spec
from .common.presets import read_json_file

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2


class UsageError(ArmatureRLError):
    """A mistake in the command line itself."""


class OneLineParser(argparse.ArgumentParser):
    """argparse that reports a mistake as one line and exit code 2."""

    def error(self, message: str):  # noqa: D401 - argparse's signature
        raise UsageError(f"{self.prog}: {message}")


def numbers(low: float, high: float, unit: str, above_low: bool = False,
            single: bool = False) -> Callable[[str], object]:
    """An argparse type: numbers separated by commas (one number with ``single``), each from ``low``
    to ``high`` (above ``low`` with ``above_low``), refused while parsing; ``.allowed`` says the range."""
    allowed = f"{'(' if above_low else '['}{low:g}, {high:g}] {unit}"

    def parse(text: str) -> object:
        parts = [part.strip() for part in text.split(",") if part.strip() != ""]
        try:
            values = [float(part) for part in parts]
        except ValueError:
            values = None
        if values is None or (single and len(values) != 1):
            raise argparse.ArgumentTypeError(f"expected {'a number' if single else 'numbers separated by commas'}"
                                             f" ({allowed}), got {text!r:.40}")
        for part, value in zip(parts, values):
            if not (low < value if above_low else low <= value) or not value <= high:
                raise argparse.ArgumentTypeError(f"{part:.40} is out of range: allowed {allowed}")
        return values[0] if single else values
    parse.__name__ = "number" if single else "numbers"
    parse.allowed = allowed
    return parse


# The ranges of the rig's numbers on the command line: far beyond any arm a figure is drawn
# with, and far inside what floats (and Blender's 32-bit ones) hold.
LINKS = numbers(0.0, 10_000.0, "thesis units", above_low=True)
COORDINATES = numbers(-1e6, 1e6, "thesis units")
ANGLES = numbers(-360.0, 360.0, "degrees")
STEP = numbers(param_spec("grid_step").minimum, param_spec("grid_step").maximum, "degrees", single=True)


def add_rig_options(parser: argparse.ArgumentParser, step: bool = True) -> None:
    """--rig and --links, and --step where the learning options do not bring it (the grid_step spec's range)."""
    parser.add_argument("--rig", default="arm4", help="rig preset (see 'rigs'); default arm4")
    parser.add_argument("--links", type=LINKS, help=f"link lengths a1,a2, each {LINKS.allowed}")
    if step:
        parser.add_argument("--step", type=STEP, dest="grid_step",
                            help=f"grid step for every joint, {STEP.allowed} (default: the rig preset's)")


# `--slack none` turns the slack off (the preset's value is kept without the option).
NONE = "none"


def option_type(spec: ParamSpec) -> Callable[[str], object]:
    """How an option's text becomes a value; the range is checked with the
    others by `LearningParams.validate`, in the message every layer shows."""
    def parse(text: str) -> object:
        if spec.kind == "text":
            return text
        if spec.kind == "optional_float" and text.strip().lower() == NONE:
            return NONE
        try:
            return int(text) if spec.kind == "int" else float(text)
        except ValueError:
            kind = "a whole number" if spec.kind == "int" else "a number"
            raise argparse.ArgumentTypeError(f"expected {kind} ({spec.allowed}), got {text!r:.40}") from None
    parse.__name__ = spec.kind  # what argparse names in its own messages
    return parse


def option_help(spec: ParamSpec, default: object = None) -> str:
    shown = "the preset's" if default is None else str(default)
    if spec.kind == "choice":
        meanings = "; ".join(f"{value}: {meaning}" for value, _, meaning in spec.choices)
        return f"{spec.help} ({meanings}; default: {shown})"
    return f"{spec.help}; {spec.allowed} (default: {shown})"


def add_spec_option(parser: argparse.ArgumentParser, spec: ParamSpec, default: object = None) -> None:
    """The option of one spec; without ``default`` the value is None unless given (the preset decides)."""
    if spec.kind == "choice":
        parser.add_argument(spec.cli, dest=spec.name, choices=[value for value, _, _ in spec.choices],
                            default=default, help=option_help(spec, default))
    else:
        parser.add_argument(spec.cli, dest=spec.name, type=option_type(spec), default=default,
                            help=option_help(spec, default))


def figures_from_args(args: argparse.Namespace) -> list:
    """The figures the options name, in order; a figure named twice is refused (an alphabet
    holds each once: its file would not load)."""
    if getattr(args, "alphabet", False):
        return [load_figure(name) for name in THESIS_FIGURES]
    chosen = []
    for name in (args.figures or "").split(","):
        if name.strip():
            chosen.append(load_figure(name.strip()))
    for path in getattr(args, "figure_file", None) or []:
        chosen.append(figure_from_dict(read_json_file(path)))
    if not chosen:
        raise UsageError("name figures with --figures circle,hline, a --figure-file, or use --alphabet")
    names = [figure.name for figure in chosen]
    for i, name in enumerate(names):
        if name in names[:i]:
            raise UsageError(f"figure {name!r} is named twice (by --figures or a --figure-file): "
                             f"an alphabet holds each figure once")
    return chosen


# Options whose flag is not their dest spelled with dashes.
FLAGS = {"source": "--from", "grid_step": "--step"}


def flag(dest: str) -> str:
    return FLAGS.get(dest, "--" + dest.replace("_", "-"))
