"""The finite MDP of a rig (thesis step 4): states, moves, goal and reward.

States are the joint-grid poses in row-major order; actions follow the
digit rule of `actions.action_move`.  A move past a joint's limit leaves the
arm where it is: the action is still taken and rewarded like any other, so
the learner sees the wall instead of the action vanishing (documented in
the README).  A `Goal` is the one definition of the goal region, the reward
and the terminal test that the learner, the greedy walk and the planner use.
"""

from __future__ import annotations

from array import array
from functools import cached_property
from typing import Sequence

import numpy as np

from .actions import action_move
from .params import LearningParams
from .rig import Rig


class GridWorld:
    """Tables of one rig shared by every learning task on it."""

    def __init__(self, rig: Rig):
        self.rig = rig
        self.shape = rig.shape
        self.state_count = rig.state_count
        self.action_count = rig.action_count
        strides = rig.strides()
        # Per action: which joint, which way, and the change of state index.
        moves = [action_move(a) for a in range(self.action_count)]
        self.action_joint = tuple(joint for joint, _ in moves)
        self.action_direction = tuple(direction for _, direction in moves)
        self.action_delta = tuple(d * strides[j] for j, d in zip(self.action_joint, self.action_direction))

    @cached_property
    def hands(self) -> np.ndarray:
        """Hand position of every state, (S, 3), computed once per rig."""
        return self.rig.hand_positions()

    @cached_property
    def next_state_table(self) -> array:
        """Next state of (state, action) at ``state * A + action``, flat.

        An ``array`` of 32-bit ints, not a list: a list would hold a Python
        int object per entry, about seven times the memory on large grids.
        """
        table = array("i")
        chunk = 1 << 18
        for begin in range(0, self.state_count, chunk):
            states = np.arange(begin, min(begin + chunk, self.state_count), dtype=np.int64)
            table.frombytes(self.neighbours(states).astype(np.int32).tobytes())
        return table

    @cached_property
    def _hand_columns(self) -> tuple:
        # Contiguous x, y and z columns: distances over the grid run per
        # learning task, and column arithmetic is about twice as fast.
        return tuple(np.ascontiguousarray(self.hands[:, k]) for k in range(3))

    def distances(self, goal: Sequence[float]) -> np.ndarray:
        """Distance from the hand at every state to ``goal``."""
        x, y, z = self._hand_columns
        gx, gy, gz = (float(g) for g in goal)
        total = np.square(x - gx)
        total += np.square(y - gy)
        total += np.square(z - gz)
        return np.sqrt(total, out=total)

    def coordinates(self, state: int) -> list[int]:
        """The grid index of each joint at ``state`` (a list `step` changes in place)."""
        return [int(i) for i in np.unravel_index(int(state), self.shape)]

    def step(self, state: int, coordinates: list[int], action: int) -> int:
        """Apply one action in place on ``coordinates``; returns the new state."""
        joint = self.action_joint[action]
        moved = coordinates[joint] + self.action_direction[action]
        if 0 <= moved < self.shape[joint]:
            coordinates[joint] = moved
            return state + self.action_delta[action]
        return state

    def neighbours(self, states: np.ndarray) -> np.ndarray:
        """Next state of every state in ``states`` under every action, (N, A)."""
        states = np.asarray(states, dtype=np.int64)
        coords = np.unravel_index(states, self.shape)
        result = np.empty((states.size, self.action_count), dtype=np.int64)
        for action in range(self.action_count):
            joint = self.action_joint[action]
            moved = coords[joint] + self.action_direction[action]
            inside = (moved >= 0) & (moved < self.shape[joint])
            result[:, action] = np.where(inside, states + self.action_delta[action], states)
        return result

    def nearest_state(self, point: Sequence[float]) -> tuple[int, float]:
        """The grid pose whose hand is closest to ``point``, and that distance."""
        distances = self.distances(point)
        state = int(np.argmin(distances))
        return state, float(distances[state])


class Goal:
    """A point for the hand, its goal region and the reward of reaching it.

    The region is the states whose hand is within ``radius`` of ``point``:
    the tolerance, or with a slack, min(tolerance, grid limit + slack), the
    grid limit being the nearest any grid pose's hand comes to the point.
    Entering a state at distance d is rewarded -d, plus ``goal_reward`` when
    the state is in the region, which ends the episode (terminal).
    """

    def __init__(self, world: GridWorld, point: Sequence[float], params: LearningParams):
        self.point = tuple(float(g) for g in point)
        self.distance = world.distances(self.point)  # per state, (S,)
        self.grid_limit = float(self.distance.min())
        tolerance = float(params.tolerance)
        self.radius = tolerance if params.slack is None else min(tolerance, self.grid_limit + params.slack)
        self.goal_reward = float(params.goal_reward)

    def is_terminal(self, d):
        """Whether a hand at distance ``d`` (a number or an array) is in the goal region."""
        return d <= self.radius

    def reward(self, d):
        """The reward of entering a state at distance ``d`` (a number or an array)."""
        return -d + self.goal_reward * self.is_terminal(d)

    @cached_property
    def region(self) -> np.ndarray:
        """Per state, whether it is in the goal region (the planner's target)."""
        return self.is_terminal(self.distance)

    @cached_property
    def terminal(self) -> bytearray:
        """`region` as one byte per state: indexing it is what the learner's loop does most."""
        return bytearray(self.region.tobytes())

    @cached_property
    def rewards(self) -> list:
        """The reward of entering each state, as Python floats for the learner's loop."""
        return self.reward(self.distance).tolist()
