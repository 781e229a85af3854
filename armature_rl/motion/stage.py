"""The motion stage: a figure's learned poses to the motion Blender plays, smooth, on the board pen down,
keyed sparsely; and the played measures.  A clean-up after learning, like motion capture's: the learned
strings stay as they were (the knowledge base); they choose the posture and show the path is
reachable, and the ideal strokes choose where the chalk goes.  Pure numpy.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Sequence

import numpy as np

from ..core.rig import Rig
from ..drawing.chalk import DEFAULT_CONTACT
from .bezier_keys import MAX_GAP, BezierKeys, evaluate, fit_keys
from .pacing import Pacing
from .played import PlayedMetrics, played_metrics
from .trajectory import ContactReport, smooth_trajectory

PLANE_TOLERANCE = 0.25  # thesis units: how far in the board's plane the keys may play the tip from the trajectory
NORMAL_TOLERANCE = 0.0005  # metres: and off the board's plane, pen down (half the 1 mm goal)
PEN_UP_TOLERANCE = 1.0  # thesis units, pen up (and never into the contact distance the trajectory clears)

@dataclass(frozen=True)
class MotionSettings:
    """The stage's settings (the modules' constants unless a caller chooses otherwise)."""

    pacing: Pacing = field(default_factory=Pacing)
    contact: float = DEFAULT_CONTACT
    plane_tolerance: float = PLANE_TOLERANCE
    normal_tolerance: float = NORMAL_TOLERANCE
    max_gap: int = MAX_GAP

@dataclass(frozen=True)
class PlayedMotion:
    """What plays, from frame 0: ``frames`` (F,), the joint ``angles`` (F, J) degrees as the keys play
    them, the ``pen`` (F,), the ``keys`` per channel (degrees; one per joint, at ``key_frames``), the
    ``contact`` report, the ``metrics`` of the tip as played, and the per-frame trajectory the keys
    reproduce (``smooth``, (F, J) degrees)."""

    frames: np.ndarray
    angles: np.ndarray
    pen: np.ndarray
    keys: tuple[BezierKeys, ...]
    key_frames: np.ndarray
    contact: ContactReport
    metrics: PlayedMetrics
    smooth: np.ndarray

def _tolerances(rig: Rig, tips: np.ndarray, pen: np.ndarray, settings: MotionSettings) -> tuple:
    """(in the plane, off it) per frame: tight pen down and near the board, loose in the air, where the
    played tip must still stay out of the contact distance the trajectory keeps out of."""
    height = np.abs(tips[:, 2] - rig.board_z)
    near = pen | (height <= 2 * settings.contact)
    plane = np.where(near, settings.plane_tolerance, PEN_UP_TOLERANCE)
    tight = settings.normal_tolerance / rig.unit
    normal = np.where(near, tight, np.clip(0.5 * (height - settings.contact), tight, PEN_UP_TOLERANCE))
    return plane, normal

def play_motion(rig: Rig, poses: np.ndarray, pen: Sequence[bool] | None, strokes: Sequence[np.ndarray],
                speed: float, fps: float, settings: MotionSettings = MotionSettings()) -> PlayedMotion:
    """The played motion of a figure's learned ``poses`` (N+1, J) degrees on ``rig``, with the ``pen``
    per pose (None: a figure, pen down throughout), drawing the ideal ``strokes`` (board polylines),
    at ``speed`` thesis units a second pen down (the median) and ``fps`` frames a second."""
    path = smooth_trajectory(rig, poses, pen, strokes, speed, fps, settings.pacing, settings.contact)
    tips = rig.forward_kinematics(path.angles)
    plane, normal = _tolerances(rig, tips, path.pen, settings)

    def error(first: int, played: np.ndarray) -> np.ndarray:
        gap = rig.forward_kinematics(played) - tips[first:first + len(played)]
        return np.maximum(np.linalg.norm(gap[:, :2], axis=1) / plane[first:first + len(played)],
                          np.abs(gap[:, 2]) / normal[first:first + len(played)])

    key_frames, keys = fit_keys(path.angles, path.velocity, error, np.ones(len(tips)), settings.max_gap, path.breaks)
    angles = np.column_stack([evaluate(channel, path.frames) for channel in keys])
    metrics = played_metrics(rig.forward_kinematics(angles), path.pen, strokes, float(rig.board_z), rig.unit,
                             settings.contact, fps, [channel.frames for channel in keys])
    return PlayedMotion(path.frames, angles, path.pen, tuple(keys), key_frames, path.contact, metrics, path.angles)

__all__ = ["MILLIMETRE", "MotionSettings", "PlayedMotion", "play_motion"]

def shifted(played: PlayedMotion, offset: float) -> PlayedMotion:
    """``played`` from frame ``offset`` on (its frames, its keys and their handles moved by ``offset``)."""
    def moved(keys: BezierKeys) -> BezierKeys:
        return BezierKeys(keys.frames + offset, keys.values, keys.left + [offset, 0.0], keys.right + [offset, 0.0])
    return replace(played, frames=played.frames + offset, key_frames=played.key_frames + offset,
                   keys=tuple(moved(channel) for channel in played.keys))


def played_summary(played: PlayedMotion) -> dict:
    """What a record and a report say of the played motion, beside the learned path's metrics: its
    measures, whether contact was kept (and where not, stroke by stroke), its keys."""
    lost = [{"stroke": stretch.stroke, "first_frame": round(stretch.first_frame, 2),
             "last_frame": round(stretch.last_frame, 2), "worst": round(stretch.worst, 4)}
            for stretch in played.contact.lost]
    return {**played.metrics.to_dict(), "contact_kept": bool(played.contact.kept),
            "contact_worst": round(float(played.contact.worst), 4), "contact_lost": lost,
            "key_frames": int(len(played.key_frames)), "channels": int(len(played.keys))}
