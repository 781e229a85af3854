"""The batch command's options beyond the engine's: the bake's (from `BAKE_SPECS`), the outputs,
and the checks every command makes before any work."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from ..armature_rl import cli_options as engine_cli_options
from ..armature_rl import cli_run as engine_cli_run
from ..armature_rl.common.errors import ArmatureRLError
from ..armature_rl.core.rig import Rig
from ..armature_rl.motion.timing import arc_length, human_frames
from ..scene.convention import check_output
from ..scene.export import FBX_TAKES
from ..armature_rl.motion.timeline import BAKE_SPECS, LEARNED_ONLY, MAX_FRAME, BakeOptions

COMMAND = "armature_rl"

# Ranges of the rendering options: what Blender's properties hold.
IMAGE_SIZE = (4, 16384)

SAMPLES = (1, 65536)

STILL_SIZE = (960, 720)  # --render's and --sheet's size unless --width/--height say otherwise
VIDEO_SIZE = (360, 270)  # --video's when neither is given (a video renders every frame: small by default)


def still_size(args) -> tuple[int, int]:
    """The size of the stills (--render, --sheet's whole): --width and --height, else `STILL_SIZE`."""
    return (args.width or STILL_SIZE[0], args.height or STILL_SIZE[1])


def video_size(args) -> tuple[int, int]:
    """The video's size: the stills' when --width or --height is given, else `VIDEO_SIZE`."""
    return still_size(args) if (args.width or args.height) else VIDEO_SIZE

def whole(low: int, high: int):
    """An argparse type: a whole number from ``low`` to ``high``, refused while parsing."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or not low <= value <= high:
            raise argparse.ArgumentTypeError(f"expected a whole number from {low} to {high}, got {text!r:.40}")
        return value
    parse.__name__ = "whole number"
    return parse

# Every option naming a file: made absolute once, as given, before any work (a .blend
# opened later must not change what a relative path means).
PATH_OPTIONS = ("scene", "blend", "out", "fbx", "bvh", "glb", "render", "svg", "sheet", "video", "report", "report_md", "curves",
                "save_alphabet", "source", "json", "figure_file")

def absolute_paths(args: argparse.Namespace) -> None:
    for name in PATH_OPTIONS:
        value = getattr(args, name, None)
        if isinstance(value, list):
            setattr(args, name, [str(Path(v).expanduser().absolute()) for v in value])
        elif isinstance(value, str) and value != "-":
            setattr(args, name, str(Path(value).expanduser().absolute()))

def add_scene_options(parser: argparse.ArgumentParser) -> None:
    """One option per bake spec (the panel's Bake settings), then ``--force``."""
    for spec in BAKE_SPECS:
        if spec.kind == "choice":  # `--timing human` as well as HUMAN: the values are Blender's enum names
            values = [value for value, _label, _help in spec.choices]
            parser.add_argument(spec.cli, dest=spec.name, type=_any_case(values), choices=values,
                                default=spec.default, help=engine_cli_options.option_help(spec, spec.default))
        else:
            engine_cli_options.add_spec_option(parser, spec, default=spec.default)
    parser.add_argument("--no-wipe", dest="wipe", action="store_false",
                        help="keep every figure's chalk on the board (default: wipe it when the next starts)")
    parser.add_argument("--force", action="store_true", help="overwrite existing output files")

def _any_case(values: list):
    """An argparse type: one of ``values`` whatever its case (argparse's ``choices`` then names them)."""
    def parse(text: str) -> str:
        return next((value for value in values if value.lower() == text.lower()), text)
    parse.__name__ = "choice"
    return parse

def bake_options(args: argparse.Namespace) -> BakeOptions:
    """The bake's options from the command line, checked against their specs."""
    for spec in BAKE_SPECS:
        try:
            spec.check(getattr(args, spec.name))
        except ArmatureRLError:
            raise engine_cli_options.UsageError(f"{spec.cli} {getattr(args, spec.name)!r:.40} is out of range: "
                                        f"allowed {spec.allowed}") from None
    if args.motion == "SMOOTH":  # an option the smooth motion does not read is never silently ignored
        ignored = [spec.cli for spec in BAKE_SPECS
                   if spec.name in LEARNED_ONLY and getattr(args, spec.name) != spec.default]
        if ignored:
            raise engine_cli_options.UsageError(
                f"{', '.join(ignored)} {'applies' if len(ignored) == 1 else 'apply'} to the learned motion: add "
                f"--motion learned (the default smooth motion times and keys itself at --speed)")
    return BakeOptions(**{spec.name: getattr(args, spec.name) for spec in BAKE_SPECS}, wipe=args.wipe).validate()

def add_output_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--fbx", help="export FBX with the baked animation")
    parser.add_argument("--fbx-takes", choices=FBX_TAKES, default="SCENE",
                        help="SCENE: one take of the whole timeline (default); FIGURES: a take per figure")
    add_bvh_option(parser)
    parser.add_argument("--glb", help="export glTF binary")
    parser.add_argument("--render", help="render a PNG of the board at the last frame")
    parser.add_argument("--svg", help="write what the chalk drew (the pen-down path) as SVG")
    parser.add_argument("--sheet", help="render a PNG contact sheet: a tile per figure with its name")
    parser.add_argument("--video", help="render an MP4 video of the drawing (Workbench)")
    parser.add_argument("--video-step", type=whole(1, 1000), default=2,
                        help="render every Nth frame of the video, played in real time (default 2)")
    parser.add_argument("--video-figure", help="the video shows only this figure (default: all of them)")
    parser.add_argument("--width", type=whole(*IMAGE_SIZE), help=f"image width in pixels, of the stills and the "
                        f"video (default {STILL_SIZE[0]}, the video {VIDEO_SIZE[0]})")
    parser.add_argument("--height", type=whole(*IMAGE_SIZE), help=f"image height in pixels, of the stills and the "
                        f"video (default {STILL_SIZE[1]}, the video {VIDEO_SIZE[1]})")
    parser.add_argument("--engine", choices=("CYCLES", "WORKBENCH"), default="CYCLES")
    parser.add_argument("--samples", type=whole(*SAMPLES), default=16, help="Cycles samples (default 16)")
    add_denoise_option(parser)


def add_bvh_option(parser) -> None:
    parser.add_argument("--bvh", help="export the armature's baked animation as BVH (motion capture), by "
                        "Blender's own exporter")


def add_denoise_option(parser) -> None:
    parser.add_argument("--denoise", action="store_true",
                        help="denoise the Cycles renders with OpenImageDenoise (shipped with Blender): "
                             "then a few samples are enough, e.g. --samples 4")

def check_numbers(args) -> None:
    """Refuse, before any work, a bake option out of its range (the others are checked while parsing)."""
    if hasattr(args, "timing"):
        bake_options(args)

# The files the scene layer writes, by option, with the suffix each needs.
OUTPUT_SUFFIXES = {"blend": (".blend",), "out": (".blend",), "fbx": (".fbx",), "bvh": (".bvh",), "glb": (".glb",), "render": (".png",),
                   "svg": (".svg",), "sheet": (".png",), "video": (".mp4",)}

def check_outputs(args, scene_options: dict, text_options: tuple = ()) -> None:
    """Refuse, before any work, an output that could not be written: the engine's one check
    (`cli.check_outputs`: an existing file without --force, a folder that does not exist, one
    file named twice, an input named as an output), then the suffix each scene output needs."""
    engine_cli_run.check_outputs(args, (*scene_options, *text_options), inputs=("source", "figure_file"))
    for option, suffixes in scene_options.items():
        value = getattr(args, option, None)
        if value is not None:
            check_output(value, force=args.force, suffixes=suffixes)

def check_video_figure(args, names: list) -> None:
    if args.video_figure and args.video_figure not in names:
        raise engine_cli_options.UsageError(f"--video-figure {args.video_figure!r} is not among the figures drawn: "
                                    f"{', '.join(names)}")

# The learned path is longer than the ideal one (the grid zigzags around it, 1.76 times on `fine`'s
# circle) but may cut a corner within the tolerance: 0.8 of the ideal path's time is a floor of the bake's.
IDEAL_SHARE = 0.8
FACTORY_FPS = 24.0  # the frame rate of the scene our rig is built in (Blender's factory settings)


def check_room(args, paths: list, fps: float = FACTORY_FPS) -> None:
    """Refuse, before any learning, a --start-frame too near Blender's last frame for the bake of the
    ideal ``paths`` (per figure: its points (n, 3) in thesis units and the pen per point, or None): the
    bake's own check (`timeline.lay_out`) comes after the learning."""
    options = bake_options(args)
    frames = []
    for hands, pen in paths:
        if options.timing == "FRAMES":
            frames.append(float(options.frames_per_action))
        elif options.timing == "SPEED":
            frames.append(arc_length(hands)[-1] / options.speed * fps)
        else:
            timed = human_frames(hands, pen, options.speed, fps)
            frames.append(timed.frames[-1] + timed.holds[-1])
    need = int(sum(max(IDEAL_SHARE * f, 1.0) for f in frames)) + options.gap_frames * (len(paths) - 1)
    if options.start_frame + need > MAX_FRAME:
        raise engine_cli_options.UsageError(
            f"--start-frame {options.start_frame} leaves {MAX_FRAME - options.start_frame} frames before Blender's "
            f"last frame {MAX_FRAME}, and the bake needs at least {need}: start at frame "
            f"{max(MAX_FRAME - need, 0)} or earlier, or give a faster --speed")


def figure_path(figure, board_z: float) -> tuple:
    """A figure's ideal path for `check_room`: its outline on the board, pen down throughout."""
    outline = figure.outline()
    return np.column_stack([outline, np.full(len(outline), float(board_z))]), None


def text_path(layout, lift: float) -> tuple:
    """A laid-out text's ideal path for `check_room`: its strokes, pen up ``lift`` in front of the board
    between two."""
    points, pen = [], []
    for stroke in layout.strokes():
        if points:
            lifted = np.array([points[-1][-1], stroke[0]]) - [0.0, 0.0, lift]
            points.append(lifted)
            pen += [False, False]
        points.append(stroke)
        pen += [True] * len(stroke)
    return np.concatenate(points), pen


LEARNED_SUFFIX = ".learned.json"  # the learned records beside --blend when no option names their file


def learned_beside(blend: str, force: bool) -> Path:
    """Where the learned records go when no option names a file: beside --blend (``OUT.learned.json``),
    under a name not taken (``OUT.learned-2.json``, ...) unless --force allows replacing it."""
    stem = Path(blend).with_suffix("")
    for number in range(1, 1000):
        path = stem.parent / f"{stem.name}{'' if number == 1 else f'-{number}'}{LEARNED_SUFFIX}"
        if force or not (path.exists() or path.is_symlink()):
            return path
    raise ArmatureRLError(f"{stem}{LEARNED_SUFFIX}: a thousand files of that name are there already")


def refuse_chain_rig(rig: Rig, command: str) -> None:
    """Refuse, before any learning, a rig the ``rig`` command wrote from a bone chain: its frame is the
    user's armature's, so on a rig of ours its chalk floated 1.2 to 1.9 m above our board."""
    if rig.chain is None:
        return
    first, last = rig.chain.bones[0].name, rig.chain.bones[-1].name
    if rig.id.count(":") < 2:  # a chain rig of its own (bench/rigs/arm7.json), no armature's: the same float
        engine = {"write": "write"}.get(command, "learn or draw-strokes")
        raise engine_cli_options.UsageError(
            f"rig {rig.id!r} is a chain rig no armature of a scene holds: Blender's {command} bakes arm2, arm4 or "
            f"a chain of your armature (--open SCENE.blend --armature OBJECT --chain {first}:{last}); learn on "
            f"{rig.id!r} without Blender: python -m armature_rl {engine} --rig RIG.json")
    armature = rig.id.split(":", 1)[0]
    raise engine_cli_options.UsageError(
        f"rig {rig.id!r} is a bone chain of your armature (the rig command's): {command} it on that chain, "
        f"with --open SCENE.blend --armature {armature} --chain {first}:{last} instead of --rig")
