"""The exact optimum: A* for the fewest actions on the graph the learner walks.

It gives each segment's ``optimal_steps`` (what the learned strings are
measured against) and is the ``planner`` solver, which learns nothing.
The heuristic h(s) = ceil((d(s) - radius) / M), M an upper bound of how far
one action moves the hand (`GridWorld.max_hand_move`), is admissible (each
action brings the hand at most M closer to the goal region) and consistent,
so the first goal state taken from the queue is optimal: the same length as
breadth-first search finds (tests/engine/test_planner.py checks that).  The
states expanded are bounded by a budget: where it runs out there is no
optimum, and the result says why.
"""

from __future__ import annotations

import heapq
import math
from bisect import bisect_left
from dataclasses import dataclass

import numpy as np

from . import kinematics
from .actions import encode_actions
from .world import GridWorld, Goal
from .state_tables import point_distances

# States expanded before the search gives up (about 2 s in Python; a 10
# degree arm4 grid has 76,000 states, so there it always finishes).
SEARCH_BUDGET = 200_000


@dataclass
class Search:
    """What A* found: the actions and states (start first), or why there are none."""

    actions: str | None
    states: list | None
    expanded: int
    reason: str | None = None  # None when found; else "unreachable" or "budget"
    length: int | None = None  # the fewest actions where only their number was asked for (no path)

    @property
    def steps(self) -> int | None:
        return self.length if self.actions is None else len(self.actions)


def shortest_path(world: GridWorld, start_state: int, goal: Goal, budget: int = SEARCH_BUDGET,
                  length_only: bool = False) -> Search:
    """The fewest actions from ``start_state`` into the goal's region, by A*; searched once per
    world, start, goal point and radius (a segment learned again after a backtrack, from the same
    start, asks again: on a chain of seven joints one search may take seconds).

    ``length_only``: only their number is wanted (what a learned segment is measured against). On a
    corridor that is a breadth-first search over the whole corridor in arrays (`_corridor_length`, no
    budget: the corridor is in memory already), not A* in Python, whose weak bound on narrow blocks
    (a wrist's step barely moves the tip) had it expand tens of thousands of states per segment (a
    third of a 6-DOF arm's "HI"), and which was a tenth of arm4's HELLO WORLD on its wide ones; a wide
    corridor larger than ``budget`` keeps A*, so its "budget" answers stay."""
    start_state = int(start_state)
    # On wide blocks A* expands each state at most once (its bound is consistent), so on a corridor of
    # at most ``budget`` states it never runs out: the count is A*'s length and reason there.
    counted = world.corridor is not None and (not world.index.wide or len(world.corridor[0]) <= budget)
    if length_only and counted:
        key = (start_state, goal.point, goal.radius, goal.grid_limit is None, "length")
        found = world.optima.get(key)
        if found is None:
            found = world.optima[key] = _corridor_length(world, start_state, goal)
        return found
    kept = kinematics.kept_grid_hands(world.rig) if length_only and world.allowed is None else None
    if kept is not None:  # a whole grid whose every hand `kinematics` keeps (the thesis's arms at 10 degrees)
        key = (start_state, goal.point, goal.radius, goal.grid_limit is None, "length")
        found = world.optima.get(key)
        if found is None:
            found = world.optima[key] = _grid_length(world, start_state, goal, kept)
        return found
    key = (start_state, goal.point, goal.radius, goal.grid_limit is None, budget)
    found = world.optima.get(key)
    if found is None:
        found = world.optima[key] = _search(world, start_state, goal, budget)
    return found


def _grid_length(world: GridWorld, start_state: int, goal: Goal, kept: list) -> Search:
    """The fewest actions from ``start_state`` into the goal's region on a whole grid (the length A*
    finds), each action's move the state's index plus its stride where the joint stays within its
    range.  The goal's distances come from the grid's kept hands, the learner's numbers bit for bit,
    so the region is the learner's.  A* in Python spent about 6 s of each Blender test tier measuring
    learned segments."""
    if _no_grid_pose_in_region(world, goal):
        return Search(None, None, 0, "unreachable")
    inside = np.empty(world.state_count, dtype=bool)
    for begin, x, y, z in kept:
        inside[begin:begin + len(x)] = point_distances(x, y, z, goal.point) <= goal.radius
    moves = [(stride, count, direction, direction * stride) for stride, count in zip(world.strides, world.shape)
             for direction in (1, -1)]

    def neighbours(frontier: np.ndarray) -> np.ndarray:
        reached = []
        for stride, count, direction, delta in moves:
            moved = frontier // stride % count + direction
            reached.append(frontier[(moved >= 0) & (moved < count)] + delta)
        return np.concatenate(reached)
    return _breadth_first_length(start_state, world.state_count, inside, neighbours)


def _breadth_first_length(start: int, count: int, inside: np.ndarray, neighbours) -> Search:
    """The fewest moves from ``start`` to any of ``count`` places where ``inside`` holds (breadth first
    is exact on unit steps, the length A* finds), a whole frontier at a time: ``neighbours(frontier)``
    gives the places one move from a frontier's (repeats allowed)."""
    seen = np.zeros(count, dtype=bool)
    seen[start] = True
    frontier, depth, expanded = np.array([start], dtype=np.int64), 0, 0
    while len(frontier):
        if inside[frontier].any():
            return Search(None, None, expanded, length=depth)
        expanded += len(frontier)
        reached = np.unique(neighbours(frontier))
        frontier = reached[~seen[reached]]
        seen[frontier] = True
        depth += 1
    return Search(None, None, expanded, "unreachable")


def _no_grid_pose_in_region(world: GridWorld, goal: Goal) -> bool:
    """Whether the goal's exact grid limit (a grid small enough to search whole) is outside its region."""
    return goal.grid_limit is not None and goal.grid_limit > goal.radius and not world.limits_estimated


def _corridor_distances(world: GridWorld, goal: Goal) -> np.ndarray:
    """The goal's distances of a corridor's states, in `state_tables.GoalTables`'s column arithmetic (bit for bit)."""
    hands = world.corridor[1]
    return point_distances(hands[:, 0], hands[:, 1], hands[:, 2], goal.point)


def _corridor_length(world: GridWorld, start_state: int, goal: Goal) -> Search:
    """The fewest actions from ``start_state`` into the goal's region on a corridor (the length A*
    finds), breadth first a whole frontier at a time over `GridWorld.corridor_moves`' table."""
    if _no_grid_pose_in_region(world, goal):
        return Search(None, None, 0, "unreachable")
    states, table = world.corridor_moves()
    moves = np.frombuffer(table, dtype=np.intc).reshape(len(states), world.action_count)
    start = bisect_left(states, start_state)
    if start == len(states) or states[start] != start_state:
        raise KeyError(start_state)  # as the goal's tables do for a state the corridor does not hold
    inside = _corridor_distances(world, goal) <= goal.radius
    return _breadth_first_length(start, len(states), inside, lambda frontier: moves[frontier].ravel())


def _search(world: GridWorld, start_state: int, goal: Goal, budget: int) -> Search:
    move = world.max_hand_move()
    radius = goal.radius
    if _no_grid_pose_in_region(world, goal):
        return Search(None, None, 0, "unreachable")
    action_count = world.action_count
    if world.corridor is not None and not world.index.wide:
        return _search_corridor(world, start_state, goal, budget, move)
    # On wide blocks the moves go through the learner's compact ids (`state_tables.StateIndex`, which the
    # learner then reuses) and the distances are the goal's by id; on narrow ones (a chain of seven
    # joints), where an id per state would keep one for each of a search's hundreds of thousands of
    # states when the learner enters a few, through `GridWorld.neighbours` and the goal's tables.
    wide = world.index.wide
    if wide:
        index, tables = world.index, goal.distance
        next_ids, state_of, distances = index.next_ids, index.states, tables.id_distances
        start_id = index.id_of(start_state)
        tables.grow(index.count)
    else:
        by_state, start_id = goal.distance, None

    def distance(state: int, ident) -> float:
        if not wide:
            return by_state[state]
        d = distances[ident]
        if d is None:
            tables.fill_id(index, ident)
            d = distances[ident]
        return d

    def h(state: int, ident) -> int:
        return max(0, math.ceil((distance(state, ident) - radius) / move))

    parent = {start_state: (start_state, -1)}
    cost = {start_state: 0}
    # A state's id rides in the queue after it: (f, g, state) never ties for two entries (a state
    # is pushed again only with a smaller g), so the order is by state on ties, as before the ids.
    queue = [(h(start_state, start_id), 0, start_state, start_id)]
    expanded = 0
    while queue:
        _, g, state, ident = heapq.heappop(queue)
        if g > cost[state]:
            continue
        if distance(state, ident) <= radius:
            actions, states = _walked_back(parent, start_state, state)
            return Search(actions, states, expanded)
        if expanded >= budget:
            return Search(None, None, expanded, "budget")
        expanded += 1
        step = g + 1
        if wide:
            base = ident * action_count
            for action in range(action_count):
                there = next_ids[base + action]
                if there < 0:
                    there = index.resolve(ident, action)
                    tables.grow(index.count)
                nxt = state_of[there]
                if step < cost.get(nxt, math.inf):
                    cost[nxt] = step
                    parent[nxt] = (state, action)
                    heapq.heappush(queue, (step + h(nxt, there), step, nxt, there))
        else:
            for action, nxt in enumerate(world.neighbours(state)):
                if step < cost.get(nxt, math.inf):
                    cost[nxt] = step
                    parent[nxt] = (state, action)
                    heapq.heappush(queue, (step + h(nxt, None), step, nxt, None))
    return Search(None, None, expanded, "unreachable")


def _search_corridor(world: GridWorld, start_state: int, goal: Goal, budget: int, move: float) -> Search:
    """`_search` on a corridor of narrow blocks (a chain of six or seven joints): the same A*, the same
    order (the queue's ties by state), the same distances (`Goal`'s arithmetic on the corridor's
    hands), with the moves read from the corridor's table instead of `GridWorld.neighbours`."""
    states, table = world.corridor_moves()
    distances = _corridor_distances(world, goal).tolist()
    radius, action_count = goal.radius, world.action_count
    start = int(np.searchsorted(world.corridor[0], start_state))
    if start == len(states) or states[start] != start_state:
        raise KeyError(start_state)  # as the goal's tables do for a state the corridor does not hold

    def h(index: int) -> int:
        return max(0, math.ceil((distances[index] - radius) / move))

    parent = {start: (start, -1)}
    cost = {start: 0}
    queue = [(h(start), 0, start_state, start)]
    expanded = 0
    while queue:
        _, g, state, index = heapq.heappop(queue)
        if g > cost[index]:
            continue
        if distances[index] <= radius:
            actions, path = _walked_back(parent, start, index)
            return Search(actions, [states[i] for i in path], expanded)
        if expanded >= budget:
            return Search(None, None, expanded, "budget")
        expanded += 1
        step = g + 1
        base = index * action_count
        for action in range(action_count):
            there = table[base + action]
            if step < cost.get(there, math.inf):
                cost[there] = step
                parent[there] = (index, action)
                heapq.heappush(queue, (step + h(there), step, states[there], there))
    return Search(None, None, expanded, "unreachable")


def _walked_back(parent: dict, start, end) -> tuple[str, list]:
    """The action string and the nodes from ``start`` to ``end`` by the search's ``parent`` links."""
    actions, nodes = [], [end]
    while nodes[-1] != start:
        before, action = parent[nodes[-1]]
        actions.append(action)
        nodes.append(before)
    return encode_actions(actions[::-1]), nodes[::-1]
