"""Damped least-squares inverse kinematics along a dense line of targets, on the rig's own kinematics.

Each solve starts from the previous solution, so a walk along targets a quarter unit apart converges
in a step or two and never jumps to the other elbow.  The redundancy (a 4-joint arm for a point in
3-D, more on a user's chain) is spent pulling toward a wanted posture, in the Jacobian's null space,
so the pull does not move the tip off its target.  Pure numpy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.rig import Rig

NUDGE = 1e-3  # degrees: the numerical Jacobian's step (forward differences; its error is about 1e-5 units)
DAMPING = 0.05  # units: the least-squares damping (steps stay small where the arm is stretched out)
PULL = 0.3  # the share of the gap to the wanted posture closed per step, in the null space
ITERATIONS = 8  # solves per target at most (a target a quarter unit from the last converges in one or two)
CONVERGED = 1e-5  # units: a target this close is reached


@dataclass(frozen=True)
class Walk:
    """The solutions of a walk along targets (m, J) degrees, each one's tip (m, 3) and residual (m,) in
    units (the distance from its tip to its target)."""

    poses: np.ndarray
    tips: np.ndarray
    residuals: np.ndarray


def jacobian(rig: Rig, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(the tip (3,), d tip / d angle (3, J) in units per degree) at ``pose`` (J,) degrees."""
    nudged = rig.nudged_hands(np.asarray(pose, dtype=float)[None, :], NUDGE)[0]
    return nudged[0], (nudged[1:] - nudged[0]).T / NUDGE


def _inverse3(matrix: np.ndarray) -> np.ndarray:
    """The inverse of a symmetric positive definite 3x3 matrix by its adjugate: LAPACK's call costs
    a hundred times the arithmetic for one this small, and a walk makes thousands."""
    (a, b, c), (_, d, e), (_, _, f) = matrix.tolist()
    adjugate = [[d * f - e * e, c * e - b * f, b * e - c * d],
                [c * e - b * f, a * f - c * c, b * c - a * e],
                [b * e - c * d, b * c - a * e, a * d - b * b]]
    return np.array(adjugate) / (a * adjugate[0][0] + b * adjugate[0][1] + c * adjugate[0][2])


def _solve(jac: np.ndarray, error: np.ndarray, pull: np.ndarray, eye: np.ndarray) -> np.ndarray:
    """The damped least-squares step toward ``error`` plus ``pull`` in the Jacobian's null space."""
    inverse = jac.T @ _inverse3(jac @ jac.T + DAMPING ** 2 * np.eye(3))
    return inverse @ error + (eye - inverse @ jac) @ pull


def walk(rig: Rig, targets: np.ndarray, start: np.ndarray, posture: np.ndarray) -> Walk:
    """The poses that put the tip on each of ``targets`` (m, 3) in turn, from ``start`` (J,), each pulled
    toward its row of ``posture`` (m, J) where the tip leaves the freedom, inside the joint limits."""
    targets = np.asarray(targets, dtype=float)
    lows = np.array([j.minimum for j in rig.joints], dtype=float)
    highs = np.array([j.maximum for j in rig.joints], dtype=float)
    pose = np.clip(np.asarray(start, dtype=float), lows, highs)
    poses = np.empty((len(targets), len(pose)))
    tips = np.empty((len(targets), 3))
    eye = np.eye(len(pose))
    for index, target in enumerate(targets):
        for _step in range(ITERATIONS):
            tip, jac = jacobian(rig, pose)
            error = target - tip
            if float(error @ error) < CONVERGED ** 2:
                break
            step = _solve(jac, error, PULL * (posture[index] - pose), eye)
            # A joint at its limit that the step pushes past it is held there, and the step solved
            # again without it (clipping alone would leave the tip short of its target).
            held = ((pose <= lows) & (step < 0)) | ((pose >= highs) & (step > 0))
            if held.any():
                step = _solve(jac * ~held, error, PULL * (posture[index] - pose) * ~held, eye)
            pose = np.clip(pose + step, lows, highs)
        poses[index] = pose
        tips[index] = rig.forward_kinematics(pose[None, :])[0]
    return Walk(poses, tips, np.linalg.norm(targets - tips, axis=1))
