"""The timeline of a bake: its options and where each figure's poses fall.

`lay_out` checks every record and replays every pose with the engine
before anything in the scene changes, so a bad record is refused while the
scene is still as it was.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import Sequence

import numpy as np

from ..armature_rl.actions import replay
from ..armature_rl.errors import ArmatureRLError
from ..armature_rl.params import ParamSpec
from ..armature_rl.rig import Rig
from .convention import MAX_FRAME
from .keys import INTERPOLATIONS

# The bake's options, the one source for the panel's properties and the batch command's flags.
BAKE_SPECS = (
    ParamSpec(name="frames_per_action", label="Frames per Action", kind="int", default=6, minimum=1,
              maximum=1000, soft_maximum=60, precision=None, cli="--frames-per-action",
              help="Frames between two poses of the baked animation"),
    ParamSpec(name="start_frame", label="Start Frame", kind="int", default=1, minimum=0,
              maximum=MAX_FRAME, precision=None, cli="--start-frame",
              help="Frame of the first baked pose"),
    ParamSpec(name="gap_frames", label="Gap", kind="int", default=12, minimum=0, maximum=100_000,
              soft_maximum=240, precision=None, cli="--gap-frames",
              help="Frames between two figures baked one after the other"),
    ParamSpec(name="interpolation", label="Interpolation", kind="choice", default="LINEAR", minimum=None,
              maximum=None, precision=None, cli="--interpolation",
              choices=(("CONSTANT", "Constant", "Jump from pose to pose, like the grid the arm learned on"),
                       ("LINEAR", "Linear", "Move at constant speed between the poses"),
                       ("BEZIER", "Bezier", "Ease in and out of every pose")),
              help="Interpolation of the baked keyframes"),
)
assert tuple(value for value, _label, _help in BAKE_SPECS[3].choices) == INTERPOLATIONS


@dataclass(frozen=True)
class BakeOptions:
    """How learned figures are laid on the timeline (defaults from `BAKE_SPECS`)."""

    frames_per_action: int = 6
    start_frame: int = 1
    gap_frames: int = 12
    interpolation: str = "LINEAR"
    traces: bool = True
    active_action: bool = False

    def validate(self) -> "BakeOptions":
        specs = {spec.name: spec for spec in BAKE_SPECS}
        for field in fields(self):
            spec = specs.get(field.name)
            if spec is None:
                continue
            value = getattr(self, field.name)
            if spec.kind == "choice":
                allowed = [c[0] for c in spec.choices]
                if value not in allowed:
                    raise ArmatureRLError(f"{spec.label.lower()} must be one of {', '.join(allowed)}, got {value!r}")
            elif isinstance(value, bool) or not isinstance(value, int) or not spec.minimum <= value <= spec.maximum:
                raise ArmatureRLError(f"{spec.label.lower()} must be a whole number from {spec.minimum} to "
                                      f"{spec.maximum}, got {value!r}")
        return replace(self, traces=bool(self.traces), active_action=bool(self.active_action))


@dataclass(frozen=True)
class LaidFigure:
    """One figure placed on the timeline: its record, its replayed poses, its first and last frame."""

    name: str
    record: dict
    poses: np.ndarray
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
    ``start_pose`` and ``actions``.  A record's own ``poses`` are never read:
    a file may lack them or hold ones that contradict its string."""
    name = figure_name(record)
    actions = action_string(record)
    try:
        start_pose = [float(angle) for angle in record["start_pose"]]
    except (KeyError, TypeError, ValueError):
        raise ArmatureRLError(f"figure {name!r}: a record needs 'start_pose', a list of angles") from None
    try:
        poses, _hand = replay(rig, start_pose, actions)
    except ArmatureRLError as error:
        raise ArmatureRLError(f"figure {name!r}: {error}") from None
    return poses


def lay_out(rig: Rig, records: Sequence[dict], options: BakeOptions) -> list[LaidFigure]:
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
        last = frame + max(len(action_string(record)) * options.frames_per_action, 1)
        if last > MAX_FRAME:
            raise ArmatureRLError(f"figure {name!r} would end at frame {last}, past Blender's last frame "
                                  f"{MAX_FRAME}: use fewer frames per action or bake fewer figures")
        laid.append(LaidFigure(name, record, replay_record(rig, record), frame, last))
        frame = last + options.gap_frames
    return laid
