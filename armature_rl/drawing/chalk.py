"""How well a path draws its figure: the chalk's metrics (pen down, contact, penetration).

The hand's path is the poses with the joint angles interpolated linearly
between consecutive poses (as a LINEAR bake plays them), sampled
``samples_per_step`` times per action.  The tip draws (the pen is down)
where it is within ``contact`` of the board plane z = c; "deeper" is z
beyond c, into the board, away from the shoulder.

Measured over the drawing interval (the first pose to the last):
- ``path_to_figure_max`` / ``_mean``: distance in the board plane from each
  pen-down point to the ideal figure;
- ``figure_to_path_max``: distance from each point of the ideal figure to
  the pen-down path (a path that stops short or skips a part is caught);
- ``contact_share``: the share of the interval's samples in contact;
- ``deepest``: how far the tip goes into the board (0 if never).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .figures import densify
from ..core.rig import Rig

DEFAULT_CONTACT = 1.0  # thesis units (5 mm at the presets' unit)
SAMPLES_PER_STEP = 8


def interpolated_poses(poses: np.ndarray, samples_per_step: int = SAMPLES_PER_STEP) -> np.ndarray:
    """Poses (N+1, J) to ((N * k) + 1, J): k samples per step, the last pose included."""
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    if len(poses) == 1:
        return poses.copy()
    t = np.arange(samples_per_step) / samples_per_step
    starts, ends = poses[:-1], poses[1:]
    inner = starts[:, None, :] + (ends - starts)[:, None, :] * t[None, :, None]
    return np.concatenate([inner.reshape(-1, poses.shape[1]), poses[-1:]])


PAIRS_PER_RUN = 1 << 17  # (point, segment) pairs measured at once by `_nearby_distances` (a few MB)


def _brute_distances(points: np.ndarray, starts: np.ndarray, ends: np.ndarray, pairs: int) -> np.ndarray:
    direction = ends - starts
    length2 = np.einsum("ij,ij->i", direction, direction)
    length2 = np.where(length2 > 0, length2, 1.0)
    result = np.empty(len(points))
    chunk = max(1, pairs // len(starts))
    for begin in range(0, len(points), chunk):
        block = points[begin:begin + chunk]
        rel = block[:, None, :] - starts[None, :, :]
        t = np.clip(np.einsum("pij,ij->pi", rel, direction) / length2, 0.0, 1.0)
        nearest = starts[None, :, :] + t[..., None] * direction[None, :, :]
        result[begin:begin + chunk] = np.sqrt(((block[:, None, :] - nearest) ** 2).sum(-1)).min(axis=1)
    return result


def _nearby_distances(points: np.ndarray, starts: np.ndarray, ends: np.ndarray, radius: float) -> np.ndarray:
    """Like `distances_to_segments` for the distances up to ``radius``; inf beyond.

    The segments are put in cells by their midpoints, a cell as wide as the
    radius plus half the longest segment, so every segment within the radius
    of a point has its midpoint in the point's cell or a neighbouring one;
    then each point meets only those, a few at a time across all points."""
    direction = ends - starts
    length2 = np.einsum("ij,ij->i", direction, direction)
    safe2 = np.where(length2 > 0, length2, 1.0)
    cell = radius + 0.5 * float(np.sqrt(length2.max())) + 1e-9
    dims = points.shape[1]
    low = np.minimum(points.min(axis=0), np.minimum(starts, ends).min(axis=0)) - cell
    span = np.floor((np.maximum(points.max(axis=0), np.maximum(starts, ends).max(axis=0)) - low) / cell) + 3
    weights = np.cumprod(np.concatenate([[1], span[:-1]])).astype(np.int64)
    middles = np.floor((0.5 * (starts + ends) - low) / cell).astype(np.int64) @ weights
    order = np.argsort(middles, kind="stable")
    keys = middles[order]
    home = np.floor((points - low) / cell).astype(np.int64)
    best = np.full(len(points), np.inf)
    for offset in np.stack(np.meshgrid(*[(-1, 0, 1)] * dims, indexing="ij"), -1).reshape(-1, dims):
        key = (home + offset) @ weights
        first, last = np.searchsorted(keys, key, "left"), np.searchsorted(keys, key, "right")
        counts = last - first
        # Every (point, segment) pair of this offset at once, point by point, in runs of about
        # PAIRS_PER_RUN pairs: a cell crowded with a dense path's segments once cost a pass per segment.
        ends_at = np.cumsum(counts)
        begin = 0
        while begin < len(points):
            stop = int(np.searchsorted(ends_at, ends_at[begin] - counts[begin] + PAIRS_PER_RUN, "right"))
            stop = max(stop, begin + 1)
            run = counts[begin:stop]
            total = int(run.sum())
            if total:
                owner = np.repeat(np.arange(begin, stop), run)
                within = np.arange(total) - np.repeat(np.cumsum(run) - run, run)
                which = order[first[owner] + within]
                rel = points[owner] - starts[which]
                t = np.clip(np.einsum("ij,ij->i", rel, direction[which]) / safe2[which], 0.0, 1.0)
                gap = np.sqrt(((rel - t[:, None] * direction[which]) ** 2).sum(-1))
                has = np.flatnonzero(run) + begin
                heads = np.concatenate([[0], np.cumsum(run[run > 0])[:-1]])
                best[has] = np.minimum(best[has], np.minimum.reduceat(gap, heads))
            begin = stop
    best[best > radius] = np.inf
    return best


def distances_to_segments(points: np.ndarray, starts: np.ndarray, ends: np.ndarray,
                          pairs: int = 1 << 18, radius: float = 4.0) -> np.ndarray:
    """For each point (n, d), the distance to the nearest of the segments starts[i]..ends[i].

    Exact: points within ``radius`` of a segment are found through cells of
    nearby segments (cost grows with the points, not points x segments); the
    others, few where paths follow figures, are measured against every
    segment, about ``pairs`` (point, segment) pairs at a time so the
    temporaries stay a few MB."""
    result = distances_within(points, starts, ends, radius)
    far = ~np.isfinite(result)
    if far.any() and len(np.atleast_2d(starts)):
        points = np.atleast_2d(np.asarray(points, dtype=float))
        starts, ends = np.atleast_2d(np.asarray(starts, dtype=float)), np.atleast_2d(np.asarray(ends, dtype=float))
        result[far] = _brute_distances(points[far], starts, ends, pairs)
    return result


def distances_within(points: np.ndarray, starts: np.ndarray, ends: np.ndarray, radius: float) -> np.ndarray:
    """`distances_to_segments` where it is at most ``radius``, inf beyond: all a caller that compares
    the distances with ``radius`` (a corridor's tube) needs, without measuring the far points against
    every segment, and with cells as narrow as ``radius`` allows."""
    points = np.atleast_2d(np.asarray(points, dtype=float))
    starts, ends = np.atleast_2d(np.asarray(starts, dtype=float)), np.atleast_2d(np.asarray(ends, dtype=float))
    if len(starts) == 0 or len(points) == 0:
        return np.full(len(points), np.inf)
    return _nearby_distances(points, starts, ends, float(radius))


def drawing_metrics(hand: np.ndarray, ideal: np.ndarray, board_z: float,
                    contact: float = DEFAULT_CONTACT) -> dict:
    """The metrics of a sampled hand path (m, 3) against an ideal figure polyline (n, 2) on z = board_z."""
    hand = np.atleast_2d(np.asarray(hand, dtype=float))
    ideal = densify(np.atleast_2d(np.asarray(ideal, dtype=float))[:, :2], 0.25)
    offset = hand[:, 2] - float(board_z)
    down = np.abs(offset) <= contact
    planar = hand[:, :2]
    figure_starts, figure_ends = ideal[:-1], ideal[1:]
    if len(ideal) == 1:
        figure_starts = figure_ends = ideal
    if down.any():
        to_figure = distances_to_segments(planar[down], figure_starts, figure_ends)
        both = down[:-1] & down[1:]
        strokes = (planar[:-1][both], planar[1:][both])
        if not both.any():  # isolated contact points: the path is those points
            strokes = (planar[down], planar[down])
        to_path = distances_to_segments(ideal, *strokes)
        path_max, path_mean, figure_max = float(to_figure.max()), float(to_figure.mean()), float(to_path.max())
    else:
        path_max = path_mean = figure_max = None
    return {
        "contact": float(contact),
        "path_to_figure_max": path_max,
        "path_to_figure_mean": path_mean,
        "figure_to_path_max": figure_max,
        "contact_share": float(down.mean()),
        "deepest": float(max(offset.max(), 0.0)),
        "farthest_off_board": float(max(-offset.min(), 0.0)),
    }


def path_metrics(rig: Rig, poses: np.ndarray, ideal: np.ndarray, contact: float = DEFAULT_CONTACT,
                 samples_per_step: int = SAMPLES_PER_STEP) -> dict:
    """`drawing_metrics` of the poses (N+1, J) of a rig with a board, joints interpolated linearly."""
    hand = rig.forward_kinematics(interpolated_poses(poses, samples_per_step))
    return drawing_metrics(hand, ideal, rig.board_z, contact)


def pen_mask(hand: np.ndarray, board_z: float, contact: float = DEFAULT_CONTACT) -> np.ndarray:
    """True where the tip at ``hand`` (m, 3) touches the board (within ``contact`` of z = c)."""
    hand = np.atleast_2d(np.asarray(hand, dtype=float))
    return np.abs(hand[:, 2] - float(board_z)) <= contact


def contact_runs(mask: Sequence[bool]) -> list[tuple[int, int]]:
    """The (first, last) indices of each run of True in ``mask``."""
    mask = np.asarray(mask, dtype=bool)
    if not mask.any():
        return []
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    return list(zip(starts.tolist(), ends.tolist()))


def pen_of_samples(pen: Sequence[bool] | None, samples_per_step: int = SAMPLES_PER_STEP) -> np.ndarray | None:
    """A written text's pen state (one flag per pose) at `interpolated_poses`' samples: down between
    two poses when both are down, and at a pose itself when it is (a stroke shorter than one grid
    move, the dot of an "i" at small heights, is that one pose: a tap of the tip between a landing
    and a lift); None for a record without one (a figure: the pen is always down)."""
    if pen is None:
        return None
    flags = np.asarray(pen, dtype=bool)
    inner = np.repeat(flags[:-1] & flags[1:], samples_per_step)
    inner[::samples_per_step] = flags[:-1]
    return np.append(inner, flags[-1])


def pen_at_frames(pen: Sequence[bool] | None, pose_frames: np.ndarray, frames: np.ndarray) -> np.ndarray | None:
    """The pen state at any ``frames`` of a bake whose poses are at ``pose_frames``: down between two
    poses when both are down, and at a pose's own frame when that pose is (a tap: see
    `pen_of_samples`)."""
    if pen is None:
        return None
    flags = np.asarray(pen, dtype=bool)
    pose_frames = np.asarray(pose_frames, dtype=float)
    down = np.asarray(flags[:-1] & flags[1:]) if len(flags) > 1 else np.zeros(1, dtype=bool)
    index = np.clip(np.searchsorted(pose_frames, frames, side="left") - 1, 0, len(down) - 1)
    at = np.clip(np.searchsorted(pose_frames, frames, side="left"), 0, len(flags) - 1)
    return down[index] | (np.isclose(frames, pose_frames[at]) & flags[at])
