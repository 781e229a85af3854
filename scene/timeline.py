"""The timeline of a bake: its options and when each figure's poses are keyed.

`lay_out` checks every record and replays every pose with the engine
before anything in the scene changes, so a bad record is refused while the
scene is still as it was.  By default the timing follows the hand: each
action takes the time the hand needs to move its distance at ``speed``
units per second, so a long line takes longer than a short one, as a person
drawing it; ``timing = 'FRAMES'`` gives every action the same
``frames_per_action`` instead.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import Sequence

import numpy as np

from ..armature_rl.actions import replay
from ..armature_rl.errors import ArmatureRLError
from ..armature_rl.params import ParamSpec
from ..armature_rl.records import record_rig
from ..armature_rl.rig import Rig
from .convention import MAX_FRAME
from .keys import INTERPOLATIONS

# A move at a joint limit leaves the hand where it is; it still gets this share of a frame.
LEAST_FRAMES_PER_ACTION = 0.25

# The bake's options, the one source for the panel's properties and the batch command's flags.
BAKE_SPECS = (
    ParamSpec("timing", "Timing", "how long each action takes", "choice", "SPEED",
              choices=(("SPEED", "Hand Speed", "each action takes the time the hand needs at the speed below"),
                       ("FRAMES", "Frames per Action", "every action takes the same number of frames")),
              cli="--timing"),
    ParamSpec("speed", "Hand Speed", "how fast the hand moves, in thesis units per second (80 is 0.4 m/s at the "
              "presets' scale)", "float", 80.0, 1.0, 100_000.0, soft_maximum=500.0, precision=3, cli="--speed"),
    ParamSpec("frames_per_action", "Frames per Action", "frames between two poses, with timing FRAMES", "int", 6,
              1, 1000, soft_maximum=60, cli="--frames-per-action"),
    ParamSpec("start_frame", "Start Frame", "frame of the first baked pose", "int", 1, 0, MAX_FRAME,
              cli="--start-frame"),
    ParamSpec("gap_frames", "Gap", "frames between two figures baked one after the other", "int", 12, 0, 100_000,
              soft_maximum=240, cli="--gap-frames"),
    ParamSpec("interpolation", "Interpolation", "interpolation of the baked keyframes", "choice", "LINEAR",
              choices=(("CONSTANT", "Constant", "jump from pose to pose, like the grid the arm learned on"),
                       ("LINEAR", "Linear", "move each joint at constant speed between the poses"),
                       ("BEZIER", "Bezier", "ease in and out of every pose")),
              cli="--interpolation"),
    ParamSpec("thinning", "Key Thinning", "drop keys a joint's curve passes within this many degrees of "
              "anyway (as Clean Keyframes does); every vertex's pose keeps its key; 0 keeps every key",
              "float", 0.05, 0.0, 10.0, soft_maximum=1.0, precision=4, cli="--thinning"),
)
assert tuple(value for value, _label, _help in BAKE_SPECS[5].choices) == INTERPOLATIONS


@dataclass(frozen=True)
class BakeOptions:
    """How learned figures are laid on the timeline (defaults from `BAKE_SPECS`)."""

    timing: str = "SPEED"
    speed: float = 80.0
    frames_per_action: int = 6
    start_frame: int = 1
    gap_frames: int = 12
    interpolation: str = "LINEAR"
    thinning: float = 0.05
    traces: bool = True
    wipe: bool = True  # each figure's chalk goes when the next figure starts
    active_action: bool = False

    def validate(self) -> "BakeOptions":
        """These options checked against their specs (the first bad one is named)."""
        specs = {spec.name: spec for spec in BAKE_SPECS}
        checked = {f.name: specs[f.name].check(getattr(self, f.name)) for f in fields(self) if f.name in specs}
        return replace(self, **checked, traces=bool(self.traces), wipe=bool(self.wipe),
                       active_action=bool(self.active_action))


@dataclass(frozen=True)
class LaidFigure:
    """One figure placed on the timeline: its record, the rig its string replays on, its
    poses (N+1, J) and the frame of each, which of them are vertices, and its first and last frame."""

    name: str
    record: dict
    rig: Rig
    poses: np.ndarray
    frames: np.ndarray
    vertex_poses: tuple
    first: int
    last: int


def figure_name(record: dict) -> str:
    try:
        name = record["figure"]["name"]
    except (KeyError, TypeError):
        raise ArmatureRLError("a record needs figure.name") from None
    return str(name)


def action_string(record: dict) -> str:
    actions = record.get("actions") if isinstance(record, dict) else None
    if not isinstance(actions, str):
        raise ArmatureRLError(f"figure {figure_name(record)!r}: a record needs its action string 'actions'")
    return actions


def replay_record(rig: Rig, record: dict) -> np.ndarray:
    """The poses (N+1, J) in degrees of a record, replayed by the engine from its
    ``start_pose`` and ``actions`` on the grid it was learned on.  A record's own
    ``poses`` are never read: a file may lack them or hold ones that contradict its string."""
    name = figure_name(record)
    actions = action_string(record)
    try:
        start_pose = [float(angle) for angle in record["start_pose"]]
    except (KeyError, TypeError, ValueError):
        raise ArmatureRLError(f"figure {name!r}: a record needs 'start_pose', a list of angles") from None
    try:
        poses, _hand = replay(record_rig(record, rig), start_pose, actions)
    except ArmatureRLError as error:
        raise ArmatureRLError(f"figure {name!r}: {error}") from None
    return poses


def vertex_poses(record: dict) -> tuple:
    """Indices of the poses where the hand is at a vertex: the start and each segment's end.

    The string is the truth: segments of an edited record that add up to more
    actions than it has name no pose past its last."""
    ends, count = [0], 0
    for segment in record.get("segments") or []:
        actions = segment.get("actions") if isinstance(segment, dict) else None
        count += len(actions) if isinstance(actions, str) else 0
        ends.append(count)
    last = len(action_string(record))
    return tuple(sorted({end for end in ends if end <= last} | {last}))


def pose_frames(rig: Rig, poses: np.ndarray, options: BakeOptions, fps: float) -> np.ndarray:
    """Frames from the figure's first pose (0) to each pose, by the options' timing."""
    if options.timing == "FRAMES":
        return options.frames_per_action * np.arange(len(poses), dtype=float)
    hands = rig.forward_kinematics(poses)
    moves = np.linalg.norm(np.diff(hands, axis=0), axis=1) / options.speed * fps
    return np.concatenate([[0.0], np.cumsum(np.maximum(moves, LEAST_FRAMES_PER_ACTION))])


def lay_out(rig: Rig, records: Sequence[dict], options: BakeOptions, fps: float = 24.0) -> list[LaidFigure]:
    """Check every record and place it on the timeline, touching nothing in the scene.

    A figure lasts at least one frame, even with no action: Blender gives
    every NLA strip at least one frame, and the next figure must start after it.
    """
    options = options.validate()
    records = list(records)
    if not records:
        raise ArmatureRLError("no figures to bake")
    laid, seen = [], {}
    frame = options.start_frame
    for index, record in enumerate(records):
        name = figure_name(record)
        if name in seen:
            raise ArmatureRLError(f"figures {seen[name] + 1} and {index + 1} are both named {name!r}: "
                                  f"rename one (a figure's action and trace are found by its name)")
        seen[name] = index
        replay_on = record_rig(record, rig)
        poses = replay_record(rig, record)
        frames = frame + pose_frames(replay_on, poses, options, fps)
        last = max(int(np.ceil(frames[-1] - 1e-9)), frame + 1)
        if last > MAX_FRAME:
            raise ArmatureRLError(f"figure {name!r} would end at frame {last}, past Blender's last frame "
                                  f"{MAX_FRAME}: use a faster hand, fewer frames per action or fewer figures")
        laid.append(LaidFigure(name, record, replay_on, poses, frames, vertex_poses(record), frame, last))
        frame = last + options.gap_frames
    return laid
