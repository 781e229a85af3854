"""The measures of issue 34 on what plays: the tip once a frame, the pen once a frame, the keys.

- zigzag: the pen-down path's length (pen down: the tip within the contact distance of the board)
  over the same path smoothed by a Gaussian of `ZIGZAG_SIGMA` units of its length, both over each
  run's interior (`ZIGZAG_INSET` units in from its ends);
- stutter: the median over pen-down frames of |v[i+1] - 2 v[i] + v[i-1]| over the run's mean speed,
  v the tip's speed from one frame to the next;
- within 1 mm: the share of the pen's down frames on which the tip is within 1 mm of the board;
- keys: the median over channels of a channel's keys over the seconds they span;
- chalk: the chalk (pen down and touching) against the ideal strokes both ways, at worst (units);
- the two-thirds law: the benchmark's own fit (`timing.sampled_motion`, `timing.power_law_fit`)
  over the pen-down runs, one sample a frame;
- chalk with the pen up: frames on which the tip touches the board with the pen up, and the farthest
  of them from every stroke.
Pure numpy.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Sequence

import numpy as np

from ..drawing.chalk import contact_runs, distances_to_segments, pen_mask
from .key_fit import chalk_metrics
from .timing import arc_length, power_law_fit, sampled_motion, smoothed_path

ZIGZAG_SIGMA = 1.0  # thesis units of path: the zigzag's smoothing
ZIGZAG_INSET = 3.0  # thesis units in from each end of a run left out of the zigzag
ZIGZAG_SPACING = 0.05  # thesis units: the path's resampling for its smoothing
LEAST_RUN = 8  # frames: a shorter pen-down run has no speed profile to fit
MILLIMETRE = 0.001  # metres


@dataclass(frozen=True)
class PlayedMetrics:
    """The played measures (see the module's text); None where a measure has nothing to measure."""

    zigzag: float | None
    stutter: float | None
    within_1mm: float | None
    keys_per_second: float | None
    chalk_to_strokes: float | None
    strokes_to_chalk: float | None
    power_law_slope: float | None
    power_law_r2: float | None
    pen_up_touching: int
    pen_up_touch_from_strokes: float
    seconds: float

    def to_dict(self) -> dict:
        return {key: (None if value is None else round(value, 4) if isinstance(value, float) else value)
                for key, value in asdict(self).items()}


def zigzag(tips: np.ndarray, touching: np.ndarray) -> float | None:
    """The pen-down path's length over its smoothed length, over the runs' interiors."""
    raw = smooth = 0.0
    for first, last in contact_runs(touching):
        run = tips[first:last + 1]
        length = arc_length(run)[-1]
        if length <= 2 * ZIGZAG_INSET + ZIGZAG_SPACING:
            continue
        path = smoothed_path(run, ZIGZAG_SIGMA, ZIGZAG_SPACING)
        inside = np.interp([ZIGZAG_INSET, length - ZIGZAG_INSET], path.raw, path.progress)
        raw += length - 2 * ZIGZAG_INSET
        smooth += float(inside[1] - inside[0])
    return raw / smooth if smooth > 0 else None


def stutter(tips: np.ndarray, touching: np.ndarray) -> float | None:
    """The median frame-to-frame change of the tip's speed change over the run's mean speed."""
    values = []
    for first, last in contact_runs(touching):
        speed = np.linalg.norm(np.diff(tips[first:last + 1], axis=0), axis=1)
        if len(speed) < 3 or speed.mean() <= 0:
            continue
        values.append(np.abs(speed[2:] - 2 * speed[1:-1] + speed[:-2]) / speed.mean())
    return float(np.median(np.concatenate(values))) if values else None


def within(tips: np.ndarray, pen: np.ndarray, board_z: float, distance: float) -> float | None:
    """The share of the pen's down frames with the tip within ``distance`` units of the board."""
    if not pen.any():
        return None
    return float(np.mean(np.abs(tips[pen, 2] - board_z) <= distance))


def keys_per_second(key_frames: Sequence[np.ndarray], fps: float) -> float | None:
    """The median over channels of a channel's keys over the seconds from its first key to its last."""
    rates = [len(frames) / ((frames[-1] - frames[0]) / fps) for frames in key_frames
             if len(frames) > 1 and frames[-1] > frames[0]]
    return float(np.median(rates)) if rates else None


def power_law(tips: np.ndarray, touching: np.ndarray) -> tuple[float | None, float | None]:
    """(slope, R²) of the benchmark's fit of log speed on log curvature over the pen-down runs."""
    speeds, curvatures, steadies = [], [], []
    for first, last in contact_runs(touching):
        if last - first < LEAST_RUN:
            continue
        speed, curve, steady = sampled_motion(np.arange(first, last + 1, dtype=float), tips[first:last + 1])
        speeds.append(speed), curvatures.append(curve), steadies.append(steady)
    if not speeds:
        return None, None
    fit = power_law_fit(np.concatenate(speeds), np.concatenate(curvatures), np.concatenate(steadies))
    return (None, None) if np.isnan(fit.exponent) else (fit.exponent, fit.r2)


def played_metrics(tips: np.ndarray, pen: np.ndarray, strokes: Sequence[np.ndarray], board_z: float,
                   unit: float, contact: float, fps: float, key_frames: Sequence[np.ndarray] = ()) -> PlayedMetrics:
    """The measures of the tip ``tips`` (F, 3) played once a frame with the ``pen`` (F,) drawing the
    ideal ``strokes`` on the board z = ``board_z`` (``unit`` metres a unit, ``contact`` units)."""
    tips, pen = np.asarray(tips, dtype=float), np.asarray(pen, dtype=bool)
    touching = pen_mask(tips, board_z, contact)
    lines = [np.atleast_2d(np.asarray(line, dtype=float))[:, :2] for line in strokes]
    lines = [np.vstack([line, line]) if len(line) == 1 else line for line in lines]  # a dot: a point-long line
    chalk = chalk_metrics(tips, pen, lines, (board_z, contact)) if (pen & touching).any() else None
    slope, r2 = power_law(tips, touching)
    lifted = ~pen & touching
    stray = 0.0
    if lifted.any() and lines:
        starts, ends = np.concatenate([line[:-1] for line in lines]), np.concatenate([line[1:] for line in lines])
        stray = float(distances_to_segments(tips[lifted, :2], starts, ends).max())
    return PlayedMetrics(zigzag(tips, touching), stutter(tips, touching), within(tips, pen, board_z, MILLIMETRE / unit),
                         keys_per_second(key_frames, fps), None if chalk is None else chalk[0],
                         None if chalk is None else chalk[2], slope, r2, int(lifted.sum()), stray,
                         (len(tips) - 1) / fps)
