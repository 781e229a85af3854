"""The engine's command line: ``python -m armature_rl <command>``.

Exit codes: 0 done; 1 the run failed (a figure not completed, a file that
could not be written); 2 the user's mistake, told in one line on stderr.
The Blender layer reuses `make_parser`, `add_learning_options` and
`learning_setup` for its own ``draw`` command, so both read options alike.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Callable, Sequence, TextIO

from . import __version__
from .actions import parse_action_map, replay
from .errors import ArmatureRLError, OutputError, one_line
from .figures import THESIS_FIGURES, figure_from_dict, figure_names, load_figure
from .job import LearningJob, Task, reach_task
from .params import PARAM_SPECS, SEED_SPEC, LearningParams, ParamSpec, load_params
from .presets import read_json_file
from .records import alphabet_document, dumps, figure_record
from .report import plain_table
from .rig import load_rig, rig_names
from .safe_io import check_output_path, write_text_safely
from .world import GridWorld

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2


class UsageError(ArmatureRLError):
    """A mistake in the command line itself."""


class OneLineParser(argparse.ArgumentParser):
    """argparse that reports a mistake as one line and exit code 2."""

    def error(self, message: str):  # noqa: D401 - argparse's signature
        raise UsageError(f"{self.prog}: {message}")


def numbers(text: str) -> list[float]:
    try:
        return [float(part) for part in text.split(",") if part.strip() != ""]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected numbers separated by commas, got {text!r}") from None


def add_rig_options(parser: argparse.ArgumentParser, step: bool = True) -> None:
    """--rig and --links, and --step where the learning options do not bring it (as the grid_step spec)."""
    parser.add_argument("--rig", default="arm4", help="rig preset (see 'rigs'); default arm4")
    parser.add_argument("--links", type=numbers, help="link lengths a1,a2 in thesis units")
    if step:
        parser.add_argument("--step", type=float, dest="grid_step",
                            help="grid step in degrees for every joint (default: the rig preset's)")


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
    return chosen


class TerminalProgress:
    """A one-line progress display on a terminal, a line per figure in a log."""

    def __init__(self, stream: TextIO | None = None):
        self.stream = stream if stream is not None else sys.stderr  # looked up now, not at import
        self.tty = self.stream.isatty()
        self.last_figure = None

    def __call__(self, job: LearningJob) -> None:
        if self.tty:
            bar = "#" * int(job.progress * 30)
            self.stream.write(f"\rlearning {job.current_figure:<14} [{bar:<30}] {job.progress:4.0%}")
            if job.finished:
                self.stream.write("\n")
        elif job.current_figure != self.last_figure or job.finished:
            self.stream.write(f"learning {job.current_figure} ({job.progress:.0%})\n")
        self.last_figure = job.current_figure
        self.stream.flush()


def run_learning(world: GridWorld, tasks: Sequence[Task], params: LearningParams, seed: int,
                 quiet: bool = False) -> tuple[list[dict], list]:
    """Learn the tasks with terminal progress: (records, FigureResults) in task order."""
    job = LearningJob(world, tasks, params, seed)
    if job.is_long and not quiet:
        print(f"note: this run may take about {job.estimated_seconds:.0f} s", file=sys.stderr)
    results = job.run(None if quiet else TerminalProgress())
    return [figure_record(result, world.rig) for result in results], results


def refuse_existing(paths: Sequence, force: bool, stdout: bool = True) -> None:
    """Fail before any work when an output exists or cannot be written
    (``-`` is standard output where ``stdout`` allows it, else a file name)."""
    for path in paths:
        if path is None or (path == "-" and stdout):
            continue
        try:
            check_output_path(path, force)
        except ArmatureRLError as error:
            raise UsageError(str(error)) from None


def emit_json(document: dict, target: str | None, force: bool) -> None:
    if target is None:
        return
    if target == "-":
        sys.stdout.write(dumps(document))
    else:
        write_text_safely(target, dumps(document), force)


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
    refuse_existing([args.json], args.force)
    refuse_existing([args.out], args.force, stdout=False)
    world, params = learning_setup(args)
    tasks = [Task(figure) for figure in figures_from_args(args)]
    records, _ = run_learning(world, tasks, params, args.seed, quiet=args.json == "-")
    if args.json is not None:
        emit_json(records[0] if len(records) == 1 and not args.alphabet else alphabet_document(records),
                  args.json, args.force)
    if args.out is not None:
        write_text_safely(args.out, dumps(alphabet_document(records)), args.force)
    if args.json != "-":
        print(plain_table(records), end="")
    return finish(records)


def finish(records: Sequence[dict]) -> int:
    incomplete = [r["figure"]["name"] for r in records if not r["metrics"]["complete"]]
    if incomplete:
        print(f"not completed: {', '.join(incomplete)} (segments not reached are marked in the output)",
              file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def command_reach(args: argparse.Namespace) -> int:
    refuse_existing([args.json], args.force)
    world, params = learning_setup(args)
    if len(args.goal) != 3:
        raise UsageError("--goal takes three numbers X,Y,Z")
    start = args.start if args.start is not None else [j.minimum for j in world.rig.joints]
    records, _ = run_learning(world, [reach_task(world, start, args.goal)], params, args.seed,
                              quiet=args.json == "-")
    emit_json(records[0], args.json, args.force)
    if args.json != "-":
        print(plain_table(records), end="")
    return finish(records)


def command_replay(args: argparse.Namespace) -> int:
    refuse_existing([args.json], args.force)
    rig = load_rig(args.rig, links=args.links, step=args.grid_step)
    mapping = parse_action_map(args.action_map, rig) if args.action_map else None
    poses, hand = replay(rig, args.start, args.actions, mapping)
    document = {"poses": poses.round(6).tolist(), "hand": hand.round(6).tolist()}
    if args.json is not None:
        emit_json(document, args.json, args.force)
    else:
        for pose, point in zip(poses, hand):
            print(" ".join(f"{a:g}" for a in pose), "->", " ".join(f"{c:.3f}" for c in point))
    return EXIT_OK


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
    reach.add_argument("--goal", type=numbers, required=True, help="X,Y,Z in thesis units")
    reach.add_argument("--start", type=numbers, help="start pose in degrees (default: every joint at its minimum)")
    reach.add_argument("--json", help="write the record as JSON to a file or -")
    reach.add_argument("--force", action="store_true")
    reach.set_defaults(handler=command_reach)

    replay_parser = commands.add_parser("replay", help="replay an action string from a start pose")
    add_rig_options(replay_parser)
    replay_parser.add_argument("--start", type=numbers, required=True, help="start pose in degrees")
    replay_parser.add_argument("--actions", required=True, help="the action string, e.g. 0246")
    replay_parser.add_argument("--action-map", help="digit meanings, e.g. 0=shRoll+,1=shRoll-,...")
    replay_parser.add_argument("--json", help="write {poses, hand} as JSON to a file or -")
    replay_parser.add_argument("--force", action="store_true")
    replay_parser.set_defaults(handler=command_replay)

    if extend is not None:
        extend(commands)
    return parser


def main(argv: Sequence[str] | None = None, parser: argparse.ArgumentParser | None = None) -> int:
    """Parse and run; user mistakes become one line on stderr and exit code 2."""
    parser = parser or make_parser()
    try:
        args = parser.parse_args(argv)
    except UsageError as error:
        print(one_line(error), file=sys.stderr)
        return EXIT_USAGE
    except SystemExit as done:  # --help and --version
        return int(done.code or 0)
    try:
        return args.handler(args)
    except UsageError as error:
        print(one_line(f"{parser.prog}: {error}"), file=sys.stderr)
        return EXIT_USAGE
    except OutputError as error:
        print(one_line(f"{parser.prog}: {error}"), file=sys.stderr)
        return EXIT_FAILED
    except ArmatureRLError as error:
        print(one_line(f"{parser.prog}: {error}"), file=sys.stderr)
        return EXIT_USAGE
    except OSError as error:
        print(one_line(f"{parser.prog}: {error}"), file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print(f"{parser.prog}: interrupted", file=sys.stderr)
        return 130
