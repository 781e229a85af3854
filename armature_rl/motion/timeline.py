"""The timeline of a bake: its options, and everything the scene needs to key each figure.

`lay_out` checks every record, replays every pose and times it, once, and
hands the scene layer one `LaidFigure` per record: poses, their frames and
rests, the pen state, the vertices' poses, the contact distance, the guides
for the board and the strokes the chalk is judged against.  The scene writes
keys, traces and guides from it and never asks the engine again for what the
record holds; a bad record is refused before anything in the scene changes.  By default the timing is a person's
(``timing = 'HUMAN'``, `armature_rl.motion.timing`): pen down the tip's speed
follows the two-thirds power law along the path it draws, pen-up moves and
reaches are minimum-jerk moves, and the hand rests a moment at sharp corners
and where the chalk lands; each run of moves takes the time the hand needs
at ``speed`` units per second, as with ``'SPEED'``, where every action takes
the time its own distance needs at that speed; ``'FRAMES'`` gives every
action the same ``frames_per_action`` instead.  The poses are the learned
ones whatever the timing: only their frames change.

That is the ``motion = 'LEARNED'`` bake, the raw learned path.  By default (``'SMOOTH'``) each figure
also gets the motion stage's `PlayedMotion` (`armature_rl.motion.stage.play_motion`), computed here
once, on the figure's frames: the hand on the ideal strokes, on the board pen down, human timing,
sparse Bezier keys; the figure then lasts as long as that motion, and the scene keys it.  The learned
strings stay as they are: they choose the posture and show the path is reachable.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import Mapping, Sequence

import numpy as np

from ..common.errors import ArmatureRLError
from ..core.actions import replay
from ..core.params import ParamSpec
from ..core.rig import Rig
from ..drawing.chalk import pen_at_frames
from ..drawing.figures import figure_from_dict
from ..files.records import FigureRecord, record_rig
from .stage import MotionSettings, PlayedMotion, play_motion, shifted
from .timing import human_frames

MAX_FRAME = 1048574  # Blender's Scene.frame_end hard maximum
INTERPOLATIONS = ("CONSTANT", "LINEAR", "BEZIER")  # Blender's keyframe interpolations a bake offers

# A move at a joint limit leaves the hand where it is; it still gets this share of a frame.
LEAST_FRAMES_PER_ACTION = 0.25

MOTIONS = ("SMOOTH", "LEARNED")
# The bake options only the LEARNED motion reads: the smooth motion times and keys itself at the speed.
LEARNED_ONLY = ("timing", "frames_per_action", "interpolation", "thinning", "key_tolerance")

# The bake's options, the one source for the panel's properties and the batch command's flags.
BAKE_SPECS = (
    ParamSpec("motion", "Motion", "what the hand plays", "choice", "SMOOTH",
              choices=(("SMOOTH", "Smooth", "the learned path cleaned up as motion capture is: the chalk on the "
                                            "ideal strokes, the tip on the board pen down, a person's timing, "
                                            "sparse Bezier keys (the learned poses choose the posture; timing, "
                                            "interpolation and the key options below apply to Learned only)"),
                       ("LEARNED", "Learned", "the raw learned poses, one key per action, as the grid learned them")),
              cli="--motion"),
    ParamSpec("timing", "Timing", "how long each action takes", "choice", "HUMAN",
              choices=(("HUMAN", "Human", "a person's timing at the speed below on average: slower in tight curves "
                                          "(the two-thirds power law), pen-up moves that start and end at rest "
                                          "(minimum jerk), a short rest at sharp corners and where the chalk lands"),
                       ("SPEED", "Hand Speed", "each action takes the time the hand needs at the speed below"),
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
    ParamSpec("key_tolerance", "Key Tolerance", "keep the fewest keys per joint (linear and Bezier) that keep the "
              "tip as played within this many thesis units of the learned path, and half as many along it of "
              "where the timing has it, touching the board where it does (0.5 is half the chalk radius), on our "
              "arm and on a chain; 0 keeps the grid staircase, "
              "thinned by Key Thinning (Key Thinning 0 keeps every key)", "float", 0.5, 0.0, 10.0, soft_maximum=2.0, precision=3,
              cli="--key-tolerance"),
    ParamSpec("look", "Look and Sway", "on our rig, the head turns to look at the chalk and the free arm sways "
              "relaxed (a user's chain: only the Look Bone named)", "choice", "ON",
              choices=(("ON", "On", "the head follows the chalk with a person's lag, the free arm hangs relaxed"),
                       ("OFF", "Off", "the head and the free arm stay as built")),
              cli="--look"),
    ParamSpec("look_bone", "Look Bone", "on a user's chain, the head bone keyed to look at the chalk (its rest "
              "faces the armature's -Y, as Rigify's do); empty: no bone outside the chain is keyed", "text", "",
              cli="--look-bone"),
)
assert tuple(value for value, _label, _help in BAKE_SPECS[6].choices) == INTERPOLATIONS
assert tuple(value for value, _label, _help in BAKE_SPECS[0].choices) == MOTIONS


@dataclass(frozen=True)
class BakeOptions:
    """How learned figures are laid on the timeline (defaults from `BAKE_SPECS`)."""

    motion: str = "SMOOTH"
    timing: str = "HUMAN"
    speed: float = 80.0
    frames_per_action: int = 6
    start_frame: int = 1
    gap_frames: int = 12
    interpolation: str = "LINEAR"
    thinning: float = 0.05
    key_tolerance: float = 0.5
    look: str = "ON"
    look_bone: str = ""
    traces: bool = True
    wipe: bool = True  # each figure's chalk goes when the next figure starts
    active_action: bool = False

    def validate(self) -> "BakeOptions":
        """These options checked against their specs (the first bad one is named)."""
        specs = {spec.name: spec for spec in BAKE_SPECS}
        checked = {f.name: specs[f.name].check(getattr(self, f.name)) for f in fields(self) if f.name in specs}
        return replace(self, **checked, traces=bool(self.traces), wipe=bool(self.wipe),
                       active_action=bool(self.active_action))


Guide = tuple[str, np.ndarray]  # (name, points (m, 2) on the board)


@dataclass(frozen=True)
class LaidFigure:
    """One figure placed on the timeline, with everything its bake needs: its record, the rig its
    string replays on, its poses (N+1, J) and the frame each is reached, how long each rests
    (HUMAN timing; zeros otherwise), which poses are vertices, its first and last frame, the pen
    state per pose (a written text's; None for a figure, drawn pen down), the contact distance, the
    board's guides and the strokes the chalk is judged against (None for a reach); with the smooth
    motion, ``played``: what the keys play (its frames from ``first`` to ``last``), else None."""

    name: str
    record: FigureRecord
    rig: Rig
    poses: np.ndarray
    frames: np.ndarray
    vertex_poses: tuple
    first: int
    last: int
    holds: np.ndarray
    pen: np.ndarray | None
    contact: float
    guides: tuple[Guide, ...]
    ideal: tuple[np.ndarray, ...] | None
    played: PlayedMotion | None = None

    def keys(self) -> tuple[np.ndarray, np.ndarray]:
        """(frames, pose index) of every key: one per pose, and a second at the end of a pose's rest."""
        if not np.any(self.holds > 0):
            return self.frames, np.arange(len(self.frames))
        held = self.holds > 0
        index = np.repeat(np.arange(len(self.frames)), np.where(held, 2, 1))
        second = np.concatenate([[False], index[1:] == index[:-1]])
        frames = self.frames[index] + np.where(second, self.holds[index], 0.0)
        return frames, index

    def pen_down_at(self, frames: np.ndarray) -> np.ndarray | None:
        """The pen state at any frames (`chalk.pen_at_frames`), None for a figure (pen down throughout);
        of the played motion's frames when there is one."""
        if self.played is not None and self.pen is not None:
            return pen_at_frames(self.played.pen, self.played.frames, frames)
        return pen_at_frames(self.pen, self.frames, frames)


def figure_name(record: FigureRecord) -> str:
    try:
        return record.name
    except (KeyError, TypeError):
        raise ArmatureRLError("a record needs figure.name") from None


def action_string(record: FigureRecord) -> str:
    actions = record.data.get("actions") if isinstance(record.data, Mapping) else None
    if not isinstance(actions, str):
        raise ArmatureRLError(f"figure {figure_name(record)!r}: a record needs its action string 'actions'")
    return actions


def replay_record(rig: Rig, record: FigureRecord) -> np.ndarray:
    """The poses (N+1, J) in degrees of a record, replayed by the engine from its
    ``start_pose`` and ``actions`` on the grid it was learned on.  A record's own
    ``poses`` are never read: a file may lack them or hold ones that contradict its string."""
    name = figure_name(record)
    actions = action_string(record)
    try:
        start_pose = [float(angle) for angle in record.data["start_pose"]]
    except (KeyError, TypeError, ValueError):
        raise ArmatureRLError(f"figure {name!r}: a record needs 'start_pose', a list of angles") from None
    try:
        poses, _hand = replay(record_rig(record.data, rig), start_pose, actions)
    except ArmatureRLError as error:
        raise ArmatureRLError(f"figure {name!r}: {error}") from None
    return poses


def vertex_poses(record: FigureRecord) -> tuple:
    """Indices of the poses where the hand is at a vertex: the start and each segment's end.

    The string is the truth: segments of an edited record that add up to more
    actions than it has name no pose past its last."""
    ends, count = [0], 0
    for segment in record.data.get("segments") or []:
        actions = segment.get("actions") if isinstance(segment, dict) else None
        count += len(actions) if isinstance(actions, str) else 0
        ends.append(count)
    last = len(action_string(record))
    return tuple(sorted({end for end in ends if end <= last} | {last}))


def figure_outline(record: FigureRecord) -> Guide:
    """(name, outline (m, 2) on the board) of a record's figure, from its definition."""
    try:
        outline = figure_from_dict(dict(record.definition, name=record.name)).outline()
    except ArmatureRLError:  # a definition this version cannot read: the vertices still show the figure
        try:
            outline = np.asarray(record.vertices, dtype=float).reshape(-1, 3)[:, :2]
        except (KeyError, TypeError, ValueError):  # nor vertices: a record made by hand bakes without a guide
            outline = np.zeros((0, 2))
    return record.name, outline


def letter_strokes(record: FigureRecord) -> list[np.ndarray]:
    """A written text's letters' ideal strokes (m, 2) on the board, in writing order."""
    return [np.asarray(stroke, dtype=float)[:, :2] for letter in record.letters for stroke in letter["strokes"]]


def record_guides(record: FigureRecord) -> tuple[Guide, ...]:
    """The guides of a record: its figure's outline, or each stroke of a written text's letters."""
    if record.letters is not None:
        return tuple((f"{record.name} {number}", stroke)
                     for number, stroke in enumerate(letter_strokes(record), start=1))
    return (figure_outline(record),)


def ideal_strokes(record: FigureRecord) -> tuple[np.ndarray, ...] | None:
    """The figure the chalk is judged against, polylines in the board's plane: a text's strokes, a
    figure's outline; None for a reach (no chalk) or a record whose figure cannot be read."""
    try:
        if record.letters:
            return tuple(letter_strokes(record))
        if record.kind == "reach" or not record.definition:
            return None
        return (figure_from_dict(dict(record.definition)).outline()[:, :2],)
    except (ArmatureRLError, KeyError, TypeError, ValueError):
        return None


def pose_frames(rig: Rig, poses: np.ndarray, options: BakeOptions, fps: float,
                record: FigureRecord | None = None) -> np.ndarray:
    """Frames from the figure's first pose (0) to each pose, by the options' timing (when each is reached)."""
    return pose_timing(rig, poses, options, fps, record)[0]


def pose_timing(rig: Rig, poses: np.ndarray, options: BakeOptions, fps: float,
                record: FigureRecord | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(frames, holds): when each pose is reached from the first (0), and how long it rests there.

    HUMAN reads the record's pen (a written text) and whether it is a reach
    (one minimum-jerk move); a figure is drawn with the pen down throughout.
    """
    holds = np.zeros(len(poses))
    if options.timing == "FRAMES":
        return options.frames_per_action * np.arange(len(poses), dtype=float), holds
    hands = rig.forward_kinematics(poses)
    if options.timing == "HUMAN":
        reach = record is not None and record.kind == "reach"
        timed = human_frames(hands, record.pen if record is not None else None, options.speed, fps, reach=reach)
        return timed.frames, timed.holds
    moves = np.linalg.norm(np.diff(hands, axis=0), axis=1) / options.speed * fps
    return np.concatenate([[0.0], np.cumsum(np.maximum(moves, LEAST_FRAMES_PER_ACTION))]), holds


def lay_out(rig: Rig, records: Sequence[FigureRecord], options: BakeOptions, fps: float = 24.0) -> list[LaidFigure]:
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
        if not isinstance(record, FigureRecord):
            raise TypeError(f"lay_out takes FigureRecord, got {type(record).__name__}")
        name = figure_name(record)
        if name in seen:
            raise ArmatureRLError(f"figures {seen[name] + 1} and {index + 1} are both named {name!r}: "
                                  f"rename one (a figure's action and trace are found by its name)")
        seen[name] = index
        laid.append(_laid_figure(rig, record, options, fps, frame))
        frame = laid[-1].last + options.gap_frames
    return laid


def _laid_figure(rig: Rig, record: FigureRecord, options: BakeOptions, fps: float, frame: int) -> LaidFigure:
    name = record.name
    replay_on = record_rig(record.data, rig)
    poses = replay_record(rig, record)
    try:
        offsets, holds = pose_timing(replay_on, poses, options, fps, record)
    except ArmatureRLError as error:
        raise ArmatureRLError(f"figure {name!r}: {error}") from None
    frames = frame + offsets
    last = max(int(np.ceil(frames[-1] + holds[-1] - 1e-9)), frame + 1)
    pen = None if record.pen is None else np.asarray(record.pen, dtype=bool)
    ideal = ideal_strokes(record)
    played = _played(replay_on, record, poses, pen, ideal, options, fps, frame)
    if played is not None:
        last = max(int(round(played.frames[-1])), frame + 1)
    if last > MAX_FRAME:
        raise ArmatureRLError(f"figure {name!r} would end at frame {last}, past Blender's last frame "
                              f"{MAX_FRAME}: use a faster hand, fewer frames per action or fewer figures")
    return LaidFigure(name, record, replay_on, poses, frames, vertex_poses(record), frame, last, holds, pen,
                      record.contact, record_guides(record), ideal, played)


def _played(rig: Rig, record: FigureRecord, poses: np.ndarray, pen: np.ndarray | None,
            ideal: tuple | None, options: BakeOptions, fps: float, frame: int) -> PlayedMotion | None:
    """The smooth motion of a figure from ``frame`` on, or None: with ``motion`` LEARNED, and for a
    figure with nothing to draw by (no ideal strokes, not a reach), which bakes its learned path."""
    reach = record.kind == "reach" or (pen is not None and not pen.any())
    if options.motion != "SMOOTH" or (not ideal and not reach) or rig.board_z is None:
        return None
    if reach and pen is None:  # a reach task's record has no pen: it is up throughout (nothing is drawn)
        pen = np.zeros(len(poses), dtype=bool)
    try:
        played = play_motion(rig, poses, pen, ideal or (), options.speed, fps, MotionSettings(contact=record.contact))
    except ArmatureRLError as error:
        raise ArmatureRLError(f"figure {record.name!r}: {error} (--motion learned bakes the learned poses)") from None
    return shifted(played, frame)
