"""Sparse Bezier keys that reproduce a per-frame joint trajectory, with handles an animator can edit,
and their evaluation as Blender plays a BEZIER F-curve.

A key is (frame, value) with a left and a right handle, points (frame, value) on either side (the
Graph Editor's).  The fit puts each key's handles on the trajectory's tangent there, a third of the way
to the neighbouring keys (ALIGNED handles: the curve's slope is the same on both sides, so the motion
is smooth through the key; with handles at the thirds the frame runs evenly along each segment and
the value is a cubic Hermite curve).  Keys go on whole frames, shared by the channels (one pose per
key, as an animator keys), placed greedily: each segment is as long as the played tip stays within
the tolerance of the trajectory's at every frame, so keys gather where the motion bends.
`evaluate` plays any handles, an animator's edits too, as Blender does (`BKE_fcurve_correct_bezpart`
then the cubic's root in frame; tests/blender/test_bezier_keys.py compares it with Blender's).
Pure numpy; cost linear in the frames.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

MAX_GAP = 24  # frames: the longest segment between two keys tried
ROOTS = 48  # bisection rounds for a segment's parameter at a frame (2^-48 of the segment: exact in float)


@dataclass(frozen=True)
class BezierKeys:
    """One channel's keys: ``frames`` (k,), ``values`` (k,), and each key's ``left`` and ``right``
    handles (k, 2) as (frame, value) points."""

    frames: np.ndarray
    values: np.ndarray
    left: np.ndarray
    right: np.ndarray


def aligned_keys(frames: np.ndarray, values: np.ndarray, slopes: np.ndarray) -> BezierKeys:
    """Keys at ``frames`` holding ``values`` with slopes ``slopes`` (value per frame), each handle a third
    of the way to the neighbouring key (the end keys' outer handles mirror their inner ones)."""
    frames, values, slopes = (np.asarray(x, dtype=float) for x in (frames, values, slopes))
    gaps = np.diff(frames)
    before = np.concatenate([gaps[:1], gaps]) / 3.0 if len(gaps) else np.ones(len(frames)) / 3.0
    after = np.concatenate([gaps, gaps[-1:]]) / 3.0 if len(gaps) else np.ones(len(frames)) / 3.0
    left = np.column_stack([frames - before, values - slopes * before])
    right = np.column_stack([frames + after, values + slopes * after])
    return BezierKeys(frames, values, left, right)


def _corrected(x0, x1, x2, x3):
    """Blender's `BKE_fcurve_correct_bezpart`: a handle whose frame reaches past the segment's other key
    is shortened to reach it, so the frame grows along the segment: each handle's scale (1 if short)."""
    span = x3 - x0
    into, out = np.abs(x1 - x0), np.abs(x3 - x2)
    return (np.where(into > span, span / np.maximum(into, 1e-300), 1.0),
            np.where(out > span, span / np.maximum(out, 1e-300), 1.0))


def evaluate(keys: BezierKeys, at: np.ndarray) -> np.ndarray:
    """The channel's value at frames ``at`` as Blender plays its BEZIER keys (constant before the first
    key and after the last)."""
    at = np.asarray(at, dtype=float)
    frames, values = keys.frames, keys.values
    if len(frames) == 1:
        return np.full(at.shape, values[0])
    seg = np.clip(np.searchsorted(frames, at, side="right") - 1, 0, len(frames) - 2)
    x0, x3, y0, y3 = frames[seg], frames[seg + 1], values[seg], values[seg + 1]
    x1, y1 = keys.right[seg, 0], keys.right[seg, 1]
    x2, y2 = keys.left[seg + 1, 0], keys.left[seg + 1, 1]
    first, second = _corrected(x0, x1, x2, x3)
    x1c, y1c = x0 + first * (x1 - x0), y0 + first * (y1 - y0)
    x2c, y2c = x3 + second * (x2 - x3), y3 + second * (y2 - y3)
    low, high = np.zeros(at.shape), np.ones(at.shape)
    target = np.clip(at, x0, x3)
    for _round in range(ROOTS):  # x(t) grows on [0, 1] once corrected: bisection finds its root
        t = 0.5 * (low + high)
        x = _cubic(x0, x1c, x2c, x3, t)
        low, high = np.where(x < target, t, low), np.where(x < target, high, t)
    value = _cubic(y0, y1c, y2c, y3, 0.5 * (low + high))
    return np.where(at <= frames[0], values[0], np.where(at >= frames[-1], values[-1], value))


def _cubic(p0, p1, p2, p3, t):
    s = 1.0 - t
    return s * s * s * p0 + 3 * s * s * t * p1 + 3 * s * t * t * p2 + t * t * t * p3


def _hermite(angles: np.ndarray, slopes: np.ndarray, a: int, b: int) -> np.ndarray:
    """The channels (J) between keys at whole frames ``a`` and ``b`` as aligned handles at the thirds
    play them: the cubic Hermite curve through both keys' values and slopes, at frames a..b."""
    t = (np.arange(a, b + 1) - a) / (b - a)
    h00, h10 = 2 * t ** 3 - 3 * t ** 2 + 1, t ** 3 - 2 * t ** 2 + t
    h01, h11 = -2 * t ** 3 + 3 * t ** 2, t ** 3 - t ** 2
    span = float(b - a)
    return (h00[:, None] * angles[a] + h10[:, None] * span * slopes[a]
            + h01[:, None] * angles[b] + h11[:, None] * span * slopes[b])


def fit_keys(angles: np.ndarray, slopes: np.ndarray, error: Callable[[int, np.ndarray], np.ndarray],
             tolerance: np.ndarray, max_gap: int = MAX_GAP,
             keep: np.ndarray = np.zeros(0, dtype=np.int64)) -> tuple[np.ndarray, list[BezierKeys]]:
    """(the key frames, each channel's keys) of a trajectory ``angles`` (F, J) with ``slopes`` (F, J)
    per frame: from each key the next is the farthest frame (up to ``max_gap``) such that ``error(a,
    played)``, the error (one per frame) of the channels ``played`` at frames a..b, is within
    ``tolerance`` (F,) at every frame of the segment (cost: ``max_gap`` tries a key).  The frames in
    ``keep`` (where the motion's acceleration changes: a cubic cannot bend there) are always keys."""
    count = len(angles)
    keep = np.unique(np.concatenate([np.asarray(keep, dtype=np.int64), [count - 1]]))
    keyed, a = [0], 0
    while a < count - 1:
        best = a + 1
        limit = int(keep[np.searchsorted(keep, a, side="right")])
        for b in range(a + 2, min(a + max_gap, limit) + 1):
            if not np.any(error(a, _hermite(angles, slopes, a, b)) > tolerance[a:b + 1]):
                best = b  # the farthest that passes (a longer segment may pass where a shorter one fails)
        keyed.append(best)
        a = best
    frames = np.array(keyed)
    return frames, [aligned_keys(frames, angles[frames, j], slopes[frames, j]) for j in range(angles.shape[1])]
