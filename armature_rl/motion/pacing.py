"""When the played tip reaches each target: the two-thirds power law on a stroke, slowing smoothly to
rest at its corners and ends, and a minimum-jerk lift, travel and landing between strokes.

Times are absolute (seconds at the hand speed), not a learned run's duration rescaled: rescaling after
the rests are added would squeeze the straight parts, whose chords between frames then cut the corners.
A corner is found from the heading over a fixed length on each side of every point (`HEADING`), so a
corner between two samples is not missed as two half turns.  Pure numpy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .timing import EXPONENT, arc_length, minimum_jerk_progress

LAW_SMOOTHING = 3.0  # thesis units: the Gaussian's sigma over which a stroke's curvature is taken
LAW_FRAMES = 2.0  # frames of travel at least over which the law's speed is smoothed
SPEED_CAP = 3.5  # the fastest pen-down speed over the mean (the law's speed is unbounded on a straight)
CORNER_DEGREES = 60.0  # a turn sharper than this between the heading behind and ahead is a corner
HEADING = 1.0  # thesis units behind and ahead over which the heading is taken
RAMP = 0.05  # seconds from rest to the law's speed and back at a corner or a stroke's end (a frame at 24 fps)
CORNER_FRAMES = 1  # frames the hand rests at a corner
LANDING_FRAMES = 1  # frames the chalk rests where it lands
LIFT_FRAMES = 1  # frames it rests before it lifts
TAP = 0.1  # seconds the chalk rests on a dot
LEAST_TRAVEL = 0.12  # seconds: the shortest pen-up travel


@dataclass(frozen=True)
class Pacing:
    """The timing's settings (the module's constants unless a caller chooses otherwise)."""

    speed_cap: float = SPEED_CAP
    corner_degrees: float = CORNER_DEGREES
    ramp: float = RAMP
    corner_frames: int = CORNER_FRAMES
    landing_frames: int = LANDING_FRAMES
    lift_frames: int = LIFT_FRAMES


def smooth_rows(values: np.ndarray, sigma: float) -> np.ndarray:
    """Each row of ``values`` (n, ...) the Gaussian-weighted mean of its neighbours (``sigma`` in rows);
    the kernel is cut at the ends and renormalised, so the ends stay near the ends.  Any length."""
    values = np.asarray(values, dtype=float)
    if sigma <= 0 or len(values) < 2:
        return values.copy()
    half = int(np.ceil(3 * sigma))
    kernel = np.exp(-0.5 * (np.arange(-half, half + 1) / sigma) ** 2)
    flat = values.reshape(len(values), -1)
    weight = np.convolve(np.ones(len(values)), kernel)[half:half + len(values)]
    out = np.column_stack([np.convolve(flat[:, k], kernel)[half:half + len(values)] for k in range(flat.shape[1])])
    return (out / weight[:, None]).reshape(values.shape)


def curvature(points: np.ndarray, spacing: float, smoothing: float = LAW_SMOOTHING) -> np.ndarray:
    """The curvature (1 / units) of a polyline sampled every ``spacing`` units, smoothed over ``smoothing``."""
    if len(points) < 3:
        return np.zeros(len(points))
    smooth = smooth_rows(points, smoothing / spacing)
    ds = np.maximum(np.linalg.norm(np.gradient(smooth, axis=0), axis=1), 1e-12)
    tangent = np.gradient(smooth, axis=0) / ds[:, None]
    return np.linalg.norm(np.gradient(tangent, axis=0), axis=1) / ds


def corners(points: np.ndarray, degrees: float = CORNER_DEGREES) -> np.ndarray:
    """The arc lengths of a stroke's corners (``points`` (m, 2) evenly spaced): where the heading over
    `HEADING` units behind and ahead turns by more than ``degrees``, the sharpest point of each turn."""
    along = arc_length(points)
    if along[-1] < 2 * HEADING:
        return np.zeros(0)
    at = [np.column_stack([np.interp(along + shift, along, points[:, k]) for k in range(points.shape[1])])
          for shift in (-HEADING, HEADING)]
    incoming, outgoing = points - at[0], at[1] - points
    cos = np.sum(incoming * outgoing, axis=1) / np.maximum(
        np.linalg.norm(incoming, axis=1) * np.linalg.norm(outgoing, axis=1), 1e-12)
    turn = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    turn[(along < HEADING) | (along > along[-1] - HEADING)] = 0.0
    sharp = np.diff(np.concatenate([[0], (turn > degrees).astype(np.int8), [0]]))
    found = [begin + int(np.argmax(turn[begin:end])) for begin, end in
             zip(np.flatnonzero(sharp == 1), np.flatnonzero(sharp == -1))]
    return along[found]


def law_curvature(points: np.ndarray, degrees: float = CORNER_DEGREES) -> tuple[np.ndarray, np.ndarray]:
    """(the rests: indices of a stroke's ends and corners; the curvature at each of ``points`` (m, 2),
    evenly spaced, each piece between two rests taken alone: a corner is a rest, not a tight curve)."""
    along = arc_length(points)
    rests = np.unique(np.concatenate([[0], np.searchsorted(along, corners(points, degrees)), [len(points) - 1]]))
    spacing = along[-1] / max(len(points) - 1, 1)
    bend = np.zeros(len(points))
    for first, last in zip(rests[:-1], rests[1:]):
        bend[first:last + 1] = curvature(points[first:last + 1], spacing)
    return rests, bend


def law_gain(bends: list, speed: float, cap: float = SPEED_CAP) -> float:
    """k of the law's speed min(k curvature ** (-1/3), cap speed) such that the tip's mean speed over
    the time of all the strokes (their curvatures ``bends``, evenly spaced points) is ``speed``."""
    law = np.maximum(np.concatenate(bends), 1e-9) ** EXPONENT
    low, high = 1e-12, speed / max(float(law.min()), 1e-12)
    for _round in range(60):  # the mean speed grows with k: bisection in log k
        gain = np.sqrt(low * high)
        mean = len(law) / np.sum(1.0 / np.minimum(gain * law, cap * speed))
        low, high = (gain, high) if mean < speed else (low, gain)
    return float(np.sqrt(low * high))


def _ramped(total: float, ramp: int) -> np.ndarray:
    """The law's progress (in the frames the law alone would take, from 0 to ``total``) at each whole
    frame of a piece between two rests: the progress a frame grows by 1, 2, ..., ``ramp`` steps, stays
    at ``ramp`` steps, and falls back by one step a frame to rest (a piece too short for both ramps
    peaks sooner).  The tip's speed thus changes by the same step from one frame to the next on a ramp
    (a constant acceleration), and is the law's at most."""
    ramp = min(ramp, max(int(np.ceil(total - 1e-9)), 1))
    cruise = max(int(np.ceil(total - ramp - 1e-9)), 0)
    steps = np.concatenate([np.arange(1, ramp + 1), np.full(cruise, ramp), np.arange(ramp - 1, 0, -1)])
    return np.concatenate([[0.0], np.cumsum(steps * (total / steps.sum()))])


def stroke_frames(points: np.ndarray, speed: float, fps: float, gain: float | None = None,
                  pacing: Pacing = Pacing()) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(which point (k,), its frame from the stroke's start (k,), the frames where its acceleration
    changes: each rest and each ramp's end, whole frames) of a stroke
    through ``points`` (m, 2) evenly spaced: the law's speed min(``gain`` curvature ** (-1/3), `speed_cap`
    ``speed``) (`law_gain`; None: this stroke's alone), smoothed over two frames' travel at least (a
    straight between two curves would otherwise be a jolt within a frame), between rests at its corners
    and ends, ramped to and from rest over `ramp` seconds on whole frames (`_ramped`); the hand rests
    `landing_frames` where the chalk lands, `corner_frames` at a corner and `lift_frames` before it lifts
    (a point repeated)."""
    points = np.asarray(points, dtype=float)
    along = arc_length(points)
    if len(points) < 2 or along[-1] <= 1e-9:
        rest = max(int(round(TAP * fps)), 1)
        return np.zeros(2, dtype=np.int64), np.array([0.0, float(rest)]), np.array([0.0, float(rest)])
    rests, bend = law_curvature(points, pacing.corner_degrees)
    gain = law_gain([bend], speed, pacing.speed_cap) if gain is None else gain
    spacing = along[-1] / (len(points) - 1)
    ramp = max(int(round(pacing.ramp * fps)), 1)
    which, frames, clock, breaks = [np.zeros(1, dtype=np.int64)], [np.zeros(1)], 0.0, [0.0]
    for number, (first, last) in enumerate(zip(rests[:-1], rests[1:])):
        hold = pacing.landing_frames if number == 0 else pacing.corner_frames
        if hold:
            which.append(np.array([first])), frames.append(np.array([clock + hold]))
            clock += hold
            breaks.append(clock)
        law = np.log(np.minimum(gain * np.maximum(bend[first:last + 1], 1e-9) ** EXPONENT, pacing.speed_cap * speed))
        law = np.exp(smooth_rows(law, max(LAW_SMOOTHING, LAW_FRAMES * speed / fps) / spacing))
        cells = np.diff(along[first:last + 1]) / (0.5 * (law[1:] + law[:-1])) * fps
        law_frames = np.concatenate([[0.0], np.cumsum(cells)])
        progress = _ramped(float(law_frames[-1]), ramp)
        at = np.interp(law_frames, progress, np.arange(len(progress), dtype=float))
        which.append(np.arange(first + 1, last + 1)), frames.append(clock + at[1:])
        steps = np.diff(progress, 2)
        breaks.extend(clock + 1 + np.flatnonzero(np.abs(steps - np.roll(steps, 1)) > 1e-9 * progress[-1]))
        clock += len(progress) - 1
        breaks.append(clock)
    if pacing.lift_frames:
        which.append(np.array([len(points) - 1])), frames.append(np.array([clock + pacing.lift_frames]))
        breaks.append(clock + pacing.lift_frames)
    return np.concatenate(which), np.concatenate(frames), np.unique(breaks)


def _minimum_jerk_time(distance: float, speed: float) -> float:
    return max(abs(distance), 0.0) / speed


def pen_up_path(start: np.ndarray, end: np.ndarray, board_z: float, clearance: float, speed: float,
                spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """(points (m, 3), seconds (m,)) of a move between strokes from ``start`` to ``end`` (tips in the
    thesis frame): a minimum-jerk lift off the board to ``clearance`` units in front of it (toward the
    shoulder, -z), a minimum-jerk travel across that starts when the lift is halfway and ends when the
    landing is, and a minimum-jerk landing.  The tip leaves and meets the board along its normal, so it
    touches nothing between strokes; each part moves at ``speed`` on average."""
    start, end = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
    low = [board_z - start[2], board_z - end[2]]  # each end's height in front of the board
    top = max(clearance, *low)
    rise, fall = _minimum_jerk_time(top - low[0], speed), _minimum_jerk_time(top - low[1], speed)
    across = float(np.linalg.norm(end[:2] - start[:2]))
    travel = max(_minimum_jerk_time(across, speed), 0.5 * (rise + fall), LEAST_TRAVEL)
    total = 0.5 * rise + travel + 0.5 * fall
    bound = (top - low[0]) + (top - low[1]) + across
    count = max(int(np.ceil(1.875 * bound / spacing)), 2) + 1  # a minimum-jerk peak is 1.875 its mean
    seconds = np.linspace(0.0, total, count)
    height = (low[0] + (top - low[0]) * minimum_jerk_progress(seconds / max(rise, 1e-9))
              - (top - low[1]) * minimum_jerk_progress((seconds - (total - fall)) / max(fall, 1e-9)))
    share = minimum_jerk_progress((seconds - 0.5 * rise) / travel)
    planar = start[:2] + share[:, None] * (end[:2] - start[:2])
    return np.column_stack([planar, board_z - height]), seconds
