"""Coarse to fine: Q-learning on a fine grid inside a corridor (the ``corridor`` method).

On a fine grid (1 degree, a vertex every 2 units) segments learned on the
whole grid strand the arm: it drifts along its redundant freedom (shYaw
pinned at its limit half way round the circle), and the distance under
one-joint moves has plateaus the learner cannot descend.  This method keeps
the thesis's learner (one-step Q-learning, the 8 one-joint actions, sec. 6.2
chaining with restarts and backtracking) and changes where and for what it
learns:

1. Coarse pass: the figure's own vertices learned on the coarse grid
   (``coarse_step``, ``coarse_preset``), as the direct method does.  Its
   vertex poses fix the arm's configuration along the figure, including the
   branch change at the top of the circle.
2. Reference path: numerical IK (`kinematics.solve_ik`) of points every
   `REFERENCE_SPACING` units along the ideal figure on the board, each
   seeded with, and pulled in the null space toward, the coarse vertex
   poses interpolated by arc length.  Filled in joint space so consecutive
   poses are at most half a grid step apart.
3. Corridor: the grid states within ``corridor_width`` steps per joint of
   the reference path whose tip is within ``contact`` of the board plane
   and within ``corridor_tube`` of the figure in the plane (or, where the
   figure is out of reach, of the reference path's hands).  Every other
   state is a wall, as a joint limit is.  Its size grows with the figure's
   length, not with the grid.  Where that leaves a vertex's corridor
   disconnected from the previous one (near full extension one step moves
   the tip more than the band is wide), the corridor is widened around
   that part of the path, one step at a time (`MAX_WIDENING`).
4. Goals: a vertex's region is within max(nearest corridor state + slack,
   2 x slack) of it, at most the tolerance; the reward departs from the
   thesis's: -(distance + posture_weight x the L1 distance in degrees of the
   pose from the vertex's reference pose).  The posture term keeps the path
   in the reference configuration and removes the plateaus where two
   redundant joints must move together.

The planner's optimum is A* on the same corridor graph.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .drawing import distances_to_segments
from .errors import ArmatureRLError
from .figures import Figure
from .kinematics import joint_limits, solve_ik
from .params import LearningParams
from .world import GridWorld, Goal

REFERENCE_SPACING = 0.5  # thesis units between the reference path's IK points
MAX_WIDENING = 3  # extra grid steps the corridor may grow by where it is disconnected
# Then the tip may lift in front of the board around a vertex still disconnected: by this
# many contact distances a time, up to MAX_LIFT, over LIFT_REACH vertices either side, MAX_LIFTS times.
LIFT_STEP, MAX_LIFT, LIFT_REACH, MAX_LIFTS = 0.5, 3.0, 3, 24
# Corridor states above which a figure is refused before it is learned (about 200 bytes each).
MAX_CORRIDOR_STATES = 5_000_000


@dataclass
class Corridor:
    """A figure's corridor: the world with its walls, the start, and per vertex its goal."""

    world: GridWorld
    start_state: int
    goals: "Goals"  # a Goal per vertex after the first, made on demand
    limits: list  # per vertex, the nearest corridor state's distance (the grid limit inside the corridor)
    states: int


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
                    fractions: np.ndarray) -> np.ndarray:
    """Continuous poses with the hand on the figure at ``fractions`` of its length, the
    redundant freedom pulled toward the anchor poses interpolated by arc length."""
    posture = np.column_stack([np.interp(fractions, anchor_fractions, anchors[:, j])
                               for j in range(anchors.shape[1])])
    targets = np.column_stack([points_at(outline, fractions), np.full(len(fractions), rig.board_z)])
    poses, _ = solve_ik(rig, targets, posture, posture=posture)
    return poses


def filled(poses: np.ndarray, steps: np.ndarray) -> np.ndarray:
    """The path with poses added so consecutive ones are at most half a grid step apart per joint:
    near full extension a small move of the hand is a large move of the elbow."""
    gaps = np.ceil(np.abs(np.diff(poses, axis=0) / steps).max(axis=1) * 2).astype(int).clip(1)
    parts = [poses[k] + np.linspace(0, 1, g, endpoint=False)[:, None] * (poses[k + 1] - poses[k])
             for k, g in enumerate(gaps)]
    return np.concatenate(parts + [poses[-1:]])


def box_states(world: GridWorld, path: np.ndarray, width: int) -> np.ndarray:
    """The grid states within ``width`` steps per joint of the path's poses (the cell's corners
    and ``width - 1`` beyond), unique."""
    lo, _ = joint_limits(world.rig)
    steps = np.array([j.step for j in world.rig.joints])
    jn = path.shape[1]
    offsets = np.stack(np.meshgrid(*[np.arange(-width + 1, width + 1)] * jn, indexing="ij"), -1).reshape(-1, jn)
    base = np.floor((path - lo) / steps).astype(np.int64)
    counts = np.array(world.shape)
    states = []
    # Bounded temporaries: at most 512 path poses, and about a million coordinates (a box of
    # (2 width)^J offsets is 256 on arm4 but 16,384 on a chain of seven joints).
    rows = max(1, min(512, (1 << 20) // len(offsets)))
    for begin in range(0, len(base), rows):
        coords = (base[begin:begin + rows, None, :] + offsets[None]).reshape(-1, jn)
        coords = coords[np.all((coords >= 0) & (coords < counts), axis=1)]
        states.append(np.unique(coords @ np.array(world.strides, dtype=np.int64)))
    return np.unique(np.concatenate(states))


def admitted(world: GridWorld, states: np.ndarray, outline: np.ndarray, reference_hands: np.ndarray,
             params: LearningParams, lift: np.ndarray | float = 0.0, near_figure: dict | None = None) -> np.ndarray:
    """Which states the corridor holds: the tip within ``contact`` of the board (or, where ``lift``
    (per state) allows, up to that much further in front of it, never deeper) and within
    ``corridor_tube`` of the figure in the plane, or of the reference hands where it is out of reach.
    ``near_figure`` keeps each state's answer to the second test, which the lifts do not change."""
    hands = world.hands_of(states)
    offset = hands[:, 2] - world.rig.board_z
    ok = (offset <= params.contact) & (offset >= -(params.contact + lift))
    near_figure = {} if near_figure is None else near_figure
    unknown = np.array([k for k in np.flatnonzero(ok) if int(states[k]) not in near_figure], dtype=np.int64)
    if len(unknown):
        to_figure = distances_to_segments(hands[unknown, :2], outline[:-1], outline[1:])
        to_reference = distances_to_segments(hands[unknown], reference_hands[:-1], reference_hands[1:])
        # Where the figure is out of reach the reference path runs along the edge of the reach,
        # as close to the figure as the arm comes: there the corridor hugs it, a little narrower.
        near = (to_figure <= params.corridor_tube) | (to_reference <= 0.9 * params.corridor_tube)
        near_figure.update(zip(states[unknown].tolist(), near.tolist()))
    ok[ok] = [near_figure[int(state)] for state in states[ok]]
    return ok


def component(world: GridWorld, allowed: np.ndarray, start: int) -> np.ndarray:
    """The allowed states (sorted, unique) reachable from ``start`` by one-joint moves,
    breadth first over whole frontiers at once."""
    deltas = np.array(world.action_delta, dtype=np.int64)
    joints, directions = np.array(world.action_joint), np.array(world.action_direction)
    strides, shape = np.array(world.strides, dtype=np.int64), np.array(world.shape, dtype=np.int64)
    seen = np.zeros(len(allowed), dtype=bool)
    seen[np.searchsorted(allowed, start)] = True
    frontier = np.array([start], dtype=np.int64)
    while frontier.size:
        moved = (frontier[:, None] // strides[joints][None] % shape[joints][None]) + directions[None]
        inside = (moved >= 0) & (moved < shape[joints][None])
        candidates = (frontier[:, None] + deltas[None])[inside]
        index = np.clip(np.searchsorted(allowed, candidates), 0, len(allowed) - 1)
        fresh = np.unique(index[(allowed[index] == candidates) & ~seen[index]])
        seen[fresh] = True
        frontier = allowed[fresh]
    return allowed[seen]


def build_corridor(world: GridWorld, figure: Figure, vertices: np.ndarray, anchors: np.ndarray,
                   params: LearningParams) -> Corridor:
    """The corridor of one figure on ``world``'s grid around the coarse ``anchors`` (the poses at
    ``figure``'s own vertices), with a goal per vertex of ``vertices`` (the dense ones) after the first."""
    rig = world.rig
    steps = np.array([j.step for j in rig.joints])
    outline = figure.outline()
    length = float(np.linalg.norm(np.diff(outline, axis=0), axis=1).sum())
    anchor_fractions = arc_fractions(np.asarray(figure.points, dtype=float))
    sample_fractions = np.linspace(0.0, 1.0, max(2, int(np.ceil(length / REFERENCE_SPACING)) + 1))
    vertex_fractions = arc_fractions(vertices)
    poses = reference_poses(rig, outline, anchors, anchor_fractions,
                            np.concatenate([sample_fractions, vertex_fractions]))
    path, vertex_poses = filled(poses[:len(sample_fractions)], steps), poses[len(sample_fractions):]
    reference_hands = rig.forward_kinematics(path)
    allowed: dict = {}
    near_figure: dict = {}
    widths = np.full(len(path), params.corridor_width)
    # Extra room in front of the board, per vertex: where even a wider corridor stays
    # disconnected (near full extension a one-joint move carries the tip across the
    # contact band), the tip may lift there, a little more each time, never deeper.
    lifts = np.zeros(len(vertices))
    planar = vertices[:, :2]

    def lift_of(states: np.ndarray) -> np.ndarray:
        if not lifts.any():
            return np.zeros(len(states))
        hands = world.hands_of(states)[:, :2]
        nearest = np.argmin(((hands[:, None, :] - planar[None]) ** 2).sum(-1), axis=1)
        return lifts[nearest]

    for attempt in range(MAX_WIDENING + MAX_LIFTS + 1):
        candidates = np.unique(np.concatenate([box_states(world, path[widths == w], int(w))
                                               for w in np.unique(widths)]))
        fresh = candidates[[s not in allowed for s in candidates.tolist()]]
        if len(fresh) > MAX_CORRIDOR_STATES:
            raise ArmatureRLError(f"figure {figure.name!r}: its corridor would hold {len(fresh):,} states on this "
                                  f"grid, over the budget of {MAX_CORRIDOR_STATES:,}: use a coarser grid step "
                                  f"or a narrower corridor")
        if attempt > MAX_WIDENING:  # the lifts changed: every state is judged again
            fresh = candidates
        allowed.update(zip(fresh.tolist(), admitted(world, fresh, outline, reference_hands, params,
                                                    lift_of(fresh), near_figure).tolist()))
        inside = np.sort(np.array([s for s, ok in allowed.items() if ok], dtype=np.int64))
        if not len(inside):
            raise ArmatureRLError(f"figure {figure.name!r}: no grid pose near it has the tip within the contact "
                                  f"distance {params.contact:g} of the board")
        hands = world.hands_of(inside)
        corridor = world.restricted(inside, hands)
        nearest = [int(np.argmin(np.linalg.norm(hands - v, axis=1))) for v in vertices]
        states = [int(inside[k]) for k in nearest]
        limits = [float(np.linalg.norm(hands[k] - v)) for k, v in zip(nearest, vertices)]
        radii = [min(params.tolerance, max(limit + (params.slack or 0.0), 2 * (params.slack or 0.0)))
                 for limit in limits]
        broken = first_break(corridor, states[0], hands, inside, vertices, radii)
        if broken is None:
            break
        if attempt < MAX_WIDENING:
            # Widen the path from a little before the broken vertex on: the arm is
            # near full extension there, and stays so towards the figure's end.
            spacing = vertex_fractions[1] - vertex_fractions[0] if len(vertex_fractions) > 1 else 1.0
            near = arc_fractions(path) >= vertex_fractions[broken] - 2.0 * spacing
            widths[near] += 1
        else:
            around = slice(max(broken - LIFT_REACH, 0), broken + LIFT_REACH + 1)
            lifts[around] = np.minimum(lifts[around] + LIFT_STEP * params.contact, MAX_LIFT * params.contact)
    goals = Goals(corridor, params, list(zip(vertices[1:], radii[1:], vertex_poses[1:])))
    return Corridor(corridor, states[0], goals, limits, len(allowed))


class Goals:
    """A corridor's goals, each made when its segment is learned: a goal's tables
    grow with the states its segment visits, so only one is alive at a time."""

    def __init__(self, world: GridWorld, params: LearningParams, specs: list):
        self.world, self.params, self.specs = world, params, specs

    def __len__(self) -> int:
        return len(self.specs)

    def __getitem__(self, index: int) -> Goal:
        point, radius, pose = self.specs[index]
        return Goal(self.world, point, self.params, radius=radius, posture=(pose, self.params.posture_weight))


def first_break(corridor: GridWorld, start: int, hands: np.ndarray, inside: np.ndarray,
                vertices: np.ndarray, radii: list) -> int | None:
    """The first vertex whose goal region has no state connected to the start, or None.
    (The learner cannot leave the start's component: the rest are walls.)"""
    reachable = np.isin(inside, component(corridor, inside, start))
    for k, (v, r) in enumerate(zip(vertices, radii)):
        if not np.any(reachable & (np.linalg.norm(hands - v, axis=1) <= r)):
            return k
    return None
