"""The engine's command line: ``python -m armature_rl <command>``.

Exit codes: 0 done; 1 the run failed (a figure not completed, a file that
could not be written); 2 the user's mistake, told in one line on stderr.
The Blender layer reuses `make_parser`, `add_learning_options` and
`learning_setup` for its own ``draw`` command, so both read options alike.  The option types are
`cli_options.py`'s, running and writing the output `cli_run.py`'s, the ``write`` pieces `cli_write.py`'s.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Callable, Sequence

from . import __version__
from .core.actions import parse_action_map, replay
from .common.errors import ArmatureRLError, OutputError, one_line
from .drawing.figures import figure_names, load_figure
from .drawing.job import reach_task
from .drawing.tasks import Task
from .core.params import PARAM_SPECS, SEED_SPEC, LearningParams, load_params
from .files.records import alphabet_text, dumps, record_text
from .files.report import plain_table
from .core.rig_file import load_rig, rig_names
from .common.safe_io import write_text_safely
from .core.world import GridWorld
from .cli_options import (ANGLES, COORDINATES, EXIT_OK, EXIT_FAILED, EXIT_USAGE, NONE, OneLineParser, UsageError,
                          add_rig_options, add_spec_option, figures_from_args)
from .cli_run import check_outputs, emit_json, finish, run_learning
from .cli_write import add_text_options, letters_table, run_writing, text_setup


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
