"""The exact optimum: breadth-first search on the grid the learner walks.

It gives each segment's ``optimal_steps`` (what the learned strings are
measured against) and is the ``planner`` solver, which learns nothing.
"""

from __future__ import annotations

import numpy as np

from .actions import encode_actions
from .world import GridWorld, Goal


def shortest_path(world: GridWorld, start_state: int, goal: Goal) -> tuple[str, list] | None:
    """The fewest actions from ``start_state`` into the goal's region, and
    the states on the way (start first); None when no grid pose is in it."""
    goal_region = goal.region
    if not goal_region.any():
        return None
    parent = np.full(world.state_count, -1, dtype=np.int64)
    parent_action = np.zeros(world.state_count, dtype=np.int8)
    parent[start_state] = start_state
    frontier = np.array([start_state], dtype=np.int64)
    found = start_state if goal_region[start_state] else -1
    while found < 0 and frontier.size:
        neighbours = world.neighbours(frontier)
        fresh_states = []
        for action in range(world.action_count):
            candidates = neighbours[:, action]
            new = parent[candidates] < 0
            if not new.any():
                continue
            chosen, first = np.unique(candidates[new], return_index=True)
            parent[chosen] = frontier[new][first]
            parent_action[chosen] = action
            fresh_states.append(chosen)
        if not fresh_states:
            break
        frontier = np.concatenate(fresh_states)
        hits = frontier[goal_region[frontier]]
        if hits.size:
            found = int(hits.min())
    if found < 0:
        return None
    path = [found]
    actions = []
    while path[-1] != start_state:
        actions.append(int(parent_action[path[-1]]))
        path.append(int(parent[path[-1]]))
    path.reverse()
    actions.reverse()
    return encode_actions(actions), path
