"""The reference path of the ``corridor`` method (`fine`): numerical IK of points along the ideal
figure, seeded with and pulled toward the coarse pass's vertex poses (`figure_reference`), solved
again by continuation where it strays from the figure, and the other starts a coarse pass may be
tried from when the reference follows a configuration that cannot draw the figure
(`start_candidates`, `tracking_starts`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .figures import Figure
from ..core.corridor import filled
from ..core.kinematics import atlas, cell_corners, jacobian, reach_distances, solve_ik
from ..core.world import GridWorld

REFERENCE_SPACING = 0.5  # thesis units between the reference path's IK points
# A reference path whose hand is farther than this from the figure is solved again by continuation,
# each pose from the one before, taking at most MAX_TRACK_JUMP grid steps per joint from it.
RESOLVE_RESIDUAL, MAX_TRACK_JUMP, TRACK_ITERATIONS = 0.25, 3.0, 12
# A reference path farther than this beyond the arm's reach from its figure follows a configuration
# that cannot draw it (a joint at its limit): the coarse pass is tried again from another start,
# up to MAX_RESEEDS times, each start at least CANDIDATE_APART degrees from the others on a joint.
RESEED_EXCESS, MAX_RESEEDS, CANDIDATE_APART = 1.0, 3, 30.0
# `tracking_starts`: IK solutions of a figure's first vertex from this many of the atlas's poses
# nearest it, at most TRACK_CANDIDATES of them tracked along the figure, at a point every TRACK_SPACING units.
TRACK_SEEDS, TRACK_CANDIDATES, TRACK_SPACING = 256, 24, 2.0


def arc_fractions(points: np.ndarray) -> np.ndarray:
    """Cumulative chord length of points (n, 2+) as fractions of the whole, from 0 to 1."""
    steps = np.linalg.norm(np.diff(np.asarray(points, dtype=float)[:, :2], axis=0), axis=1)
    total = np.concatenate([[0.0], np.cumsum(steps)])
    return total / total[-1] if total[-1] > 0 else np.linspace(0.0, 1.0, len(total))


def points_at(outline: np.ndarray, fractions: np.ndarray) -> np.ndarray:
    """Points (n, 2) at the given fractions of a polyline's length."""
    along = arc_fractions(outline)
    return np.column_stack([np.interp(fractions, along, outline[:, k]) for k in range(2)])


def reference_poses(rig, outline: np.ndarray, anchors: np.ndarray, anchor_fractions: np.ndarray,
                    fractions: np.ndarray) -> tuple[np.ndarray, float]:
    """Continuous poses with the hand on the figure at ``fractions`` of its length, the
    redundant freedom pulled toward the anchor poses interpolated by arc length; and how much
    farther the hand is from the figure than the arm's reach allows (the most over the points).

    Where that leaves the hand off the figure by more than the reach does (the pull holds the arm
    against a joint limit the figure needs it to leave: a metarig arm's full circle, 3.3 units off),
    the path is solved again by continuation (`tracked_poses`) and kept if it comes nearer."""
    posture = np.column_stack([np.interp(fractions, anchor_fractions, anchors[:, j])
                               for j in range(anchors.shape[1])])
    targets = np.column_stack([points_at(outline, fractions), np.full(len(fractions), rig.board_z)])
    poses, left = solve_ik(rig, targets, posture, posture=posture)
    excess = _excess(rig, targets, left)
    if excess > RESOLVE_RESIDUAL:
        tracked, tracked_left = tracked_poses(rig, targets, posture, fractions, poses[np.argmin(fractions)])
        if tracked_left.max() < left.max() - RESOLVE_RESIDUAL:
            poses, excess = tracked, _excess(rig, targets, tracked_left)
    return poses, excess


def _excess(rig, targets: np.ndarray, left: np.ndarray) -> float:
    """How much farther than the arm's reach the hands (``left`` from their targets) are, at most;
    0 where every hand is within `RESOLVE_RESIDUAL` (the horizontal line's ends lie beyond arm4's
    reach: no path comes nearer there)."""
    far = left > RESOLVE_RESIDUAL
    return max(float((left[far] - reach_distances(rig, targets[far])).max()), 0.0) if far.any() else 0.0


def tracked_poses(rig, targets: np.ndarray, posture: np.ndarray, fractions: np.ndarray,
                  first: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Poses for ``targets`` solved in the order of ``fractions``, each from the one before (from
    ``first``): with the pull toward ``posture`` where it keeps the hand on its target and the pose
    within `MAX_TRACK_JUMP` grid steps of the one before, without it elsewhere; and their hands'
    distances to the targets."""
    poses, left = np.empty_like(posture), np.empty(len(targets))
    jump = MAX_TRACK_JUMP * rig.steps.max()
    here = np.asarray(first, dtype=float)
    for k in np.argsort(fractions, kind="stable"):
        pose, missed = solve_ik(rig, targets[k][None], here[None], posture=posture[k][None],
                                iterations=TRACK_ITERATIONS)
        if missed[0] > RESOLVE_RESIDUAL or np.abs(pose[0] - here).max() > jump:
            pose, missed = solve_ik(rig, targets[k][None], here[None], iterations=TRACK_ITERATIONS)
        poses[k], left[k] = pose[0], missed[0]
        here = pose[0]
    return poses, left


@dataclass(frozen=True)
class Reference:
    """A figure's reference path around coarse anchors: the filled joint-space path, the poses at the
    dense vertices, and how much farther the hand is from the figure than the arm's reach allows
    (``excess``: near 0 when the anchors' configuration can follow the figure)."""

    path: np.ndarray
    vertex_poses: np.ndarray
    excess: float


def figure_reference(rig, figure: Figure, vertices: np.ndarray, anchors: np.ndarray) -> Reference:
    """The reference path of ``figure`` (see the module) pulled toward ``anchors``, the coarse poses
    at its own vertices, with the poses at ``vertices``."""
    outline = figure.outline()
    length = float(np.linalg.norm(np.diff(outline, axis=0), axis=1).sum())
    anchor_fractions = arc_fractions(np.asarray(figure.points, dtype=float))
    sample_fractions = np.linspace(0.0, 1.0, max(2, int(np.ceil(length / REFERENCE_SPACING)) + 1))
    fractions = np.concatenate([sample_fractions, arc_fractions(vertices)])
    poses, excess = reference_poses(rig, outline, anchors, anchor_fractions, fractions)
    samples = len(sample_fractions)
    return Reference(filled(poses[:samples], rig.steps), poses[samples:], excess)


def start_candidates(world: GridWorld, point, tolerance: float, count: int = 8) -> list[int]:
    """Grid states of ``world`` with the hand within ``tolerance`` of ``point`` in different arm
    configurations: IK from the nearest poses of an atlas of the workspace, rounded to the grid,
    nearest first, each at least `CANDIDATE_APART` degrees (on some joint) from those before."""
    rig = world.rig
    poses, hands = atlas(rig)
    seeds = poses[np.argsort(np.linalg.norm(hands - np.asarray(point), axis=1))[:4 * count]]
    solved, _left = solve_ik(rig, np.repeat(np.asarray(point, dtype=float)[None], len(seeds), axis=0), seeds)
    snapped = rig.snap(solved)
    misses = np.linalg.norm(rig.forward_kinematics(snapped) - np.asarray(point), axis=1)
    kept: list = []
    for k in np.argsort(misses, kind="stable"):
        if misses[k] > tolerance or len(kept) == count:
            break
        if all(np.abs(snapped[k] - snapped[j]).max() >= CANDIDATE_APART for j in kept):
            kept.append(k)
    return [rig.state_of_pose(snapped[k]) for k in kept]


def tracking_starts(world: GridWorld, figure: Figure, tolerance: float, board_z: float) -> list[int]:
    """Grid states with the hand within ``tolerance`` of ``figure``'s first vertex from which IK by
    continuation (each pose from the one before, pulled toward the start: `tracked_poses`) follows the
    whole figure to within `RESEED_EXCESS` of the arm's reach, nearest the vertex first, each at least
    `CANDIDATE_APART` degrees (on some joint) from those before.

    Unlike `start_candidates` (IK from the atlas poses nearest the vertex, which on a 7-DOF arm differ
    in the wrist only), the candidates are kept apart before they are judged, so the shoulder's other
    configurations are among them: arm7's backslash line starts with the shoulder abducted over the
    head there, and two segments on it is at its limits with the line's middle still to draw."""
    rig = world.rig
    outline = figure.outline()
    length = float(np.linalg.norm(np.diff(outline, axis=0), axis=1).sum())
    fractions = np.linspace(0.0, 1.0, max(2, int(np.ceil(length / TRACK_SPACING)) + 1))
    targets = np.column_stack([points_at(outline, fractions), np.full(len(fractions), board_z)])
    first = targets[0]
    poses, hands = atlas(rig)
    seeds = poses[np.argsort(np.linalg.norm(hands - first, axis=1), kind="stable")[:TRACK_SEEDS]]
    solved, left = solve_ik(rig, np.repeat(first[None], len(seeds), axis=0), seeds)
    solved = solved[left <= tolerance]
    if not len(solved):
        return []
    # Apart first, and apart where it moves the tip: the nearest atlas poses crowd one configuration,
    # and 30 degrees of a wrist (a lever of 10 units on arm7) is not another one.  A joint's degrees
    # are weighed by how far a degree of it moves the tip; apart is 30 degrees of half the largest.
    levers = np.linalg.norm(jacobian(rig, solved)[1], axis=1).max(axis=0)
    weighed = solved * levers
    apart = CANDIDATE_APART * 0.5 * levers.max()
    kept: list = []
    for k in range(len(solved)):
        if len(kept) == TRACK_CANDIDATES:
            break
        if all(np.abs(weighed[k] - weighed[j]).max() >= apart for j in kept):
            kept.append(k)
    if not kept:
        return []
    # Each on the grid: the corner of its grid cell whose hand is nearest the vertex.
    corners = cell_corners(rig, solved[kept])
    corner_poses = rig.lows + rig.steps * corners
    jn = corners.shape[2]
    misses = np.linalg.norm(rig.forward_kinematics(corner_poses.reshape(-1, jn)).reshape(len(kept), -1, 3)
                            - first, axis=2)
    pick = np.argmin(misses, axis=1)
    starts, misses = corner_poses[np.arange(len(kept)), pick], misses[np.arange(len(kept)), pick]
    excess = _tracked_excess(rig, targets, starts)
    order = [k for k in np.argsort(misses, kind="stable") if misses[k] <= tolerance and excess[k] <= RESEED_EXCESS]
    chosen: list = []
    for k in order:
        if all(np.abs(starts[k] - starts[j]).max() >= CANDIDATE_APART for j in chosen):
            chosen.append(k)
    return [rig.state_of_pose(starts[k]) for k in chosen]


def _tracked_excess(rig, targets: np.ndarray, firsts: np.ndarray) -> np.ndarray:
    """`tracked_poses` for several starts at once (C, J), each pulled toward itself: per start, how
    much farther than the arm's reach its track leaves the hand from ``targets`` (`_excess`)."""
    jump = MAX_TRACK_JUMP * rig.steps.max()
    here = np.array(firsts, dtype=float)
    left = np.empty((len(here), len(targets)))
    for k, target in enumerate(targets):
        goal = np.repeat(target[None], len(here), axis=0)
        pose, missed = solve_ik(rig, goal, here, posture=firsts, iterations=TRACK_ITERATIONS)
        bad = (missed > RESOLVE_RESIDUAL) | (np.abs(pose - here).max(axis=1) > jump)
        if bad.any():
            pose[bad], missed[bad] = solve_ik(rig, goal[bad], here[bad], iterations=TRACK_ITERATIONS)
        left[:, k] = missed
        here = pose
    beyond = reach_distances(rig, targets)
    far = left > RESOLVE_RESIDUAL
    return np.where(far, left - beyond[None], 0.0).max(axis=1).clip(0.0)
