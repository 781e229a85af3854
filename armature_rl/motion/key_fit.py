"""Fewer keys on a baked path, judged by where the TIP goes, not by each joint's degrees.

The learned poses move one joint one grid step at a time, so every joint's
curve is a staircase: on `fine`'s 1 degree grid a joint steps about 20 times
a second, and a curve that must pass within 0.05 degrees of every step keeps
a key at both edges of each (about 37 keys per second per joint).  The tip
itself zigzags by about half a grid step around the figure (a 1 degree step
of the arm4's shoulder moves it about 1.1 units), so a joint curve that runs
straight through its steps leaves the tip within the zigzag's own band.

`fit_keys` keeps, per joint, the fewest keys (Ramer-Douglas-Peucker on each
joint's curve in time, then keys added back where the tip as played is off)
such that the tip, played from the kept keys with the joints interpolated as
Blender does, at every key's time and halfway between two:

- lies within ``tolerance`` units of the learned path (the tip's polyline
  through the learned poses: the chalk stays in the band the grid's zigzag
  already sweeps);
- is within `TIMING_SHARE` of ``tolerance`` along that path of where the
  learned timing has it (so the speed profile of the re-timing survives);
- touches the board exactly where the learned path does (the contact band:
  no chalk gained or lost, none laid with the pen up).

The kept keys are the learned poses' own values at their own frames (a
joint's key sits on its staircase), so the strings and poses are untouched:
only which keys are written changes.  Pure numpy.
"""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

from ..drawing.chalk import distances_to_segments, pen_mask
from ..drawing.figures import densify
from .timing import arc_length, smoothed_path

TOLERANCE = 0.5  # thesis units at the tip: half the chalk's radius, about half a 1 degree step of the arm
# The share of the tolerance the played tip may be off along the path, early or late: at the default
# 0.5 units, 0.25 (under a tenth of a frame at 80 units/s).  A share, not a fixed distance: a fixed 0.25
# bound every tolerance above 0.5, so --key-tolerance 10 kept as many keys as 0.5 (issue 36, 6).
TIMING_SHARE = 0.5
TIMING_TOLERANCE = TIMING_SHARE * TOLERANCE
ROUNDS = 40  # refinement rounds at most; each adds a key at the worst sample of every stretch still off
WINDOW = 8  # learned moves on each side of a sample searched for the nearest point of the learned path

Played = Callable[[np.ndarray], np.ndarray]  # masks (n, J) -> joint values (m, J) at the test times


def _rdp(times: np.ndarray, values: np.ndarray, tolerance: float, mask: np.ndarray) -> np.ndarray:
    """``mask`` with the keys one curve needs so that the straight lines between kept keys pass within
    ``tolerance`` of every key (Ramer-Douglas-Peucker in time; the keys already in ``mask`` stay)."""
    kept = np.flatnonzero(mask)
    stack = list(zip(kept[:-1].tolist(), kept[1:].tolist()))
    while stack:
        a, b = stack.pop()
        if b - a < 2:
            continue
        span = max(times[b] - times[a], 1e-12)
        line = values[a] + (values[b] - values[a]) * (times[a + 1:b] - times[a]) / span
        error = np.abs(line - values[a + 1:b])
        worst = int(np.argmax(error))
        if error[worst] > tolerance:
            middle = a + 1 + worst
            mask[middle] = True
            stack += [(a, middle), (middle, b)]
    return mask


def linear_play(times: np.ndarray, poses: np.ndarray, at: np.ndarray) -> Played:
    """The joints as a LINEAR F-curve plays each joint's kept keys, at the times ``at``."""
    def play(masks: np.ndarray) -> np.ndarray:
        return np.column_stack([np.interp(at, times[masks[:, j]], poses[masks[:, j], j])
                                for j in range(poses.shape[1])])
    return play


def test_times(times: np.ndarray) -> np.ndarray:
    """Every key's time and the time halfway between two keys: where the played tip is judged."""
    middles = 0.5 * (times[1:] + times[:-1])
    return np.column_stack([times, np.append(middles, times[-1])]).ravel()[:-1]


def _near_path(tips: np.ndarray, path: np.ndarray, near: np.ndarray) -> np.ndarray:
    """Each tip's distance to the polyline ``path`` (k, 3), searched over `WINDOW` segments each side of
    the segment ``near`` gives it (the learned move it is played at: the path crosses itself in a text)."""
    last = len(path) - 2
    # Every offset at once (2 WINDOW + 1, tips, 3): the numbers of one offset at a time, in one pass.
    segment = np.clip(near[None, :] + np.arange(-WINDOW, WINDOW + 1)[:, None], 0, max(last, 0))
    start, end = path[segment], path[np.minimum(segment + 1, len(path) - 1)]
    along = end - start
    share = np.clip(np.sum((tips - start) * along, axis=2) / np.maximum(np.sum(along * along, axis=2), 1e-12),
                    0.0, 1.0)
    return np.linalg.norm(tips - (start + share[..., None] * along), axis=2).min(axis=0)


def _tangents(hands: np.ndarray) -> np.ndarray:
    """The unit tangent of the smoothed path (timing's 3 units) at each of ``hands``: along-path errors
    are measured on it, so the zigzag is not counted as the hand being early or late."""
    path = smoothed_path(hands)
    if len(path.points) < 2:
        return np.zeros_like(hands)
    tangent = np.gradient(path.points, axis=0)
    at = np.column_stack([np.interp(arc_length(hands), path.raw, tangent[:, k]) for k in range(hands.shape[1])])
    return at / np.maximum(np.linalg.norm(at, axis=1), 1e-12)[:, None]


def fit_keys(times: np.ndarray, poses: np.ndarray, forward_kinematics: Callable[[np.ndarray], np.ndarray],
             keep: Sequence[int] = (), tolerance: float = TOLERANCE, board: tuple[float, float] | None = None,
             play: Played | None = None, timing_tolerance: float | None = None,
             tips: Played | None = None) -> np.ndarray:
    """Which keys each joint keeps (a bool mask (n, J)) of keys at ``times`` (n,) holding ``poses`` (n, J).

    ``board`` is (board_z, contact): the played tip must touch it exactly where
    the learned path does.  ``play`` plays the masks at `test_times` (default:
    LINEAR, `linear_play`); a caller whose curves Blender plays otherwise
    (Bezier) passes Blender's own evaluation; ``tips``, given, plays the TIP
    from the masks at `test_times` instead (a user's chain, whose bones'
    channels are not its joints' angles).  The first and last keys and
    those in ``keep`` stay on every joint.  Where a stretch is still off after
    `ROUNDS`, every key of it stays.
    """
    times, poses = np.asarray(times, dtype=float), np.asarray(poses, dtype=float)
    count, joints = poses.shape
    base = np.zeros(count, dtype=bool)
    base[[0, count - 1]] = True
    base[list(keep)] = True
    if tolerance <= 0 or count < 3:
        return np.ones((count, joints), dtype=bool)
    timing = max(TIMING_SHARE * tolerance if timing_tolerance is None else timing_tolerance, 1e-6)
    at = test_times(times)
    linear = play is None and tips is None
    play = play or linear_play(times, poses, at)
    learned_at = linear_play(times, poses, at)(np.ones((count, joints), dtype=bool))
    target = forward_kinematics(learned_at)
    hands = forward_kinematics(poses)
    near = np.arange(len(at)) // 2  # the learned move each test time falls in
    tangent = np.repeat(_tangents(hands), 2, axis=0)[:len(at)]
    touching = pen_mask(target, *board) if board is not None else None
    masks = np.column_stack([_rdp(times, poses[:, j], tolerance / lever, base.copy())
                             for j, lever in enumerate(_levers(forward_kinematics, poses))])

    def judged(masks: np.ndarray, samples: np.ndarray | None = None) -> np.ndarray:
        """The played tip's error at the test times (at ``samples`` of them only, on LINEAR curves)."""
        if samples is None:
            tip, where = tips(masks) if tips is not None else forward_kinematics(play(masks)), slice(None)
        else:
            tip, where = forward_kinematics(linear_play(times, poses, at[samples])(masks)), samples
        along = np.abs(np.sum((tip - target[where]) * tangent[where], axis=1)) * (tolerance / timing)
        error = np.maximum(_near_path(tip, hands, near[where]), along)
        if touching is not None:
            error[pen_mask(tip, *board) != touching[where]] = np.inf
        return error

    # A LINEAR curve's new key changes what it plays only between the keys on either side of it: each
    # round judges again only those test times (each one's numbers the same as judging them all).
    error = judged(masks)
    for _round in range(ROUNDS + 1):
        off = error > tolerance
        if not off.any():
            break
        before = masks.copy() if linear else None
        for first, last in _stretches(off):
            sample = first + int(np.argmax(error[first:last + 1]))
            if _round == ROUNDS:
                masks[near[first]:min(near[last] + 2, count)] = True
            else:
                masks[min(near[sample] + (sample % 2), count - 1)] = True  # a middle's nearer key: the next one
        if _round == ROUNDS:
            break
        if linear:
            changed = _changed_samples(before, masks, len(at))
            error[changed] = judged(masks, changed)
        else:
            error = judged(masks)
    return masks


def _changed_samples(before: np.ndarray, after: np.ndarray, samples: int) -> np.ndarray:
    """The test times (`test_times`: key k at 2k, the middle after it at 2k + 1) whose LINEAR play changes
    from the masks ``before`` to ``after`` (n, J): for each key a joint gained, from the key it kept before
    the new one to the key it kept after it, both ends included."""
    changed = np.zeros(samples, dtype=bool)
    for joint in range(before.shape[1]):
        kept = np.flatnonzero(before[:, joint])
        added = np.flatnonzero(after[:, joint] & ~before[:, joint])
        if not len(added):
            continue
        place = np.searchsorted(kept, added)
        lows = 2 * kept[np.maximum(place - 1, 0)]
        highs = np.minimum(2 * kept[np.minimum(place, len(kept) - 1)], samples - 1)
        marks = np.zeros(samples + 1, dtype=np.int64)
        np.add.at(marks, lows, 1)
        np.add.at(marks, highs + 1, -1)
        changed |= np.cumsum(marks[:-1]) > 0
    return np.flatnonzero(changed)


def _levers(forward_kinematics: Callable[[np.ndarray], np.ndarray], poses: np.ndarray) -> list[float]:
    """Units the tip moves per degree of each joint, the median over the poses (at least 1e-3): a joint's
    first pass keeps its curve within the tolerance's share of it.  One forward kinematics call for the
    sample and its moves at every joint (each hand's numbers are those of a call of its own)."""
    sample = poses[:: max(len(poses) // 64, 1)]
    joints = poses.shape[1]
    hands = forward_kinematics(np.concatenate([sample] + [sample + np.eye(joints)[j] for j in range(joints)]))
    hands = hands.reshape(joints + 1, len(sample), 3)
    return [max(float(np.median(np.linalg.norm(hands[j + 1] - hands[0], axis=1))), 1e-3) for j in range(joints)]


def _stretches(mask: np.ndarray) -> list[tuple[int, int]]:
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1).tolist(), (np.flatnonzero(edges == -1) - 1).tolist()))


CHALK_SLACK = 0.02  # thesis units: a chalk metric of the fitted keys at most this far from the learned path's
CHALK_SAMPLES = 4  # samples per learned move where the chalk is judged (the moves' corners included)
CHALK_ROUNDS = 40


def chalk_times(times: np.ndarray, samples: int = CHALK_SAMPLES) -> np.ndarray:
    """Every key's time and ``samples`` - 1 more inside each move: where the chalk is judged, the same
    places along the path whatever the timing (samples evenly in time cut its corners where the hand is
    fast, so two timings of one path would measure two chalks)."""
    times = np.asarray(times, dtype=float)
    share = np.arange(samples) / samples
    inner = (times[:-1, None] + share[None, :] * np.diff(times)[:, None]).ravel()
    return np.append(inner, times[-1])


def chalk_metrics(tips: np.ndarray, down: np.ndarray, ideal: Sequence[np.ndarray], board: tuple[float, float],
                  dense: np.ndarray | None = None) -> tuple[float, float, float, int, np.ndarray]:
    """(chalk to figure max, its mean, figure to chalk max, the sample farthest from the figure, the
    figure's point farthest from the chalk) of the tip's samples ``tips`` with the pen ``down``, as the
    records' metrics measure them (the figure every 0.25 units, ``dense`` if given)."""
    chalk = down & pen_mask(tips, *board)
    both = chalk[:-1] & chalk[1:]
    starts = np.concatenate([line[:-1] for line in ideal])
    ends = np.concatenate([line[1:] for line in ideal])
    if not both.any():
        return 0.0, 0.0, 0.0, 0, ideal[0][0]
    to_figure = np.full(len(tips), -1.0)
    to_figure[chalk] = distances_to_segments(tips[chalk, :2], starts, ends)
    dense = np.concatenate([densify(line, 0.25) for line in ideal]) if dense is None else dense
    to_chalk = distances_to_segments(dense, tips[:-1, :2][both], tips[1:, :2][both])
    far = int(np.argmax(to_figure))
    return (float(to_figure.max()), float(to_figure[chalk].mean()), float(to_chalk.max()), far,
            dense[int(np.argmax(to_chalk))])


def _nearest_chalk(tips: np.ndarray, down: np.ndarray, board: tuple[float, float], point: np.ndarray) -> int:
    """The chalk sample nearest ``point`` (in the board's plane)."""
    chalk = np.flatnonzero(down & pen_mask(tips, *board))
    return int(chalk[np.argmin(np.linalg.norm(tips[chalk, :2] - point[:2], axis=1))])


def keep_chalk(times: np.ndarray, poses: np.ndarray, masks: np.ndarray,
               forward_kinematics: Callable[[np.ndarray], np.ndarray], ideal: Sequence[np.ndarray],
               board: tuple[float, float], down: np.ndarray | None = None, play: Played | None = None,
               slack: float = CHALK_SLACK) -> np.ndarray:
    """``masks`` with keys added back (on every joint) until the chalk's metrics against the ``ideal``
    figure (polylines in the board's plane) are within ``slack`` of the learned path's, judged at
    `chalk_times` (``down``: the pen there, None for a figure; ``play`` plays masks at those times).

    A max that grew is fixed where the fitted chalk is worst, one that shrank where the learned
    chalk was (the fit cut the corner that made it), by the learned move there; the mean follows (the fit runs through the
    middle of the zigzag, so it falls a little: it is reported, not forced).
    """
    times, poses, masks = np.asarray(times, dtype=float), np.asarray(poses, dtype=float), masks.copy()
    at = chalk_times(times)
    down = np.ones(len(at), dtype=bool) if down is None else np.asarray(down, dtype=bool)
    play = play or linear_play(times, poses, at)
    learned = forward_kinematics(linear_play(times, poses, at)(np.ones_like(masks)))
    ideal = [np.atleast_2d(np.asarray(line, dtype=float))[:, :2] for line in ideal]
    dense = np.concatenate([densify(line, 0.25) for line in ideal])
    goal = chalk_metrics(learned, down, ideal, board, dense)
    for _round in range(CHALK_ROUNDS):
        tips = forward_kinematics(play(masks))
        now = chalk_metrics(tips, down, ideal, board, dense)
        samples = []
        if abs(now[0] - goal[0]) > slack:
            samples.append(now[3] if now[0] > goal[0] else goal[3])
        if abs(now[2] - goal[2]) > slack:
            samples.append(_nearest_chalk(learned, down, board, now[4] if now[2] > goal[2] else goal[4]))
        if not samples:
            break
        for sample in samples:  # the move the sample is in: both its keys
            move = min(sample // CHALK_SAMPLES, len(times) - 2)
            masks[move:move + 2] = True
    return masks


def keys_per_second(masks: np.ndarray, seconds: float) -> float:
    """The mean number of keys per joint per second of ``masks`` (n, J)."""
    return float(np.asarray(masks).sum(axis=0).mean() / max(seconds, 1e-12))
