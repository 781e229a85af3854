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

The planner's optimum is A* on the same corridor graph.  The reference path (step 2) is
`reference.py`'s; this module builds the corridor and its goals.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np

from .chalk import distances_within
from ..common.errors import ArmatureRLError
from .figures import Figure
from .reference import Reference, arc_fractions, figure_reference
from ..core.corridor import Attempt, CorridorSearch, Region, box_states, component, connected_corridor, tip_moves
from ..core.params import LearningParams
from ..core.world import GridWorld, Goal

PINNED_TIP_MOVE = 0.5  # thesis units: a joint moving the tip less than this per step keeps width 1
MAX_WIDENING = 3  # extra grid steps the corridor may grow by where it is disconnected
# Then the tip may lift in front of the board around a vertex still disconnected: by this
# many contact distances a time, up to MAX_LIFT, over LIFT_REACH vertices either side, MAX_LIFTS times.
LIFT_STEP, MAX_LIFT, LIFT_REACH, MAX_LIFTS = 0.5, 3.0, 3, 24
# A figure starts, of the corridor's states this near its first vertex (beyond the nearest one's
# distance), at the one nearest the reference path's first pose (see `_NearestVertices`).
START_SLACK = 0.25
# Corridor states above which a figure is refused before it is learned (about 200 bytes each).
MAX_CORRIDOR_STATES = 5_000_000
# A segment learned again in its section of the corridor (`Corridor.section`) may use the states
# near the reference path from SECTION_BACK vertex spacings before its start to its end vertex,
# and may end only where the pose is near the reference path within SECTION_END spacings of it.
SECTION_BACK, SECTION_END = 1.0, 0.5
# A move between two corridor states may take the hand this much beyond the tube, at its middle,
# before one of them is cut (`cut_chords`): the text metrics' 1.5 less the tube's 1.2, less 0.1.
CHORD_ROOM = 0.2


class CorridorBudgetError(ArmatureRLError):
    """A figure's narrowest corridor is over `MAX_CORRIDOR_STATES`: it cannot be learned in one."""


@dataclass
class Corridor:
    """A figure's corridor: the world with its walls, the start, and per vertex its goal."""

    world: GridWorld
    start_state: int
    goals: "Goals"  # a Goal per vertex after the first, made on demand
    limits: list  # per vertex, the nearest corridor state's distance (the grid limit inside the corridor)
    states: int
    search: CorridorSearch  # whether it joins every vertex to the start, and if not, where and why
    sections: "Sections | None" = None  # the reference path the corridor was built around

    def including(self, state: int) -> "Corridor":
        """This corridor with ``state`` one of its states (where a landing or a re-solved reference
        left the hand just outside it), its goals' tables on the new world."""
        if state in self.world.allowed:
            return self
        inside = np.union1d(np.fromiter(self.world.allowed, dtype=np.int64), [int(state)])
        world = self.world.restricted(inside, self.world.hands_of(inside))
        return replace(self, world=world, goals=Goals(world, self.goals.params, self.goals.specs))

    def section(self, index: int, state: int) -> tuple[GridWorld, Goal]:
        """The world and goal of segment ``index`` (toward vertex ``index + 1``) learned from
        ``state`` in its section of the corridor (`Sections`), or the whole corridor's where the
        section does not join ``state`` to the goal."""
        spec = self.goals.specs[index]
        world = self.sections.world(self.world, index, state, spec.point, spec.radius) if self.sections else None
        world = self.world if world is None else world
        params = self.goals.params
        return world, Goal(world, spec.point, params, radius=spec.radius, posture=(spec.pose, params.posture_weight))


@dataclass
class Sections:
    """A corridor's reference path, cut per segment: the second way for a figure whose segments
    missed.  The corridor holds every pose near the whole path, so where a figure passes a place
    twice (the bowl of a "g", an "n"'s stem drawn down and up again) it holds the second pass's
    configuration there too; a segment that ends in it (its goal is the hand's position only)
    leaves the arm at a joint limit the rest of the first pass cannot get past.  A segment's
    section holds only the corridor states near the path around that segment, and its goal region
    only the states near the path at its end vertex, so each segment hands the next one a pose
    of the reference's configuration."""

    path: np.ndarray  # the reference path (P, J), filled
    widths: np.ndarray  # per path pose, the box's width per joint (P, J)
    path_fractions: np.ndarray  # per path pose, its hand's share of the way along the path
    vertex_fractions: np.ndarray  # per vertex, the same
    _inside: np.ndarray | None = field(default=None, repr=False)  # the corridor's states, sorted, once

    def world(self, corridor: GridWorld, index: int, state: int, point, radius: float) -> GridWorld | None:
        """Segment ``index``'s section of ``corridor`` from ``state``; None where it does not join
        ``state`` to a goal state."""
        fractions, at = self.path_fractions, self.vertex_fractions
        spacing = at[1] - at[0] if len(at) > 1 else 1.0
        around = (fractions >= at[index] - SECTION_BACK * spacing) & (fractions <= at[index + 1] + SECTION_END * spacing)
        ends = np.abs(fractions - at[index + 1]) <= SECTION_END * spacing
        if self._inside is None or len(self._inside) != len(corridor.allowed):  # once per corridor world
            self._inside = np.sort(np.fromiter(corridor.allowed, dtype=np.int64, count=len(corridor.allowed)))
        section = np.intersect1d(self._boxes(corridor, around), self._inside, assume_unique=True)
        in_goal = np.linalg.norm(corridor.hands_of(section) - np.asarray(point, dtype=float), axis=1) <= radius
        section = section[~in_goal | np.isin(section, self._boxes(corridor, ends))]
        section = np.union1d(section, [int(state)])
        hands = corridor.hands_of(section)
        world = corridor.restricted(section, hands)
        joined = np.isin(section, component(world, section, int(state)))
        in_goal = np.linalg.norm(hands - np.asarray(point, dtype=float), axis=1) <= radius
        return world if np.any(joined & in_goal) else None

    def _boxes(self, world: GridWorld, mask: np.ndarray) -> np.ndarray:
        if not mask.any():
            return np.zeros(0, dtype=np.int64)
        widths = self.widths[mask]
        keys, rows = np.unique(widths, axis=0, return_inverse=True)
        rows = np.asarray(rows).reshape(-1)
        return np.unique(np.concatenate([box_states(world, self.path[mask][rows == k], key)
                                         for k, key in enumerate(keys)]))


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
        near = distances_within(hands[unknown, :2], outline[:-1], outline[1:], params.corridor_tube) < np.inf
        # Where the figure is out of reach the reference path runs along the edge of the reach,
        # as close to the figure as the arm comes: there the corridor hugs it, a little narrower.
        far = np.flatnonzero(~near)
        near[far] = distances_within(hands[unknown[far]], reference_hands[:-1], reference_hands[1:],
                                     0.9 * params.corridor_tube) < np.inf
        near_figure.update(zip(states[unknown].tolist(), near.tolist()))
    ok[ok] = [near_figure[int(state)] for state in states[ok]]
    return ok


def cut_chords(world: GridWorld, states: np.ndarray, outline: np.ndarray, tube: float) -> np.ndarray:
    """``states`` (sorted) without those that make a move cut across the figure's turns: Blender
    moves the hand between two keys along the chord of the two poses, and between two poses each
    within ``tube`` of the figure, on the inside of a tight turn (an "e", a "W"'s corners), the
    chord passes up to 0.4 farther.  For each move between two such states whose midpoint is more
    than `CHORD_ROOM` beyond ``tube`` from the figure in the board plane, the state of the two
    farther from the figure goes, until no such move is left.  States beyond ``tube`` (held for
    a part of the figure out of reach) are left as they are."""
    steps, strides, shape = world.rig.steps, world.strides, world.shape
    while len(states):
        poses = world.poses_of(states)
        near = distances_within(world.hands_of(states)[:, :2], outline[:-1], outline[1:], tube)
        cut = np.zeros(len(states), dtype=bool)
        for joint in range(len(shape)):
            after = states + strides[joint]
            index = np.clip(np.searchsorted(states, after), 0, len(states) - 1)
            pair = (states[index] == after) & (poses[:, joint] < world.rig.joints[joint].maximum - 0.5 * steps[joint])
            pair &= (near <= tube) & (near[index] <= tube)
            if not pair.any():
                continue
            middle = poses[pair].copy()
            middle[:, joint] += 0.5 * steps[joint]
            hands = world.rig.forward_kinematics(middle)[:, :2]
            far = distances_within(hands, outline[:-1], outline[1:], tube + CHORD_ROOM) == np.inf
            first, second = np.flatnonzero(pair)[far], index[pair][far]
            cut[np.where(near[first] >= near[second], first, second)] = True
        if not cut.any():
            return states
        states = states[~cut]
    return states


def _chords_cut_first(attempt, world: GridWorld, outline: np.ndarray, tube: float):
    """``attempt`` (for `connected_corridor`) with the chords of its first corridor cut (`cut_chords`);
    where that leaves it disconnected, the next try is the same corridor uncut, and ``attempt``'s
    own next tries (its widening and lifts) follow from there, uncut."""
    held: dict = {"uncut": None, "offset": 0}

    def first_cut(number: int, last: CorridorSearch | None):
        if last is not None and held["uncut"] is not None:
            trial, held["uncut"], held["offset"] = held["uncut"], None, 1
            return Attempt(trial.states, trial.label + ", no chord cut", trial.keep)
        trial = attempt(number - held["offset"], last)
        if number == 0 and isinstance(trial, Attempt):
            cut = cut_chords(world, trial.states, outline, tube)
            if len(cut) < len(trial.states):
                held["uncut"] = trial
                return Attempt(cut, trial.label, trial.keep)
        return trial
    return first_cut


def _nearest_in_plane(hands: np.ndarray, planar: np.ndarray) -> np.ndarray:
    """Per hand, the index of the nearest of ``planar``'s points in the board plane: column by column
    (the same numbers as ((hands[:, None, :2] - planar[None]) ** 2).sum(-1) without its (N, V, 2)
    temporary)."""
    nearest = np.empty(len(hands), dtype=np.int64)
    rows = max(1, (1 << 20) // len(planar))
    for begin in range(0, len(hands), rows):
        x, y = hands[begin:begin + rows, 0], hands[begin:begin + rows, 1]
        d = np.square(x[:, None] - planar[None, :, 0])
        d += np.square(y[:, None] - planar[None, :, 1])
        nearest[begin:begin + rows] = np.argmin(d, axis=1)
    return nearest




def build_corridor(world: GridWorld, figure: Figure, vertices: np.ndarray, anchors: np.ndarray,
                   params: LearningParams, reference: Reference | None = None) -> Corridor:
    """The corridor of one figure on ``world``'s grid around the coarse ``anchors`` (the poses at
    ``figure``'s own vertices), with a goal per vertex of ``vertices`` (the dense ones) after the first;
    ``reference`` if the caller has made it already (`figure_reference`)."""
    rig = world.rig
    outline = figure.outline()
    reference = figure_reference(rig, figure, vertices, anchors) if reference is None else reference
    path, vertex_poses = reference.path, reference.vertex_poses
    vertex_fractions = arc_fractions(vertices)
    reference_hands = rig.forward_kinematics(path)
    path_fractions = arc_fractions(reference_hands)  # along the board, as the vertices' are
    allowed: dict = {}
    near_figure: dict = {}
    widths = np.full(len(path), params.corridor_width)
    # Joints whose step moves the tip less than `PINNED_TIP_MOVE` (a wrist, a forearm's twist) keep
    # only the two grid values around the reference path: each value of theirs more would multiply
    # the corridor (a 6-DOF arm's, 4^6 poses around each path pose) and barely move the chalk.
    pinned = tip_moves(rig, path) < PINNED_TIP_MOVE
    # Extra room in front of the board, per vertex: where even a wider corridor stays
    # disconnected (near full extension a one-joint move carries the tip across the
    # contact band), the tip may lift there, a little more each time, never deeper.
    lifts = np.zeros(len(vertices))
    planar = vertices[:, :2]

    def lift_of(states: np.ndarray) -> np.ndarray:
        if not lifts.any():
            return np.zeros(len(states))
        return lifts[_nearest_in_plane(world.hands_of(states), planar)]

    def attempt(number: int, last: CorridorSearch | None) -> Attempt | None:
        if number > MAX_WIDENING + MAX_LIFTS:
            return None
        if last is not None and number - 1 < MAX_WIDENING:
            # Widen the path from a little before the broken vertex on: the arm is
            # near full extension there, and stays so towards the figure's end.  "Before" is
            # measured along the path of the first two joints, not along the board (its hands'
            # `path_fractions`): measured on the board, the horizontal line stays disconnected at
            # its far end (2.3 units off); measured so, it completes.
            spacing = vertex_fractions[1] - vertex_fractions[0] if len(vertex_fractions) > 1 else 1.0
            near = arc_fractions(path) >= vertex_fractions[last.broken] - 2.0 * spacing
            widths[near] += 1
        elif last is not None:
            around = slice(max(last.broken - LIFT_REACH, 0), last.broken + LIFT_REACH + 1)
            lifts[around] = np.minimum(lifts[around] + LIFT_STEP * params.contact, MAX_LIFT * params.contact)
        candidates = np.unique(np.concatenate([box_states(world, path[widths == w], np.where(pinned, 1, int(w)))
                                               for w in np.unique(widths)]))
        fresh = candidates[[s not in allowed for s in candidates.tolist()]]
        if len(fresh) + len(allowed) > MAX_CORRIDOR_STATES:
            over = (f"its corridor would hold {len(fresh) + len(allowed):,} states on this grid, over the "
                    f"budget of {MAX_CORRIDOR_STATES:,}")
            if last is not None:  # the narrower corridor is learned in: what it draws is kept
                return over
            raise CorridorBudgetError(f"figure {figure.name!r}: {over}: use a coarser grid step or a narrower "
                                      f"corridor")
        if number > MAX_WIDENING:  # the lifts changed: every state is judged again
            fresh = candidates
        allowed.update(zip(fresh.tolist(), admitted(world, fresh, outline, reference_hands, params,
                                                    lift_of(fresh), near_figure).tolist()))
        inside = np.sort(np.array([s for s, ok in allowed.items() if ok], dtype=np.int64))
        if not len(inside):
            raise ArmatureRLError(f"figure {figure.name!r}: no grid pose near it has the tip within the contact "
                                  f"distance {params.contact:g} of the board")
        label = (f"up to {int(widths.max())} grid steps per joint ({int(pinned.sum())} joints pinned to 1), "
                 f"the tip up to {lifts.max():g} in front")
        return Attempt(inside, label)

    nearest = _NearestVertices(world, vertices, vertex_poses[0], params)
    search = connected_corridor(world, _chords_cut_first(attempt, world, outline, params.corridor_tube),
                                nearest.start, nearest.regions)
    _states, limits, radii = nearest(search.states, search.hands)
    goals = Goals(search.world, params, [GoalSpec(*spec) for spec in zip(vertices[1:], radii[1:], vertex_poses[1:])])
    boxes = np.where(pinned[None], 1, widths.astype(int)[:, None])
    sections = Sections(path, boxes, path_fractions, vertex_fractions)
    return Corridor(search.world, search.start, goals, limits, len(allowed), search, sections)


class _NearestVertices:
    """Per vertex, the corridor's nearest state, its distance (the grid limit inside the corridor)
    and the goal region's radius: max(that + slack, 2 x slack), at most the tolerance.

    The start is not simply the state nearest the first vertex: on a closed figure (a circle, an
    "o") the corridor passes the first vertex twice, at the path's start and at its end, maybe in
    another configuration; starting at the end strands the learner a loop away from the second
    vertex.  Of the states within `START_SLACK` of the nearest distance, it is the one nearest, in
    joint space, to the reference path's pose at the first vertex."""

    def __init__(self, world: GridWorld, vertices: np.ndarray, first_pose: np.ndarray, params: LearningParams):
        self.world, self.vertices, self.first_pose, self.params = world, vertices, first_pose, params
        self._last: tuple = (None, None)

    def __call__(self, inside: np.ndarray, hands: np.ndarray) -> tuple[list, list, list]:
        if self._last[0] is not inside:
            nearest = [int(np.argmin(np.linalg.norm(hands - v, axis=1))) for v in self.vertices]
            to_first = np.linalg.norm(hands - self.vertices[0], axis=1)
            close = np.flatnonzero(to_first <= to_first[nearest[0]] + START_SLACK)
            nearest[0] = int(close[np.argmin(np.abs(self.world.poses_of(inside[close]) - self.first_pose).sum(axis=1))])
            limits = [float(np.linalg.norm(hands[k] - v)) for k, v in zip(nearest, self.vertices)]
            slack = self.params.slack or 0.0
            radii = [min(self.params.tolerance, max(limit + slack, 2 * slack)) for limit in limits]
            self._last = (inside, ([int(inside[k]) for k in nearest], limits, radii))
        return self._last[1]

    def start(self, inside: np.ndarray, hands: np.ndarray) -> int:
        return self(inside, hands)[0][0]

    def regions(self, inside: np.ndarray, hands: np.ndarray) -> list[Region]:
        _states, _limits, radii = self(inside, hands)
        return [Region(tuple(v), r, name=f"vertex {k + 1} of {len(self.vertices)}")
                for k, (v, r) in enumerate(zip(self.vertices, radii))]


class GoalSpec(NamedTuple):
    """A corridor goal before it is made: the vertex, the goal region's radius, and the pose the
    reward pulls toward (the reference path's at that vertex)."""

    point: np.ndarray
    radius: float
    pose: np.ndarray


class Goals:
    """A corridor's goals, each made when its segment is learned: a goal's tables
    grow with the states its segment visits, so only one is alive at a time."""

    def __init__(self, world: GridWorld, params: LearningParams, specs: list[GoalSpec]):
        self.world, self.params, self.specs = world, params, specs

    def __len__(self) -> int:
        return len(self.specs)

    def __getitem__(self, index: int) -> Goal:
        spec = self.specs[index]
        return Goal(self.world, spec.point, self.params, radius=spec.radius,
                    posture=(spec.pose, self.params.posture_weight))
