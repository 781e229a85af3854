"""The engine's command line: ``python -m armature_rl <command>``.

Exit codes: 0 done; 1 the run failed (a figure not completed, a file that
could not be written); 2 the user's mistake, told in one line on stderr.
The Blender layer reuses `make_parser`, `add_learning_options` and
`learning_setup` for its own ``draw`` command, so both read options alike.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Callable, Sequence, TextIO

from . import __version__
from .core.actions import parse_action_map, replay
from .common.errors import ArmatureRLError, OutputError, one_line
from .drawing.figures import THESIS_FIGURES, figure_from_dict, figure_names, load_figure
from .drawing import job as learning_jobs
from .drawing.job import LearningJob, reach_task
from .drawing.tasks import Task
from .core.params import PARAM_SPECS, SEED_SPEC, LearningParams, ParamSpec, load_params
from .core.params import spec as param_spec
from .common.presets import read_json_file
from .research.processes import run_in_processes
from .files.records import FigureRecord, alphabet_text, dumps, figure_record, record_text
from .files.report import plain_table
from .core.rig_file import load_rig, rig_names
from .common.safe_io import check_output_path, write_text_safely
from .core.world import GridWorld
from .writing.text_job import TEXT_SPECS, TextOptions, plan_text, write_text
from .writing.glyphs import DEFAULT_GLYPH_SET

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


def add_learning_options(parser: argparse.ArgumentParser, preset: str = "fine") -> None:
    """The rig options, ``--preset``, one option per learning parameter
    (from PARAM_SPECS) and ``--seed`` (from SEED_SPEC)."""
    add_rig_options(parser, step=False)
    parser.add_argument("--preset", default=preset, help=f"learning preset: thesis, tuned or fine (default {preset})")
    for spec in PARAM_SPECS:
        add_spec_option(parser, spec)
    add_spec_option(parser, SEED_SPEC, default=SEED_SPEC.default)


def learning_setup(args: argparse.Namespace) -> tuple[GridWorld, LearningParams]:
    """The world and the validated parameters: the preset, then the options given."""
    params = load_params(args.preset)
    overrides = {}
    for spec in PARAM_SPECS:
        value = getattr(args, spec.name, None)
        if value is not None:
            overrides[spec.name] = None if value == NONE else value
    params = LearningParams.from_dict(params.to_dict() | overrides)
    rig = load_rig(args.rig, links=args.links, step=params.grid_step)
    return GridWorld(rig), params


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


class TerminalProgress:
    """A one-line progress display on a terminal, a line per figure in a log."""

    def __init__(self, stream: TextIO | None = None):
        self.stream = stream if stream is not None else sys.stderr  # looked up now, not at import
        self.tty = self.stream.isatty()
        self.told = 0  # figures a log has had its line for
        self.announced = False

    def __call__(self, job: LearningJob) -> None:
        if self.tty:
            bar = "#" * int(job.progress * 30)
            self.stream.write(f"\rlearning {job.current_figure:<14} [{bar:<30}] {job.progress:4.0%}")
            if job.finished:
                self.stream.write("\n")
        else:  # every figure begun since the last call (a quick one may start and end between two)
            for name in job.started[self.told:]:
                self.stream.write(f"learning {name} ({job.progress:.0%})\n")
            self.told = len(job.started)
            if job.finished:
                self.stream.write(f"learned {len(job.results)} figure(s)\n")
        remaining = job.remaining_seconds()
        if remaining is not None and remaining > learning_jobs.LONG_RUN_SECONDS and not self.announced:
            # Once, measured on the work done so far: how many steps an episode takes depends on
            # what the learner finds, so a guess before the run could be off many times over.
            self.stream.write(("\n" if self.tty else "") + f"note: about {remaining:.0f} s left\n")
            self.announced = True
        self.stream.flush()


def run_learning(world: GridWorld, tasks: Sequence[Task], params: LearningParams, seed: int,
                 quiet: bool = False, workers: int = 1) -> tuple[list[dict], list]:
    """Learn the tasks with terminal progress: (records, FigureResults) in task order; what the run
    may hold in memory goes to stderr first.  ``workers`` above 1: the figures in that many forked
    processes at once (`processes`; the engine's own command line only, never inside Blender)."""
    job = LearningJob(world, tasks, params, seed)
    print(job.memory_note(), file=sys.stderr, flush=True)
    results = run_in_processes(job, workers, None if quiet else TerminalProgress())
    return [figure_record(result, world.rig) for result in results], results


# Options whose flag is not their dest spelled with dashes.
FLAGS = {"source": "--from", "grid_step": "--step"}


def flag(dest: str) -> str:
    return FLAGS.get(dest, "--" + dest.replace("_", "-"))


def _identity(path: str) -> tuple:
    """What makes two spellings of a file the same file: its absolute path with links in the
    folders resolved and, for an existing file, its device and inode (a hard link)."""
    resolved = Path(path).expanduser().absolute()
    try:
        resolved = resolved.parent.resolve() / resolved.name
        info = os.stat(resolved)
        return (str(resolved), (info.st_dev, info.st_ino))
    except (OSError, RuntimeError, ValueError):
        return (str(resolved), None)


def check_outputs(args: argparse.Namespace, outputs: Sequence[str], stdout: Sequence[str] = (),
                  inputs: Sequence[str] = ()) -> None:
    """Refuse, before any work, an output that could not be written: each named by its option
    (dest names) is checked by `safe_io.check_output_path`; ``-`` is standard output for the
    options in ``stdout`` only, and for one of them; no file is named by two outputs, or by an
    output and one of the ``inputs`` (however spelled: relative or absolute, through a link)."""
    given = [(dest, getattr(args, dest, None)) for dest in outputs]
    given = [(dest, value) for dest, value in given if value is not None]
    streams = [dest for dest, value in given if value == "-"]
    for dest in streams:
        if dest not in stdout:
            raise UsageError(f"{flag(dest)} writes a file: name one ('-', standard output, is for "
                             f"{' or '.join(flag(d) for d in stdout) or 'no option here'})")
    if len(streams) > 1:
        raise UsageError(f"{' and '.join(flag(d) for d in streams)} both write to standard output: give one a file")
    files = [(dest, value) for dest, value in given if value != "-"]
    for dest, value in files:
        try:
            check_output_path(value, args.force)
        except ArmatureRLError as error:
            raise UsageError(str(error)) from None
    seen: dict = {}
    for dest in inputs:
        value = getattr(args, dest, None)
        for path in value if isinstance(value, list) else [value] if value is not None else []:
            for key in _identity(path):
                if key is not None:
                    seen.setdefault(key, (dest, "input"))
    for dest, value in files:
        for key in _identity(value):
            if key is None:
                continue
            if key in seen:
                other, role = seen[key]
                if role == "input":
                    raise UsageError(f"{flag(dest)} {value} is the file {flag(other)} reads: "
                                     f"writing it would replace the input")
                raise UsageError(f"{flag(other)} and {flag(dest)} name the same file {value}")
            seen[key] = (dest, "output")


def emit_json(text: str, target: str | None, force: bool) -> None:
    """JSON text to a file or ``-`` (records and alphabets made by `record_text` and
    `alphabet_text`, which read them back first as their loader does)."""
    if target is None:
        return
    if target == "-":
        sys.stdout.write(text)
    else:
        write_text_safely(target, text, force)


def command_rigs(args: argparse.Namespace) -> int:
    rigs = [load_rig(name) for name in rig_names()]
    if args.json:
        print(json.dumps([r.summary() | {"name": r.name, "states": r.state_count} for r in rigs], indent=1))
        return EXIT_OK
    for rig in rigs:
        joints = ", ".join(f"{j.name} {j.minimum:g}..{j.maximum:g}" for j in rig.joints)
        print(f"{rig.id}: {rig.name}; {rig.state_count} states, {rig.action_count} actions; {joints}")
    return EXIT_OK


def command_figures(args: argparse.Namespace) -> int:
    figures = [load_figure(name) for name in figure_names()]
    if args.json:
        print(json.dumps([{"name": f.name, "points": [list(p) for p in f.points],
                           "definition": f.definition} for f in figures], indent=1))
        return EXIT_OK
    for figure in figures:
        print(f"{figure.name}: {figure.definition.get('kind')}, {len(figure.points)} vertices"
              f"{' - ' + figure.definition['description'] if figure.definition.get('description') else ''}")
    return EXIT_OK


def command_learn(args: argparse.Namespace) -> int:
    check_outputs(args, ("json", "out"), stdout=("json",), inputs=("figure_file",))
    world, params = learning_setup(args)
    tasks = [Task(figure) for figure in figures_from_args(args)]
    records, _ = run_learning(world, tasks, params, args.seed, quiet=args.json == "-",
                              workers=getattr(args, "workers", 1))  # `--workers`: `__main__`'s parser only
    if args.json is not None:
        emit_json(record_text(records[0]) if len(records) == 1 and not args.alphabet else alphabet_text(records),
                  args.json, args.force)
    if args.out is not None:
        write_text_safely(args.out, alphabet_text(records), args.force)
    if args.json != "-":
        print(plain_table(records), end="")
    return finish(records)


def finish(records: Sequence[dict]) -> int:
    incomplete = [r for r in map(FigureRecord, records) if not r.complete]
    if incomplete:
        print(f"not completed: {', '.join(r.name for r in incomplete)} (segments not reached are marked in the "
              f"output)", file=sys.stderr)
        for record in incomplete:
            if record.metrics.get("corridor_note"):
                print(f"  {record.name}: {record.metrics['corridor_note']}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def command_reach(args: argparse.Namespace) -> int:
    check_outputs(args, ("json",), stdout=("json",))
    world, params = learning_setup(args)
    if len(args.goal) != 3:
        raise UsageError("--goal takes three numbers X,Y,Z")
    start = args.start if args.start is not None else [j.minimum for j in world.rig.joints]
    records, _ = run_learning(world, [reach_task(world, start, args.goal)], params, args.seed,
                              quiet=args.json == "-")
    emit_json(record_text(records[0]), args.json, args.force)
    if args.json != "-":
        print(plain_table(records), end="")
    return finish(records)


def command_replay(args: argparse.Namespace) -> int:
    check_outputs(args, ("json",), stdout=("json",))
    rig = load_rig(args.rig, links=args.links, step=args.grid_step)
    if args.action_map is not None and not args.action_map.strip():
        # An empty value is a mistake (an unset shell variable), not a request for the default map.
        raise UsageError("--action-map is empty: give digit meanings like 0=shRoll+,1=shRoll-, or leave "
                         "the flag out for the rig's own map")
    mapping = parse_action_map(args.action_map, rig) if args.action_map is not None else None
    poses, hand = replay(rig, args.start, args.actions, mapping)
    document = {"poses": poses.round(6).tolist(), "hand": hand.round(6).tolist()}
    if args.json is not None:
        emit_json(dumps(document), args.json, args.force)
    else:
        for pose, point in zip(poses, hand):
            print(" ".join(f"{a:g}" for a in pose), "->", " ".join(f"{c:.3f}" for c in point))
    return EXIT_OK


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
    rows = [("letter", "line", "path max", "path mean", "strokes max", "contact")]
    for letter, entry in zip(view.letters, drawing["letters"]):
        shown = [entry[k] for k in ("path_to_strokes_max", "path_to_strokes_mean", "strokes_to_path_max")]
        rows.append((letter["char"], str(letter["line"] + 1), *("-" if v is None else f"{v:.2f}" for v in shown),
                     f"{entry['contact_share']:.0%}"))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    summary = (f"stray chalk with the pen up: {'YES' if drawing['stray_chalk'] else 'no'} (farthest "
               f"touch from a stroke {drawing['stray_distance_max']:.2f}); learned in "
               f"{view.metrics['seconds']:.1f} s\n")
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows) + "\n" + summary


def command_write(args: argparse.Namespace) -> int:
    check_outputs(args, ("json",), stdout=("json",))
    world, params = learning_setup(args)
    text, options = text_setup(args)
    record = run_writing(world, text, options, params, args.seed, quiet=args.json == "-")
    emit_json(record_text(record), args.json, args.force)
    if args.json != "-":
        print(plain_table([record]), end="")
        print(letters_table(record), end="")
    return finish([record])


def make_parser(prog: str = "armature_rl",
                extend: Callable[[argparse._SubParsersAction], None] | None = None) -> OneLineParser:
    parser = OneLineParser(prog=prog, description="Armature RL: the thesis's arms learn to draw "
                           "(Q-learning on a joint grid, the Alphabet of Movement).")
    parser.add_argument("--version", action="version", version=f"armature_rl {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineParser)
    commands.required = True

    rigs = commands.add_parser("rigs", help="list the rig presets")
    rigs.add_argument("--json", action="store_true")
    rigs.set_defaults(handler=command_rigs)

    figures = commands.add_parser("figures", help="list the figure presets")
    figures.add_argument("--json", action="store_true")
    figures.set_defaults(handler=command_figures)

    learn = commands.add_parser("learn", help="learn figures segment by segment (sec. 6.2)")
    add_learning_options(learn)
    learn.add_argument("--figures", "--figure", dest="figures", help="figure presets, comma separated")
    learn.add_argument("--figure-file", action="append", help="a figure JSON file (repeatable)")
    learn.add_argument("--alphabet", action="store_true", help="the thesis's seven figures")
    learn.add_argument("--json", help="write the record (one figure) or alphabet as JSON to a file or -")
    learn.add_argument("--out", help="save the alphabet knowledge base to this JSON file")
    learn.add_argument("--force", action="store_true", help="overwrite existing output files")
    learn.set_defaults(handler=command_learn)

    reach = commands.add_parser("reach", help="learn to move the hand from a start pose to a goal (sec. 5.3)")
    # The corridor method of `fine` draws on the board; the reach task of sec. 5.3 is the thesis's own.
    add_learning_options(reach, preset="tuned")
    reach.add_argument("--goal", type=COORDINATES, required=True, help=f"X,Y,Z, each {COORDINATES.allowed}")
    reach.add_argument("--start", type=ANGLES, help=f"start pose, each angle {ANGLES.allowed} (default: every "
                       f"joint at its minimum)")
    reach.add_argument("--json", help="write the record as JSON to a file or -")
    reach.add_argument("--force", action="store_true")
    reach.set_defaults(handler=command_reach)

    replay_parser = commands.add_parser("replay", help="replay an action string from a start pose")
    add_rig_options(replay_parser)
    replay_parser.add_argument("--start", type=ANGLES, required=True, help=f"start pose, each angle {ANGLES.allowed}")
    replay_parser.add_argument("--actions", required=True, help="the action string, e.g. 0246")
    replay_parser.add_argument("--action-map", help="digit meanings, e.g. 0=shRoll+,1=shRoll-,...")
    replay_parser.add_argument("--json", help="write {poses, hand} as JSON to a file or -")
    replay_parser.add_argument("--force", action="store_true")
    replay_parser.set_defaults(handler=command_replay)

    if extend is not None:
        extend(commands)
    if "write" not in commands.choices:  # the Blender layer's own write also bakes and exports
        write = commands.add_parser("write", help="write a text on the board, pen up between strokes (sec. 7.2.2)")
        add_text_options(write)
        add_learning_options(write)
        write.add_argument("--json", help="write the text's record as JSON to a file or -")
        write.add_argument("--force", action="store_true", help="overwrite an existing output file")
        write.set_defaults(handler=command_write)
    return parser


# What each failure of a command says on stderr and its exit code, the first kind that matches: an
# output that could not be written is a failed run, any other of our errors the user's mistake.
FAILURES: tuple[tuple[type, Callable[[BaseException], str], int], ...] = (
    (UsageError, str, EXIT_USAGE),
    (OutputError, str, EXIT_FAILED),
    (ArmatureRLError, str, EXIT_USAGE),
    (OSError, str, EXIT_FAILED),
    # The estimate before learning is an upper bound, not a guarantee.
    (MemoryError, lambda _error: "out of memory: use a coarser --step, fewer --episodes or the corridor method",
     EXIT_FAILED),
    (KeyboardInterrupt, lambda _error: "interrupted", 130),
)


_default_parser: OneLineParser | None = None


def default_parser() -> OneLineParser:
    """`make_parser()`, built once: its options come from static metadata (PARAM_SPECS, SEED_SPEC,
    TEXT_SPECS), its defaults are immutable (``--figure-file`` appends to a fresh list each parse) and
    argparse keeps no state between parses, so every call of `main` without a parser reuses it (building
    one took about 8 ms, most of a short command's time)."""
    global _default_parser
    if _default_parser is None:
        _default_parser = make_parser()
    return _default_parser


def main(argv: Sequence[str] | None = None, parser: argparse.ArgumentParser | None = None) -> int:
    """Parse and run; user mistakes become one line on stderr and exit code 2."""
    parser = parser or default_parser()
    try:
        args = parser.parse_args(argv)
    except UsageError as error:
        print(one_line(error), file=sys.stderr)
        return EXIT_USAGE
    except SystemExit as done:  # --help and --version
        return int(done.code or 0)
    try:
        return args.handler(args)
    except (ArmatureRLError, OSError, MemoryError, KeyboardInterrupt) as error:
        message, code = next((said(error), code) for kind, said, code in FAILURES if isinstance(error, kind))
        print(one_line(f"{parser.prog}: {message}"), file=sys.stderr)
        return code
