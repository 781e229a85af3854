"""Numerical inverse kinematics and the grid limit of a point, for any revolute chain.

The grid limit of a point is the nearest any grid pose's hand comes to it.
On grids of at most `EXACT_LIMIT_STATES` states it is found exactly, by
forward kinematics over the whole grid in bounded chunks (kept only for the
last few rigs' grids of at most `KEPT_GRID_STATES` states, a few MB each, in `Rig.derived`).
On finer grids it is estimated without enumerating the grid: damped least
squares IK from the poses of a coarse atlas nearest the point (so every
branch near it, joint limits included, is tried), then the corners of the
grid cell around each solution, then a local search on the grid.  The
estimate is a grid pose's true distance, so it is an upper bound of the
grid limit; checked against exhaustive search on the 10 and 5 degree
arm4 grids (tests/engine/test_kinematics.py).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .rig import Rig
from ..common.threads import one_blas_thread

# The 5 degree arm4 grid (1,067,857 states) is searched exhaustively in about 0.3 s.
EXACT_LIMIT_STATES = 2_000_000
ATLAS_STEP = 15.0  # degrees between the atlas's poses
# At most this many atlas poses: a chain of many joints gets a coarser atlas (15 degrees on
# 7 joints would be 22 million poses, 1.5 GB per FK temporary); arm4's 15 degree atlas has 17,017.
ATLAS_MAX_POSES = 50_000
KEPT_ESTIMATES = 20_000  # grid-limit estimates kept per rig (a few hundred bytes each)
IK_STARTS = 64  # atlas poses IK starts from, per point (32 missed 1 of 88 points on the 5 degree grid by 0.08)
_CHUNK = 1 << 15
# The whole grid's hands `exact_grid_limits` searches, kept for the last few grids this small (24 bytes
# a state: the 10 degree arm4 grid's 76,000 states are 1.8 MB): each new world on the grid, and each
# goal of a point not yet seen, searched them again with the whole grid's FK (about 40 ms a time).
KEPT_GRID_STATES = 250_000


def joint_limits(rig: Rig) -> tuple[np.ndarray, np.ndarray]:
    return (rig.lows,
            np.array([j.maximum for j in rig.joints], dtype=float))


def _grid(rig: Rig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    lo, _ = joint_limits(rig)
    return lo, rig.steps, np.array(rig.shape, dtype=np.int64)


def jacobian(rig: Rig, poses: np.ndarray, h: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """Hands (N, 3) and d hand / d angle in units per degree (N, 3, J), in one FK call."""
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    hands = rig.nudged_hands(poses, h)
    return hands[:, 0, :], np.transpose((hands[:, 1:, :] - hands[:, :1, :]) / h, (0, 2, 1))


def solve_ik(rig: Rig, targets: np.ndarray, seeds: np.ndarray, posture: np.ndarray | None = None,
             posture_gain: float = 0.2, iterations: int = 60,
             damping: float = 1e-2) -> tuple[np.ndarray, np.ndarray]:
    """Poses (N, J) putting the hand on ``targets`` (N, 3), from ``seeds`` (N, J), within the joint limits.

    Damped least squares; with ``posture`` (N, J) the redundant freedom is
    pulled toward it in the Jacobian's null space, so a redundant arm's
    solution is chosen instead of left to drift.  Returns the poses and the
    hands' remaining distances to the targets.
    """
    lo, hi = joint_limits(rig)
    q = np.clip(np.array(seeds, dtype=float), lo, hi)
    targets = np.atleast_2d(np.asarray(targets, dtype=float))
    eye = np.eye(q.shape[1])
    with one_blas_thread():  # a pool's hand-off per 3x3 inverse costs more than the inverse
        for _ in range(iterations):
            hand, jac = jacobian(rig, q)
            jt = np.transpose(jac, (0, 2, 1))
            pinv = jt @ np.linalg.inv(jac @ jt + damping * np.eye(3)[None])
            dq = (pinv @ (targets - hand)[:, :, None])[:, :, 0]
            if posture is not None:
                dq += posture_gain * ((eye[None] - pinv @ jac) @ (posture - q)[:, :, None])[:, :, 0]
            # A bounded step (degrees) keeps the linearisation valid.
            norm = np.linalg.norm(dq, axis=1, keepdims=True)
            q = np.clip(q + dq * np.minimum(1.0, 10.0 / np.maximum(norm, 1e-12)), lo, hi)
        if posture is not None:
            # The damped pseudo-inverse leaks some of the posture pull into the
            # task; a few undamped iterations remove what it left behind.
            q, _ = solve_ik(rig, targets, q, iterations=15, damping=1e-4)
    return q, np.linalg.norm(rig.forward_kinematics(q) - targets, axis=1)


def cell_corners(rig: Rig, poses: np.ndarray) -> np.ndarray:
    """Grid coordinates of the 2^J corners of the grid cell holding each pose, (N, 2^J, J)."""
    lo, steps, counts = _grid(rig)
    base = np.floor((np.atleast_2d(poses) - lo) / steps).astype(np.int64)
    bits = (np.arange(2 ** base.shape[1])[:, None] >> np.arange(base.shape[1])[None]) & 1
    return np.clip(base[:, None, :] + bits[None], 0, counts - 1)


def local_grid_search(rig: Rig, targets: np.ndarray, coords: np.ndarray,
                      rounds: int = 20) -> tuple[np.ndarray, np.ndarray]:
    """Move each grid pose (N, J coordinates) to the best of the 3^J box around it
    until none is closer to its target; returns coordinates and distances.

    A pose that did not move in a round stays where it is in every later one (its box, its target
    and the choice are the same), so each round searches only the boxes of the poses that moved:
    the same coordinates as searching them all, for a fraction of the forward kinematics (3^7 hands
    a box on a chain of seven joints)."""
    lo, steps, counts = _grid(rig)
    jn = coords.shape[1]
    offsets = np.stack(np.meshgrid(*[np.arange(-1, 2)] * jn, indexing="ij"), -1).reshape(-1, jn)
    coords = coords.copy()
    moving = np.arange(len(coords))
    for _ in range(rounds):
        if not len(moving):
            break
        candidates = np.clip(coords[moving, None, :] + offsets[None], 0, counts - 1)
        hands = rig.forward_kinematics((lo + steps * candidates).reshape(-1, jn)).reshape(len(moving), -1, 3)
        best = np.argmin(np.linalg.norm(hands - targets[moving, None, :], axis=2), axis=1)
        moved = candidates[np.arange(len(moving)), best]
        changed = (moved != coords[moving]).any(axis=1)
        coords[moving] = moved
        moving = moving[changed]
    return coords, np.linalg.norm(rig.forward_kinematics(lo + steps * coords) - targets, axis=1)


def _atlas_axes(rig: Rig, step: float) -> list[np.ndarray]:
    return [np.unique(np.append(np.arange(j.minimum, j.maximum, step), j.maximum)) for j in rig.joints]


def atlas_step(rig: Rig) -> float:
    """`ATLAS_STEP`, or the smallest multiple of 5 degrees above it that keeps the atlas within
    `ATLAS_MAX_POSES` poses (a step past every joint's range leaves each joint its two limits)."""
    step, widest = ATLAS_STEP, max(j.maximum - j.minimum for j in rig.joints)
    while step < widest and np.prod([len(a) for a in _atlas_axes(rig, step)], dtype=float) > ATLAS_MAX_POSES:
        step += 5.0
    return step


def atlas(rig: Rig, step: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Poses on a coarse grid of ``step`` degrees (the limits included; by default `atlas_step`)
    and their hands: a map of the workspace whose size does not depend on the rig's own grid.
    Made once per rig and step (`Rig.derived`); the arrays are read-only."""
    step = float(atlas_step(rig) if step is None else step)
    found = rig.derived.get(("atlas", step))
    if found is None:
        axes = _atlas_axes(rig, step)
        poses = np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)
        hands = rig.forward_kinematics(poses)
        poses.flags.writeable = hands.flags.writeable = False
        found = rig.derived[("atlas", step)] = (poses, hands)
    return found


def _distances_to(hands: tuple, block: np.ndarray) -> np.ndarray:
    """Distances (B, P) of a block of targets (B, 3) to hands given as three contiguous columns:
    the numbers of ``np.linalg.norm(hands[None] - block[:, None], axis=2)`` bit for bit (a sum of
    three squares in the same order) without its (B, P, 3) temporaries, several times faster."""
    x, y, z = hands
    d = np.square(x[None] - block[:, 0:1])
    d += np.square(y[None] - block[:, 1:2])
    d += np.square(z[None] - block[:, 2:3])
    return np.sqrt(d, out=d)


def _columns(hands: np.ndarray) -> tuple:
    return tuple(np.ascontiguousarray(hands[:, k]) for k in range(3))


def _rows_per_block(atlas_poses: int) -> int:
    """Targets per block against the atlas: temporaries of at most 256 x 17,017 hands (arm4's)."""
    return max(1, min(256, (256 * 17_017) // max(atlas_poses, 1)))


_IK_ROWS = 256  # targets per IK batch in `reach_distances` (as many as a block against the atlas)
SLAB = 12.0  # units above and below the targets' heights within which the atlas hands are searched first


def _nearest_first(d: np.ndarray, count: int) -> np.ndarray:
    """Per row of distances, the columns of the ``count`` smallest, smallest first (ties by column)."""
    picked = np.sort(np.argpartition(d, count - 1, axis=1)[:, :count], axis=1)
    order = np.argsort(np.take_along_axis(d, picked, axis=1), axis=1, kind="stable")
    return np.take_along_axis(picked, order, axis=1)


def nearest_atlas_poses(rig: Rig, targets: np.ndarray, count: int) -> np.ndarray:
    """The ``count`` atlas poses (`atlas`) whose hands are nearest each target: (N, count, J), nearest
    first.  Searched first among the hands within `SLAB` of the targets' heights (a text's
    or a figure's points lie in the board's plane; arm4's atlas has a tenth of its hands there); a
    target whose ``count``-th nearest there is farther than `SLAB` is searched over the whole atlas.
    The same poses either way: a hand outside the slab is farther than `SLAB` from every target."""
    targets = np.atleast_2d(np.asarray(targets, dtype=float))
    poses, hands = atlas(rig)
    count = min(count, len(poses))
    seeds = np.empty((len(targets), count, poses.shape[1]))
    if not len(targets):
        return seeds
    low, high = targets[:, 2].min() - SLAB, targets[:, 2].max() + SLAB
    inside = np.flatnonzero((hands[:, 2] >= low) & (hands[:, 2] <= high))
    unsure = np.arange(len(targets))
    if len(inside) >= count:
        near_columns = _columns(hands[inside])
        rows = _rows_per_block(len(inside))
        sure = np.zeros(len(targets), dtype=bool)
        for begin in range(0, len(targets), rows):  # bounded temporaries
            d = _distances_to(near_columns, targets[begin:begin + rows])
            picked = _nearest_first(d, count)
            seeds[begin:begin + rows] = poses[inside[picked]]
            sure[begin:begin + rows] = np.take_along_axis(d, picked[:, -1:], axis=1)[:, 0] <= SLAB
        unsure = np.flatnonzero(~sure)
    if len(unsure):
        columns = _columns(hands)
        rows = _rows_per_block(len(poses))
        for begin in range(0, len(unsure), rows):
            chosen = unsure[begin:begin + rows]
            d = _distances_to(columns, targets[chosen])
            seeds[chosen] = poses[_nearest_first(d, count)]
    return seeds


def estimate_grid_limits(rig: Rig, targets: Sequence[Sequence[float]], starts: int = IK_STARTS,
                         keep: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """Estimated nearest grid pose of each target without enumerating the grid:
    (grid coordinates (N, J), distances (N,)); an upper bound of the grid limit.

    Kept by point (up to `KEPT_ESTIMATES` a rig) in `Rig.derived`, which every Rig of the same numbers
    shares: each target's estimate is its own rows' arithmetic (the atlas search, the IK and the local
    search work row by row), so a kept one is the one the batch would give."""
    targets = np.atleast_2d(np.asarray(targets, dtype=float))
    kept = rig.derived.setdefault(("grid limit estimates", starts, keep), {})
    points = [tuple(point) for point in targets.tolist()]
    missing = list(dict.fromkeys(point for point in points if point not in kept))
    fresh: dict = {}
    if missing:
        coords, distances = _estimated_grid_limits(rig, np.array(missing, dtype=float), starts, keep)
        fresh = dict(zip(missing, zip(coords.tolist(), distances.tolist())))
    rows = [fresh[point] if point in fresh else kept[point] for point in points]
    if len(kept) + len(fresh) > KEPT_ESTIMATES:
        kept.clear()
    kept.update(fresh)
    return (np.array([coords for coords, _ in rows], dtype=np.int64).reshape(len(points), len(rig.joints)),
            np.array([distance for _, distance in rows], dtype=float))


def _estimated_grid_limits(rig: Rig, targets: np.ndarray, starts: int, keep: int) -> tuple[np.ndarray, np.ndarray]:
    """`estimate_grid_limits` of targets (N, 3), worked out."""
    lo, steps, _ = _grid(rig)
    n, jn = len(targets), len(lo)
    seeds = nearest_atlas_poses(rig, targets, starts)
    starts = seeds.shape[1]
    q, _ = solve_ik(rig, np.repeat(targets, starts, axis=0), seeds.reshape(-1, jn), iterations=40)
    corners = cell_corners(rig, q).reshape(n, -1, jn)
    corner_hands = rig.forward_kinematics((lo + steps * corners).reshape(-1, jn)).reshape(n, -1, 3)
    best = np.argsort(np.linalg.norm(corner_hands - targets[:, None, :], axis=2), axis=1)[:, :keep]
    chosen = np.take_along_axis(corners, best[:, :, None], axis=1).reshape(-1, jn)
    coords, distances = local_grid_search(rig, np.repeat(targets, keep, axis=0), chosen)
    distances = distances.reshape(n, keep)
    pick = np.argmin(distances, axis=1)
    return coords.reshape(n, keep, jn)[np.arange(n), pick], distances[np.arange(n), pick]


def _grid_hand_chunks(rig: Rig):
    """The hands of every grid state in chunks of `_CHUNK` states, in state order: (first state,
    x, y, z) each chunk. Kept in `Rig.derived` (every Rig of the same numbers shares it) for DH grids of
    at most `KEPT_GRID_STATES` states (the same arrays, read-only: a world made again on the same grid
    finds its vertices' limits without the whole grid's FK again), computed chunk by chunk and not
    kept otherwise."""
    keep = rig.chain is None and rig.state_count <= KEPT_GRID_STATES
    if keep and "grid hands" in rig.derived:
        return rig.derived["grid hands"]
    lo, steps, counts = _grid(rig)

    def chunks():
        for begin in range(0, rig.state_count, _CHUNK):
            chunk = np.arange(begin, min(begin + _CHUNK, rig.state_count), dtype=np.int64)
            poses = lo + steps * np.stack(np.unravel_index(chunk, tuple(counts)), axis=1)
            yield (begin, *(np.ascontiguousarray(c) for c in rig.forward_kinematics(poses).T))
    if not keep:
        return chunks()
    kept = []
    for begin, *columns in chunks():
        for column in columns:
            column.flags.writeable = False
        kept.append((begin, *columns))
    rig.derived["grid hands"] = kept
    return kept


def kept_grid_hands(rig: Rig) -> list | None:
    """The hands of every state of a grid whose hands are kept (a DH grid of at most
    `KEPT_GRID_STATES` states), in chunks of (first state, x, y, z) in state order, made and kept if
    not yet; None for any other grid (its hands are never all in memory at once)."""
    if rig.state_count > KEPT_GRID_STATES or rig.chain is not None:
        return None
    return _grid_hand_chunks(rig)


def exact_grid_limits(rig: Rig, targets: Sequence[Sequence[float]]) -> tuple[np.ndarray, np.ndarray]:
    """The nearest grid state of each target (the first in state order on ties) and its
    distance, by forward kinematics over the whole grid in chunks: (states (N,), distances (N,))."""
    targets = np.atleast_2d(np.asarray(targets, dtype=float))
    best = np.full(len(targets), np.inf)
    states = np.zeros(len(targets), dtype=np.int64)
    for begin, x, y, z in _grid_hand_chunks(rig):
        for k, (gx, gy, gz) in enumerate(targets.tolist()):
            # The learner's order of operations, so the distances agree bit for bit.
            d = np.square(x - gx)
            d += np.square(y - gy)
            d += np.square(z - gz)
            i = int(np.argmin(d))
            value = float(np.sqrt(d[i]))
            if value < best[k]:
                best[k], states[k] = value, begin + i
    return states, best


def reach_distances(rig: Rig, targets: Sequence[Sequence[float]], starts: int = 4,
                    enough: float | None = None) -> np.ndarray:
    """How far each target (N, 3) is from the nearest hand position of any pose within the joint
    limits (0 where the hand can be put on it), by IK from the ``starts`` nearest atlas poses.
    An estimate for checking a layout before learning: the grid's own limits (`estimate_grid_limits`)
    cost a local search per point, and on a fine grid they differ from these by under a step's move.

    With ``enough``, a target whose IK from the nearest atlas pose alone ends within ``enough`` keeps
    that distance (at most ``enough``, an upper bound of the exact one) without the other starts: a
    caller that asks only which targets are within ``enough`` gets the same answer for a quarter of
    the IK; every other target's distance is the one without ``enough``."""
    targets = np.atleast_2d(np.asarray(targets, dtype=float))
    seeds = nearest_atlas_poses(rig, targets, starts)
    best = np.full(len(targets), np.inf)
    rest = np.arange(len(targets))
    if enough is not None and seeds.shape[1] > 1:
        # The nearest start for every target first; the others only where it did not reach (each
        # start's IK is its own row's, so the minimum is the one of all the starts at once).
        _, best = solve_ik(rig, targets, seeds[:, 0], iterations=25)
        rest, seeds = np.flatnonzero(best > enough), seeds[:, 1:]
    starts, jn = seeds.shape[1], seeds.shape[2]
    for begin in range(0, len(rest), _IK_ROWS):  # bounded temporaries
        chosen = rest[begin:begin + _IK_ROWS]
        _, left = solve_ik(rig, np.repeat(targets[chosen], starts, axis=0), seeds[chosen].reshape(-1, jn),
                           iterations=25)
        best[chosen] = np.minimum(best[chosen], left.reshape(len(chosen), starts).min(axis=1))
    return best
