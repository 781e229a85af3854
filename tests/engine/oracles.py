"""Test oracles: closed forms and stand-in reaches the product does not use, kept beside the tests
that check the product against them."""

from typing import Sequence

import numpy as np


def arm2_closed_form(poses: np.ndarray, a1: float, a2: float) -> np.ndarray:
    """Eq. 4.1, the thesis's closed form for the 2-DOF arm (z is 0)."""
    poses = np.radians(np.atleast_2d(np.asarray(poses, dtype=float)))
    t1, t2 = poses[:, 0], poses[:, 1]
    x = a1 * np.cos(t1) + a2 * np.cos(t1 + t2)
    y = a1 * np.sin(t1) + a2 * np.sin(t1 + t2)
    return np.stack([x, y, np.zeros_like(x)], axis=1)


def arm4_closed_form(poses: np.ndarray, a1: float, a2: float) -> np.ndarray:
    """Eq. 5.4, the thesis's closed form for the 4-DOF arm."""
    poses = np.radians(np.atleast_2d(np.asarray(poses, dtype=float)))
    t1, t2, t3, t4 = poses.T
    planar = a1 * np.cos(t3) + a2 * np.cos(t3 + t4)
    lift = a1 * np.sin(t3) + a2 * np.sin(t3 + t4)
    x = np.cos(t1) * np.sin(t2) * planar - np.sin(t1) * lift
    y = -np.cos(t2) * planar
    z = np.sin(t1) * np.sin(t2) * planar + np.cos(t1) * lift
    return np.stack([x, y, z], axis=1)


def to_board(points: np.ndarray) -> np.ndarray:
    """Thesis-frame points (m, 3) as board-reading points (m, 2): u = -x, v = y."""
    points = np.asarray(points, dtype=float)
    return np.column_stack([-points[:, 0], points[:, 1]])


def disc_reach(radius: float, centre: Sequence[float] = (0.0, 0.0)):
    """A reach estimate: every board point within ``radius`` of ``centre`` (thesis x, y).
    For a two-link arm whose shoulder projects to the origin, radius = sqrt((a1 + a2)^2 - c^2)."""
    radius = float(radius)
    cx, cy = float(centre[0]), float(centre[1])

    def distances(points: np.ndarray) -> np.ndarray:
        points = np.asarray(points, dtype=float)
        return np.maximum(np.hypot(points[:, 0] - cx, points[:, 1] - cy) - radius, 0.0)

    return distances




def bone_frames(chain, poses: np.ndarray) -> np.ndarray:
    """Each bone's posed frame in the task frame, (N, bones, 4, 4), of a `chain.Chain`: the plain
    product of 4x4 matrices its fast forward kinematics must agree with."""
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    current = np.broadcast_to(chain.base_matrix(), (poses.shape[0], 4, 4)).copy()
    frames = np.empty((poses.shape[0], len(chain.bones), 4, 4))
    for k, (bone, rotation) in enumerate(zip(chain.bones, chain.bone_rotations(poses))):
        posed = np.zeros((poses.shape[0], 4, 4))
        posed[:, :3, :3] = rotation
        posed[:, 3, 3] = 1.0
        current = current @ np.asarray(bone.rest, dtype=float) @ posed
        frames[:, k] = current
    return frames
