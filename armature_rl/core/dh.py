"""Denavit-Hartenberg forward kinematics (thesis step 1): a link's A-matrix, and the hand of a rig's
poses through its links, on numpy arrays or, for a few poses, on Python floats.

`Rig` (`rig.py`) holds the rig as data and calls these; a chain rig's hands come from its `Chain`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# Up to this many poses forward kinematics runs on Python floats (`few_hands`): numpy's
# per-call cost is most of the time for the few poses of a Jacobian or an IK step.
FEW_POSES = 16
NUDGE_SHARED_MIN = 256  # poses from which `Rig.nudged_hands` shares the links before a moved joint
NUDGE_SHARED_MIN_CHAIN = 100  # and a chain's bones (`Chain.nudged_hands`; 6 joints gain from 60, 4 from 150)


@dataclass(frozen=True)
class DHLink:
    a: float
    alpha: float
    d: float
    theta_offset: float


def through_link(state: tuple, c: np.ndarray, s: np.ndarray, link: DHLink) -> tuple:
    """The frame after ``link`` at angles of cosines ``c`` and sines ``s`` (N, 1) from the frame before it, each frame as
    its rotation's three columns (N, 3) and its origin (N, 3): the same products in the same order as the
    stacked (N, 3, 3) form, without a stack and strided reads per link."""
    first, second, third, origin = state
    ca, sa = math.cos(math.radians(link.alpha)), math.sin(math.radians(link.alpha))
    x_axis = first * c + second * s
    y_axis = -first * s + second * c
    z_axis = third
    origin = origin + link.a * x_axis + link.d * z_axis
    return x_axis, y_axis * ca + z_axis * sa, -y_axis * sa + z_axis * ca, origin


def dh_matrices(theta_deg: np.ndarray, link: DHLink) -> np.ndarray:
    """The standard DH A-matrices Rz(theta) Tz(d) Tx(a) Rx(alpha), shape (N, 4, 4)."""
    theta = np.radians(np.asarray(theta_deg, dtype=float))
    alpha = math.radians(link.alpha)
    c, s = np.cos(theta), np.sin(theta)
    ca, sa = math.cos(alpha), math.sin(alpha)
    matrices = np.zeros(theta.shape + (4, 4))
    matrices[..., 0, 0] = c
    matrices[..., 0, 1] = -s * ca
    matrices[..., 0, 2] = s * sa
    matrices[..., 0, 3] = link.a * c
    matrices[..., 1, 0] = s
    matrices[..., 1, 1] = c * ca
    matrices[..., 1, 2] = -c * sa
    matrices[..., 1, 3] = link.a * s
    matrices[..., 2, 1] = sa
    matrices[..., 2, 2] = ca
    matrices[..., 2, 3] = link.d
    matrices[..., 3, 3] = 1.0
    return matrices


def forward_kinematics(rig, poses: np.ndarray) -> np.ndarray:
    """Hand positions (N, 3) in the thesis frame for poses (N, J) in degrees."""
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    if rig.chain is not None:
        return rig.chain.forward_kinematics(poses)
    if 0 < poses.shape[0] <= FEW_POSES:
        return few_hands(rig._dh_numbers, poses)
    # Only the translation column is needed, so chain (rotation, origin)
    # instead of full 4x4 products: about three times faster for the
    # whole grid, and this runs once per rig and learning task.
    state = base_state(rig, poses.shape[0])
    for k, link in enumerate(rig.dh):
        theta = np.radians(poses[:, k] + link.theta_offset)
        state = through_link(state, np.cos(theta)[:, None], np.sin(theta)[:, None], link)
    return state[3]



def nudged_hands(rig, poses: np.ndarray, h: float) -> np.ndarray:
    """The hand at each pose (N, J) and at it with each joint in turn ``h`` degrees further, (N, J+1, 3):
    bit for bit `forward_kinematics` of those N (J+1) poses (a numerical Jacobian's), but a pose moved
    at joint k goes on from its pose's frame before k, and shares its sines and cosines after it:
    J (J+3)/2 links' products and 2J sines of N poses instead of J (J+1) of each."""
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    n, j = poses.shape
    if rig.chain is not None and n >= NUDGE_SHARED_MIN_CHAIN:
        shared = rig.chain.nudged_hands(poses, h)
        if shared is not None:
            return shared
    # -0.0 + 0.0 is 0.0: a batch's unmoved angles are pose + h * 0, which may change a zero's sign.
    # Below `NUDGE_SHARED_MIN` poses the 2J calls cost more than the products they save.
    if rig.chain is not None or n < NUDGE_SHARED_MIN or (np.signbit(poses) & (poses == 0)).any():
        batch = np.repeat(poses[:, None, :], j + 1, axis=1)
        batch[:, 1:, :] += h * np.eye(j)[None]
        return rig.forward_kinematics(batch.reshape(-1, j)).reshape(n, j + 1, 3)
    # Through link k go the poses and those moved at a joint before k (each as far as its pose's
    # frame before the move), and the poses moved at k, which go on from the poses' frame there:
    # J calls on (2..J+1) N rows, in the order [poses, moved at 0, ..., moved at J-1].
    state = base_state(rig, 2 * n)
    for k, link in enumerate(rig.dh):
        theta = np.radians(poses[:, k] + link.theta_offset)
        moved = np.radians((poses[:, k] + h) + link.theta_offset)
        if k:
            state = tuple(np.concatenate([part, part[:n]]) for part in state)
        c = np.concatenate([np.tile(np.cos(theta), k + 1), np.cos(moved)])[:, None]
        s = np.concatenate([np.tile(np.sin(theta), k + 1), np.sin(moved)])[:, None]
        state = through_link(state, c, s, link)
    return state[3].reshape(j + 1, n, 3).transpose(1, 0, 2)



def base_state(rig, count: int) -> tuple:
    """`through_link`'s state before the first link: the base's columns (3,), which broadcast against
    the first link's (N, 1) angles by themselves, and the origin (N, 3)."""
    base = np.asarray(rig.base, dtype=float)
    return base[:, 0], base[:, 1], base[:, 2], np.zeros((count, 3))



def dh_numbers(rig) -> tuple:
    """What `few_hands` reads of the DH rows: the theta offsets (J,), per link (a, d, cos alpha,
    sin alpha) as `forward_kinematics` computes them, and the base's columns, as Python floats."""
    offsets = np.array([link.theta_offset for link in rig.dh], dtype=float)
    links = tuple((link.a, link.d, math.cos(math.radians(link.alpha)), math.sin(math.radians(link.alpha)))
                  for link in rig.dh)
    base = np.asarray(rig.base, dtype=float)
    return offsets, links, tuple(tuple(base[:, k].tolist()) for k in range(3))



def few_hands(numbers: tuple, poses: np.ndarray) -> np.ndarray:
    """`forward_kinematics` of a few poses (a Jacobian's, one IK step's): the same products and
    sums in the same order, on Python floats after numpy's own cosines and sines (one call each
    for every link, not one per link), so the same numbers bit for bit in a tenth of the time."""
    offsets, links, (first, second, third) = numbers
    theta = np.radians(poses[:, :len(links)] + offsets)
    hands = []
    for cosines, sines in zip(np.cos(theta).tolist(), np.sin(theta).tolist()):
        (f0, f1, f2), (g0, g1, g2), (h0, h1, h2) = first, second, third
        o0 = o1 = o2 = 0.0
        for (a, d, ca, sa), c, s in zip(links, cosines, sines):
            x0, x1, x2 = f0 * c + g0 * s, f1 * c + g1 * s, f2 * c + g2 * s
            y0, y1, y2 = -f0 * s + g0 * c, -f1 * s + g1 * c, -f2 * s + g2 * c
            o0, o1, o2 = o0 + a * x0 + d * h0, o1 + a * x1 + d * h1, o2 + a * x2 + d * h2
            f0, f1, f2 = x0, x1, x2
            g0, g1, g2, h0, h1, h2 = (y0 * ca + h0 * sa, y1 * ca + h1 * sa, y2 * ca + h2 * sa,
                                      -y0 * sa + h0 * ca, -y1 * sa + h1 * ca, -y2 * sa + h2 * ca)
        hands.append((o0, o1, o2))
    return np.array(hands, dtype=float)

