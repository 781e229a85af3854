"""A smooth joint trajectory from a figure's learned poses, sampled once a frame: the tip on the ideal
strokes pen down, clear of the board pen up, timed as a hand moves.

The learned poses choose the posture (elbow, wrist, which way the arm bends) and show the path is
reachable; the strokes choose where the tip goes.  Pen down, targets every `strokes.SPACING` units on
the stroke a run draws, on the board plane, are reached by damped least squares on the rig's own
kinematics (`ik.walk`), each solve from the last, pulled toward the learned posture smoothed over
`POSTURE_SMOOTHING` units (a pull toward the raw staircase would put the staircase back).  Pen up,
a minimum-jerk lift, travel and landing (`pacing.pen_up_path`).  Where a target cannot be reached
(out of reach, a joint limit) the walk's residual says so, and `ContactReport` gives where.
Cost grows linearly with the path's length.  Pure numpy.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from ..common.errors import ArmatureRLError
from ..core.rig import Rig
from ..drawing.chalk import DEFAULT_CONTACT
from .ik import walk
from .pacing import Pacing, law_curvature, law_gain, pen_up_path, smooth_rows, stroke_frames
from .strokes import SPACING, Covered, cover
from .timing import arc_length

POSTURE_SMOOTHING = 2.0  # thesis units of stroke over which the learned posture is smoothed
CONTACT_KEPT = 0.0005  # metres: a pen-down target reached within this is in contact (half the 1 mm goal)
LEAST_CLEARANCE = 2.0  # contact distances: the least a pen-up move clears the board by
LEAST_PACE = 0.5  # the played hand's speed over the given speed at least (`_pace`)


@dataclass(frozen=True)
class LostContact:
    """A stretch of a stroke where the tip could not be kept on the board: the stroke (its index), the
    frames it spans and the farthest the tip stayed off the board's plane (units)."""

    stroke: int
    first_frame: float
    last_frame: float
    worst: float


@dataclass(frozen=True)
class ContactReport:
    """Whether the tip stayed within `CONTACT_KEPT` of the board's plane at every pen-down target
    (``kept``), the farthest it stayed off it (``worst``) and from its target in the plane
    (``worst_in_plane``: where a stroke is beyond reach or a joint's limit), in units, and each
    stretch where it left the board (``lost``)."""

    kept: bool
    worst: float
    worst_in_plane: float
    lost: tuple[LostContact, ...]


@dataclass(frozen=True)
class Trajectory:
    """The played path once a frame: ``frames`` (F,) from 0, ``angles`` (F, J) degrees and
    ``velocity`` (F, J) degrees per frame, ``pen`` (F,) down or not, and the contact report; ``runs``
    gives each pen-down run's (first frame, last frame, stroke index), ``breaks`` the whole frames
    where the acceleration changes (rests, ramps' ends, runs' ends: where keys belong)."""

    frames: np.ndarray
    angles: np.ndarray
    velocity: np.ndarray
    pen: np.ndarray
    contact: ContactReport
    runs: tuple[tuple[float, float, int], ...]
    breaks: np.ndarray


def pen_runs(pen: Sequence[bool] | None, count: int) -> list[tuple[int, int, bool]]:
    """(first pose, last pose, pen down) of each run of poses, in order: a pen-down run is a stroke's
    poses (a move is down when both its poses are; a pose down between two moves up is a tap, except
    the first, where the hand starts), a pen-up run the poses from one stroke's last to the next's first."""
    flags = np.ones(count, dtype=bool) if pen is None else np.asarray(pen, dtype=bool)
    if len(flags) != count:
        raise ArmatureRLError(f"the pen has {len(flags)} flags for {count} poses")
    down = np.concatenate([flags[:-1] & flags[1:], [False]])
    strokes, pose = [], 0
    while pose < count:
        end = pose
        while flags[pose] and down[end]:
            end += 1
        if flags[pose] and (end > pose or pose > 0 or count == 1):
            strokes.append((pose, end))
        pose = end + 1
    runs, previous = [], 0
    for first, last in strokes:
        if first > previous:
            runs.append((previous, first, False))
        runs.append((first, last, True))
        previous = last
    if previous < count - 1 or not runs:
        runs.append((previous, count - 1, False))
    return runs


def _rows_at(values: np.ndarray, index: np.ndarray) -> np.ndarray:
    """``values`` (n, J) at fractional row indices, linearly between rows."""
    rows = np.arange(len(values), dtype=float)
    return np.column_stack([np.interp(index, rows, values[:, k]) for k in range(values.shape[1])])


@dataclass(frozen=True)
class _Leg:
    """One run's targets (m, 3), seconds from its start (m,), wanted posture (m, J), and the stroke it
    draws (-1 pen up)."""

    targets: np.ndarray
    seconds: np.ndarray
    posture: np.ndarray
    stroke: int
    # Seconds where the acceleration changes (a key belongs there).
    breaks: np.ndarray = field(default_factory=lambda: np.zeros(0))


def _stroke_leg(rig: Rig, poses: np.ndarray, covered: Covered, speed: float, fps: float, gain: float,
                pacing: Pacing) -> _Leg:
    targets = np.column_stack([covered.targets, np.full(len(covered.targets), float(rig.board_z))])
    posture = smooth_rows(_rows_at(poses, covered.learned), POSTURE_SMOOTHING / SPACING)
    which, frames, breaks = stroke_frames(covered.targets, speed, fps, gain, pacing)
    return _Leg(targets[which], frames / fps, posture[which], covered.stroke, breaks / fps)


def _pen_up_leg(rig: Rig, poses: np.ndarray, hands: np.ndarray, start: np.ndarray, end: np.ndarray,
                speed: float, fps: float, contact: float) -> _Leg:
    """A move between strokes from ``start`` to ``end``, as high off the board as the learned one went
    (at least `LEAST_CLEARANCE` contact distances), lasting whole frames (the next stroke lands on a
    frame), pulled toward the learned poses at the same share of its time."""
    clearance = max(float(np.max(rig.board_z - hands[:, 2])), LEAST_CLEARANCE * contact)
    targets, seconds = pen_up_path(start, end, float(rig.board_z), clearance, speed, 2 * SPACING)
    seconds = seconds * (max(np.ceil(seconds[-1] * fps - 1e-6), 1.0) / fps / seconds[-1])
    share = seconds / max(seconds[-1], 1e-12) * (len(poses) - 1)
    sigma = POSTURE_SMOOTHING / SPACING * len(seconds) / max(len(poses), 1)
    return _Leg(targets, seconds, smooth_rows(_rows_at(poses, share), sigma), -1)


def smooth_trajectory(rig: Rig, poses: np.ndarray, pen: Sequence[bool] | None, strokes: Sequence[np.ndarray],
                      speed: float, fps: float, pacing: Pacing = Pacing(),
                      contact: float = DEFAULT_CONTACT) -> Trajectory:
    """The played trajectory of learned ``poses`` (N+1, J) degrees with the ``pen`` per pose (None: a
    figure, pen down throughout; all up: a reach, one move, no strokes needed) drawing the ideal
    ``strokes`` (polylines on the board, (k, 2) or (k, 3)), at ``speed`` units a second (the mean pen
    down, slowed as `_pace` says) and ``fps`` frames a second."""
    if rig.board_z is None:
        raise ArmatureRLError(f"rig {rig.id!r} has no board (board_z): nothing to write on")
    if not (speed > 0 and fps > 0):
        raise ArmatureRLError(f"speed and fps must be positive, got {speed} and {fps}")
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    lines = [np.atleast_2d(np.asarray(line, dtype=float))[:, :2] for line in strokes]
    runs = pen_runs(pen, len(poses))
    if (not lines and any(down for _a, _b, down in runs)) or any(line.size == 0 for line in lines):
        raise ArmatureRLError("the motion needs the ideal strokes, each with at least one point")
    hands = rig.forward_kinematics(poses)
    covers = [cover(hands[a:b + 1, :2], lines) if down else None for a, b, down in runs]
    # One law for the whole figure: a straight stroke is faster than a round one, as a hand writes.
    speed = _pace(hands, runs, covers, speed)
    gain = law_gain([law_curvature(c.targets, pacing.corner_degrees)[1] for c in covers if c is not None]
                    or [np.ones(1)], speed, pacing.speed_cap)
    legs = [_stroke_leg(rig, poses[a:b + 1], c, speed, fps, gain, pacing) if down else None
            for (a, b, down), c in zip(runs, covers)]
    current, times, angles, spans, lost, worst, plane, clock, breaks = poses[0], [], [], [], [], 0.0, 0.0, 0.0, [0.0]
    kept = CONTACT_KEPT / rig.unit
    for index, (a, b, down) in enumerate(runs):
        if not down:
            start = hands[a] if index == 0 else rig.forward_kinematics(current[None, :])[0]
            end = legs[index + 1].targets[0] if index + 1 < len(legs) else hands[b]
            legs[index] = _pen_up_leg(rig, poses[a:b + 1], hands[a:b + 1], start, end, speed, fps, contact)
        leg = legs[index]
        solved = walk(rig, leg.targets, current, leg.posture)
        current = solved.poses[-1]
        frames = (clock + leg.seconds) * fps
        skip = 1 if times else 0  # a run starts where the last one ended
        times.append(frames[skip:]), angles.append(solved.poses[skip:])
        breaks.extend((clock + leg.breaks) * fps)
        clock += float(leg.seconds[-1])
        breaks.append(clock * fps)
        if down:
            spans.append((float(frames[0]), float(frames[-1]), leg.stroke))
            off = np.abs(solved.tips[:, 2] - rig.board_z)
            worst = max(worst, float(off.max()))
            plane = max(plane, float(np.linalg.norm(solved.tips[:, :2] - leg.targets[:, :2], axis=1).max()))
            lost.extend(LostContact(leg.stroke, float(frames[first]), float(frames[last]),
                                    float(off[first:last + 1].max()))
                        for first, last in _stretches(off > kept))
    return _per_frame(np.concatenate(times), np.concatenate(angles), spans,
                      ContactReport(not lost, worst, plane, tuple(lost)), np.unique(np.round(breaks)))


def _pace(hands: np.ndarray, runs: list, covers: list, speed: float) -> float:
    """The mean speed along the ideal strokes that takes the time today's timing gives the learned runs
    (their raw length over ``speed``): the learned path's zigzag is half again as long as its strokes,
    so the played hand keeps today's durations (and more frames a stroke) instead of running ahead."""
    raw = sum(float(arc_length(hands[a:b + 1])[-1]) for a, b, down in runs if down)
    ideal = sum(float(c.along[-1]) for c in covers if c is not None)
    return speed * float(np.clip(ideal / raw, LEAST_PACE, 1.0)) if raw > 0 and ideal > 0 else speed


def _stretches(mask: np.ndarray) -> list[tuple[int, int]]:
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1).tolist(), (np.flatnonzero(edges == -1) - 1).tolist()))


def _per_frame(times: np.ndarray, angles: np.ndarray, spans: list, contact: ContactReport,
               breaks: np.ndarray) -> Trajectory:
    """The dense solutions at their times (frames) sampled at every whole frame from 0 to the end."""
    frames = np.arange(int(np.ceil(times[-1] - 1e-9)) + 1, dtype=float)
    velocity = np.gradient(angles, times, axis=0) if len(times) > 1 else np.zeros_like(angles)
    pen = np.zeros(len(frames), dtype=bool)
    for first, last, _stroke in spans:
        pen |= (frames >= first - 1e-9) & (frames <= last + 1e-9)
    return Trajectory(frames, _rows_at_times(angles, times, frames), _rows_at_times(velocity, times, frames),
                      pen, contact, tuple(spans), breaks[breaks <= frames[-1]].astype(np.int64))


def _rows_at_times(values: np.ndarray, times: np.ndarray, at: np.ndarray) -> np.ndarray:
    return np.column_stack([np.interp(at, times, values[:, k]) for k in range(values.shape[1])])
