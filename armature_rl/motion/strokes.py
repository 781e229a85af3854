"""Which ideal stroke a learned pen-down run draws, and the targets on it: what the played hand follows
instead of the learned staircase.

A run draws the stroke nearest on average to its tips.  Its tips are followed along the stroke (each
one's arc length, searched near the last one's, so a stroke that crosses itself is not confused), and
the run covers the stroke from where its first tip is to where its last is, snapped to the stroke's
ends within `SNAP` units (the learner stops within its tolerance of a vertex).  Pure numpy.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..drawing.chalk import distances_to_segments
from .timing import arc_length

SPACING = 0.25  # thesis units between two targets on a stroke
SNAP = 3.0  # thesis units: a run starting or ending this near a stroke's end starts or ends there
TRACK = 6.0  # thesis units of stroke either side of the last tip's place searched for the next tip's
NEAR = 8.0  # thesis units: a stroke whose box is this much farther from a run's than the nearest is not its
CLOSED = 0.5  # thesis units: a stroke whose ends are this close is a closed curve (a circle)


@dataclass(frozen=True)
class Covered:
    """The part of ``stroke`` (its index) a run draws: ``targets`` (m, 2) every `SPACING` at most from
    where it starts to where it ends, ``along`` (m,) their arc length on it from the first target, and
    ``learned`` (m,) the learned pose (a fractional index into the run) at each target."""

    stroke: int
    targets: np.ndarray
    along: np.ndarray
    learned: np.ndarray


def _nearest_on(points: np.ndarray, line: np.ndarray, lengths: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(arc length, distance) of the nearest point of the polyline ``line`` (k, 2) to each of ``points``."""
    starts, gaps = line[:-1], np.diff(line, axis=0)
    square = np.maximum(np.einsum("ij,ij->i", gaps, gaps), 1e-18)
    rel = points[:, None, :] - starts[None, :, :]
    share = np.clip(np.einsum("pij,ij->pi", rel, gaps) / square, 0.0, 1.0)
    gap = np.linalg.norm(rel - share[..., None] * gaps[None], axis=2)
    best = np.argmin(gap, axis=1)
    rows = np.arange(len(points))
    seg = np.sqrt(square)
    return lengths[best] + share[rows, best] * seg[best], gap[rows, best]


def _track(tips: np.ndarray, line: np.ndarray, start: float) -> np.ndarray:
    """Each tip's arc length along ``line``, the first at ``start``, each next one searched within
    `TRACK` of the last one's, and as far again as the tip moved (a coarse grid's tips are a step of 10
    degrees apart, 11 units on arm4's reach; cost linear in the tips)."""
    lengths = arc_length(line)
    along = np.empty(len(tips))
    along[0] = start
    for index in range(1, len(tips)):
        reach = TRACK + float(np.linalg.norm(tips[index] - tips[index - 1]))
        low = max(int(np.searchsorted(lengths, along[index - 1] - reach)) - 1, 0)
        high = min(int(np.searchsorted(lengths, along[index - 1] + reach)) + 1, len(line) - 1)
        high = max(high, low + 1)
        along[index] = _nearest_on(tips[index:index + 1], line[low:high + 1], lengths[low:high + 1])[0][0]
    return along


def _point_at(line: np.ndarray, lengths: np.ndarray, at: np.ndarray) -> np.ndarray:
    return np.column_stack([np.interp(at, lengths, line[:, k]) for k in range(line.shape[1])])


def nearest_stroke(tips: np.ndarray, strokes: Sequence[np.ndarray]) -> int:
    """The stroke (index) nearest on average to ``tips`` (n, 2), among those whose bounding box comes
    within `NEAR` units of the tips' (a long text's runs are each measured against a few strokes, not
    all: the cost stays linear in the text)."""
    low, high = tips.min(axis=0), tips.max(axis=0)
    boxes = np.array([np.concatenate([line.min(axis=0), line.max(axis=0)]) for line in strokes])
    gaps = np.maximum(np.maximum(boxes[:, :2] - high, low - boxes[:, 2:]), 0.0).max(axis=1)
    candidates = np.flatnonzero(gaps <= gaps.min() + NEAR)
    means = []
    for index in candidates:
        line = strokes[index]
        starts, ends = (line[:-1], line[1:]) if len(line) > 1 else (line, line)
        means.append(float(distances_to_segments(tips, starts, ends).mean()))
    return int(candidates[int(np.argmin(means))])


def cover(tips: np.ndarray, strokes: Sequence[np.ndarray]) -> Covered:
    """The part of its nearest stroke a run of learned ``tips`` (n, 2) on the board draws."""
    tips = np.atleast_2d(np.asarray(tips, dtype=float))[:, :2]
    index = nearest_stroke(tips, strokes)
    line = np.atleast_2d(np.asarray(strokes[index], dtype=float))[:, :2]
    total = float(arc_length(line)[-1]) if len(line) > 1 else 0.0
    lengths = arc_length(line)
    start = float(_nearest_on(tips[:1], line, lengths)[0][0]) if total > 1e-9 else 0.0
    if total <= 1e-9 or len(tips) == 1:  # a dot, or a tap: the stroke's point nearest the tip
        return Covered(index, _point_at(line, lengths, np.array([start])), np.zeros(1), np.zeros(1))
    closed = bool(np.linalg.norm(line[0] - line[-1]) <= CLOSED)
    if closed:  # a circle followed from its middle lap of three: the run may go either way round
        line, start = np.vstack([line, line[1:], line[1:]]), start + total
        lengths = arc_length(line)
    along = _track(tips, line, start)
    first, last = along[0], along[-1]
    if not closed:
        first = 0.0 if first <= SNAP else total if first >= total - SNAP else first
        last = 0.0 if last <= SNAP else total if last >= total - SNAP else last
    elif abs(last - first) >= total - SNAP:  # round the whole curve, from where the run starts
        last = first + np.sign(last - first) * total
    count = max(int(np.ceil(abs(last - first) / SPACING)), 1) + 1
    at = np.linspace(first, last, count)
    # The learned pose at each target: where the run's tips are along the stroke, kept monotone
    # in the drawing's direction (a tip that steps back along the stroke does not turn time back).
    sign = 1.0 if last >= first else -1.0
    reached = np.maximum.accumulate(sign * along)
    learned = np.interp(sign * at, reached + 1e-9 * np.arange(len(reached)), np.arange(len(tips), dtype=float))
    return Covered(index, _point_at(line, lengths, at), np.abs(at - first), learned)
