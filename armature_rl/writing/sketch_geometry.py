"""A sketch's strokes on the board, as geometry only: projected, simplified, split, ordered.

A stroke is a polyline of board-reading points (m, 2) (see `text_layout`) and whether it is
closed; a closed stroke's last point is its first.  Nothing here knows the arm: `sketch` fits
the strokes to its reach and makes them a layout the writing job learns.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Sequence

import numpy as np

from ..common.errors import ArmatureRLError

# A drawing whose plane is tilted more than this from the board's is edge-on: its projection along
# the board's normal squashes it to a line.
EDGE_ON_DEGREES = 80.0
# Consecutive points nearer than this (board units) are one point.
SAME_POINT = 1e-6
# 2-opt passes over the stroke order at most (each pass is O(strokes^2)).
TWO_OPT_PASSES = 20


class Stroke(NamedTuple):
    points: np.ndarray  # (m, 2) board-reading points; a closed stroke ends where it starts
    closed: bool


def project(points: np.ndarray) -> np.ndarray:
    """Thesis-frame points (m, 3) onto the board along its normal (the thesis z), as board-reading
    points (m, 2): u = -x, v = y.  Points already on the board keep their place."""
    points = np.asarray(points, dtype=float)
    return np.column_stack([-points[:, 0], points[:, 1]])


def check_facing(sources: Sequence[np.ndarray]) -> None:
    """Refuse a 3-D drawing seen edge-on from the board: its own plane (the two largest directions
    of its points) tilted more than `EDGE_ON_DEGREES` from the board's, or, a drawing that is one
    line, that line along the board's normal."""
    if not sources:
        return
    points = np.concatenate([np.asarray(s, dtype=float) for s in sources])
    centred = points - points.mean(axis=0)
    _, sizes, axes = np.linalg.svd(centred, full_matrices=False)
    if sizes[0] <= SAME_POINT:
        return  # one point: refused as empty later
    flat = sizes[1] <= 1e-3 * sizes[0]
    if flat:  # a line: edge-on when its direction is nearly the normal
        tilt = math.degrees(math.acos(min(abs(axes[0][2]), 1.0)))
        edge_on = tilt < 90.0 - EDGE_ON_DEGREES
    else:
        tilt = math.degrees(math.acos(min(abs(axes[2][2]), 1.0)))  # the plane's normal against z
        edge_on = tilt > EDGE_ON_DEGREES
    if edge_on:
        raise ArmatureRLError(f"the drawing is edge-on to the board (its plane is tilted {tilt:.0f} degrees from "
                              f"the board's; at most {EDGE_ON_DEGREES:g}): projected onto the board it would be a "
                              f"line; turn it to face the board")


def deduplicated(points: np.ndarray) -> np.ndarray:
    """The points without repeats of the one before."""
    if len(points) < 2:
        return points
    moved = np.linalg.norm(np.diff(points, axis=0), axis=1) > SAME_POINT
    return points[np.concatenate([[True], moved])]


def closed_stroke(points: np.ndarray, closed: bool) -> Stroke:
    """A stroke from its points: a closed one made to end at its first point."""
    points = deduplicated(np.asarray(points, dtype=float))
    if closed and len(points) > 1:
        if np.linalg.norm(points[-1] - points[0]) <= SAME_POINT:
            points = points[:-1]
        points = np.vstack([points, points[:1]])
    return Stroke(points, bool(closed) and len(points) > 3)


def _distances_to_chord(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    chord = b - a
    length = float(chord @ chord)
    if length <= SAME_POINT ** 2:  # a closed run: the farthest point from its end splits it
        return _length(points - a)
    t = np.clip((points - a) @ chord / length, 0.0, 1.0)
    return _length(points - (a + t[:, None] * chord))


def simplify(points: np.ndarray, tolerance: float) -> np.ndarray:
    """Ramer-Douglas-Peucker: the fewest of ``points`` whose polyline stays within ``tolerance`` of
    theirs (iterative, each run's distances at once, for long strokes).  Its ends are kept, so a
    closed stroke stays closed."""
    count = len(points)
    if count < 3:
        return points
    keep = np.zeros(count, dtype=bool)
    keep[[0, -1]] = True
    runs = [(0, count - 1)]
    while runs:
        first, last = runs.pop()
        if last - first < 2:
            continue
        distances = _distances_to_chord(points[first + 1:last], points[first], points[last])
        farthest = int(np.argmax(distances))
        if distances[farthest] > tolerance:
            middle = first + 1 + farthest
            keep[middle] = True
            runs.extend([(first, middle), (middle, last)])
    return points[keep]


def turns(points: np.ndarray, closed: bool) -> np.ndarray:
    """The turn at each point in degrees (0 straight on, 180 back): 0 at an open stroke's ends, and at a
    closed one's first point the turn from its last segment into its first."""
    result = np.zeros(len(points))
    if len(points) < 3:
        return result
    directions = np.diff(points, axis=0)
    before, after = directions[:-1], directions[1:]
    if closed:
        before, after = np.vstack([directions[-1:], before]), np.vstack([directions[:1], after])
    cosine = (before * after).sum(axis=1) / np.maximum(
        np.linalg.norm(before, axis=1) * np.linalg.norm(after, axis=1), 1e-12)
    angles = np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0)))
    if closed:
        result[:-1] = angles
        result[-1] = angles[0]
    else:
        result[1:-1] = angles
    return result


def split_sharp(stroke: Stroke, degrees: float) -> list[Stroke]:
    """The stroke cut where it turns by more than ``degrees``.  A closed stroke with such a turn starts
    at its sharpest one, so its pieces end where they began: it is still drawn closed."""
    points, closed = stroke
    sharp = turns(points, closed) > degrees
    if not sharp.any():
        return [stroke]
    if closed:
        ring = points[:-1]
        first = int(np.argmax(turns(points, True)[:-1]))
        ring = np.roll(ring, -first, axis=0)
        points = np.vstack([ring, ring[:1]])
        sharp = turns(points, True) > degrees
        sharp[[0, -1]] = False
    cuts = [0, *np.flatnonzero(sharp), len(points) - 1]
    return [Stroke(points[a:b + 1], False) for a, b in zip(cuts[:-1], cuts[1:]) if b > a]


def _entry(stroke: Stroke, reverse: bool, vertex: int) -> Stroke:
    """The stroke as drawn: an open one reversed or not, a closed one started at ``vertex``."""
    points, closed = stroke
    if closed:
        ring = np.roll(points[:-1], -vertex, axis=0)
        return Stroke(np.vstack([ring, ring[:1]]), True)
    return Stroke(points[::-1].copy() if reverse else points, False)


def travel(strokes: Sequence[Stroke]) -> float:
    """The pen-up travel in the board's plane from each stroke's end to the next one's start."""
    return float(sum(np.linalg.norm(b.points[0] - a.points[-1]) for a, b in zip(strokes[:-1], strokes[1:])))


def ordered(strokes: Sequence[Stroke], start: Sequence[float]) -> list[Stroke]:
    """The strokes ordered and directed to shorten the pen-up travel, beginning nearest ``start``:
    nearest neighbour (an open stroke entered at either end, a closed one at any of its points), then
    2-opt (reversing a run of strokes reverses each open one in it)."""
    left = list(strokes)
    here = np.asarray(start, dtype=float)
    chosen: list[Stroke] = []
    while left:
        best = None
        for index, (points, closed) in enumerate(left):
            candidates = points[:-1] if closed else points[[0, -1]]
            distances = np.linalg.norm(candidates - here, axis=1)
            at = int(np.argmin(distances))
            if best is None or distances[at] < best[0]:
                best = (float(distances[at]), index, at)
        _, index, at = best
        stroke = left.pop(index)
        stroke = _entry(stroke, at == 1, at) if stroke.closed or at == 1 else stroke
        chosen.append(stroke)
        here = stroke.points[-1]
    return _two_opt(chosen)


def _two_opt(order: list[Stroke]) -> list[Stroke]:
    """2-opt on the stroke order: a run reversed (each open stroke in it too) where the travel shortens,
    each first stroke's best run at once."""
    count = len(order)
    starts = np.array([s.points[0] for s in order])
    ends = np.array([s.points[-1] for s in order])
    for _ in range(TWO_OPT_PASSES):
        better = False
        for i in range(1, count - 1):
            last = np.arange(i + 1, count)
            after = np.minimum(last + 1, count - 1)
            tail = last + 1 < count  # a run to the end has no stroke after it
            old = _length(starts[i] - ends[i - 1]) + tail * _length(starts[after] - ends[last])
            new = _length(ends[last] - ends[i - 1]) + tail * _length(starts[after] - starts[i])
            gain = old - new
            j = int(last[np.argmax(gain)])
            if gain.max() > 1e-9:
                order[i:j + 1] = [s if s.closed else Stroke(s.points[::-1].copy(), False)
                                  for s in reversed(order[i:j + 1])]
                starts[i:j + 1], ends[i:j + 1] = ends[i:j + 1][::-1].copy(), starts[i:j + 1][::-1].copy()
                better = True
        if not better:
            break
    return order


def _length(vectors: np.ndarray) -> np.ndarray:
    """The lengths of 2-D vectors (the last axis), without `np.linalg.norm`'s overhead per call."""
    return np.sqrt((vectors * vectors).sum(axis=-1))


def resampled(points: np.ndarray, spacing: float) -> np.ndarray:
    """The polyline with points at most ``spacing`` apart, its own points all kept (its corners stay)."""
    if len(points) < 2:
        return points
    steps = np.diff(points, axis=0)
    counts = np.maximum(np.ceil(_length(steps) / spacing).astype(int), 1)
    segment = np.repeat(np.arange(len(steps)), counts)
    # The k-th new point of a segment is k / count of the way along it (k = 1 .. count).
    within = np.arange(len(segment)) - np.repeat(np.cumsum(counts) - counts, counts) + 1
    return np.vstack([points[:1], points[segment] + steps[segment] * (within / counts[segment])[:, None]])
