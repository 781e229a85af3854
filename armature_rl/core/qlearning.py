"""One-step tabular Q-learning (thesis step 5, Fig. 3.2) and its greedy walk.

An episode starts at the segment's start pose and ends when the hand enters
the goal region (terminal: no bootstrap) or after ``step_cap`` steps
(truncated).  epsilon is ``1 - elapsed / total`` at the start of each
episode; rewards and the terminal test are the `world.Goal`'s.  Q rows are
created on first visit (a list by the world's compact state ids, returned
as a dict by state), so memory grows with the states visited, not with the
grid.  All randomness comes from the generator passed in.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Generator

import numpy as np

from .actions import encode_actions
from .params import LearningParams
from .world import GridWorld, Goal

DRAWS_CHUNK = 32  # an episode's random draws made Python floats this many at a time
GROW_AHEAD = 256  # ids of room a learner's rows and its goal's numbers are grown by past the entered ones


@dataclass
class Episodes:
    """What a run of episodes learned: the Q table and its per-episode curves."""

    table: dict  # state -> a row of Q per action, for the states visited
    returns: list  # per episode, the sum of its rewards
    steps: list  # per episode, the steps taken


def q_learning_episodes(world: GridWorld, start_state: int, goal: Goal, params: LearningParams,
                        rng: np.random.Generator) -> Generator[None, None, Episodes]:
    """Run the episodes of Fig. 3.2, yielding after each; returns `Episodes`.

    The loop is plain Python over lists and arrays indexed by id: numpy scalar
    indexing costs more than the arithmetic it would replace (measured in bench/).
    """
    run = _Episodes(world, start_state, goal, params)
    episodes, cap = params.episodes, params.step_cap
    returns, steps = [], []
    for episode in range(episodes):
        run.grow()  # another learner on this world may have entered blocks while this one paused
        # The draws of the whole cap are taken (the stream must not depend on when an episode ends).
        total, taken = run.episode(1.0 - episode / episodes, rng.random(2 * cap))
        returns.append(total)
        steps.append(taken)
        yield
    return Episodes(run.index.table(run.rows, run.visited), returns, steps)


class _Episodes:
    """The state the episodes of one segment share: the step is list and array indexing by the compact
    ids of `state_tables.StateIndex` (the states' next ids, the goal's rewards and terminal flags, the Q rows),
    each grown when a move first enters a new block (the slow path, `StateIndex.resolve`)."""

    def __init__(self, world: GridWorld, start_state: int, goal: Goal, params: LearningParams):
        self.action_count = world.action_count
        self.index = world.index
        self.tables = goal.distance
        self.alpha, self.gamma = float(params.alpha), float(params.gamma)
        self.cap = params.step_cap
        # With "distance" a row starts at the return of staying put forever,
        # -cost * horizon (gamma = 1 would make that infinite, so the horizon is
        # then the step cap); with "zero" at 0.  A row made on entering a state
        # outside the goal region starts at its reward (-cost) * horizon.
        if params.q_init == "distance":
            self.horizon = 1.0 / (1.0 - self.gamma) if self.gamma < 1.0 else float(self.cap)
        else:
            self.horizon = 0.0
        self.start_row = [-goal.cost(start_state) * self.horizon] * self.action_count
        self.start_id = self.index.id_of(int(start_state))
        self.rows: list = [None] * self.index.count
        # Each row's max, kept as the row changes: a step reads the next row's instead of taking it.
        self.maxes: list = [None] * self.index.count
        self.visited = [self.start_id]  # the ids with a row, in the order their rows were made
        self.tables.grow(self.index.count)

    def grow(self) -> None:
        """Rows (and the goal's numbers) for the ids entered since and `GROW_AHEAD` more: lists grown in
        place, a few hundred ids at a time (a learner on six joints enters a new state every step or two)."""
        if self.index.count > len(self.rows):
            size = self.index.count + GROW_AHEAD
            grown = size - len(self.rows)
            self.rows.extend([None] * grown)
            self.maxes.extend([None] * grown)
            self.tables.grow(size)

    def episode(self, epsilon: float, draws: np.ndarray) -> tuple[float, int]:
        """One episode from the start: (its return, its steps)."""
        action_count, index, tables, cap = self.action_count, self.index, self.tables, self.cap
        next_ids, rewards, terminal = index.next_ids, tables.id_rewards, tables.id_terminal
        alpha, gamma, horizon = self.alpha, self.gamma, self.horizon
        rows, maxes, visited = self.rows, self.maxes, self.visited
        # Made Python floats a few at a time: a pen-up move's cap is 400 steps, its episodes often a handful.
        explore, picks = draws[:DRAWS_CHUNK].tolist(), draws[cap:cap + DRAWS_CHUNK].tolist()
        here = self.start_id
        row = rows[here]
        if row is None:
            row = rows[here] = list(self.start_row)
            maxes[here] = max(row)
        best = maxes[here]
        total = 0.0
        for t in range(cap):
            try:
                chance = explore[t]
            except IndexError:
                explore += draws[t:t + DRAWS_CHUNK].tolist()
                picks += draws[cap + t:cap + t + DRAWS_CHUNK].tolist()
                chance = explore[t]
            # `best` is max(row), carried over from the previous update.
            if chance < epsilon:
                action = int(picks[t] * action_count)
            else:
                tied = row.count(best)
                if tied == 1:
                    action = row.index(best)
                elif tied == action_count:  # a row never updated: the ties are every action, in order
                    action = int(picks[t] * action_count)
                else:
                    ties = [a for a in range(action_count) if row[a] == best]
                    action = ties[int(picks[t] * tied)]
            there = next_ids[here * action_count + action]
            if there < 0:
                there = index.resolve(here, action)
                if index.count > len(rows):  # a new block's ids (wide blocks: all of them) past the rows' room
                    self.grow()
            reward = rewards[there]
            if reward is None:
                tables.fill_id(index, there)
                reward = rewards[there]
            old = row[action]
            if terminal[there]:
                row[action] = new = old + alpha * (reward - old)
                if new > best:
                    maxes[here] = new
                elif old == best and new < best:
                    maxes[here] = max(row)
                return total + reward, t + 1
            next_best = maxes[there]
            if next_best is None:
                next_row = rows[there] = [reward * horizon] * action_count
                next_best = maxes[there] = reward * horizon
                visited.append(there)
            else:
                next_row = rows[there]
            # The same sum in the same order as `row[action] += alpha * (...)`.
            row[action] = new = old + alpha * (gamma * next_best + reward - old)
            if new > best:
                maxes[here] = new
            elif old == best and new < best:
                maxes[here] = max(row)  # the max may have been this action's
            total += reward
            # A move into a limit stays in the same row, just updated.
            best = next_best if there != here else maxes[here]
            here = there
            row = next_row
        return total, cap


def greedy_path(world: GridWorld, start_state: int, table: dict, goal: Goal, params: LearningParams,
                rng: np.random.Generator) -> tuple[str, list, bool]:
    """Follow the learned greedy policy from the start (ties at random).

    Stops in the goal region or after ``step_cap`` steps; an unreached walk
    is cut at its closest approach, so the arm does not wander on.
    Returns (action string, states visited, reached).
    """
    action_count = world.action_count
    distance = goal.distance
    walled = world.allowed is not None
    state = start_state
    coordinates = world.coordinates(start_state)
    actions: list[int] = []
    states = [state]
    if goal.is_terminal(distance[state]):
        return "", states, True
    for _ in range(params.step_cap):
        row = table.get(state) or [0.0] * action_count
        best = max(row)
        ties = [a for a in range(action_count) if row[a] == best]
        action = ties[int(rng.random() * len(ties))] if len(ties) > 1 else ties[0]
        moved = world.step(state, coordinates, action)
        if moved == state and walled:
            # Into a wall of a corridor: no move, so no action in the string, which is replayed without
            # the walls (recorded, the bump would move the arm there, and every pose after it).  A bump
            # at a joint's limit replays as no move, and stays (the thesis's strings keep theirs).
            continue
        state = moved
        actions.append(action)
        states.append(state)
        if goal.is_terminal(distance[state]):
            return encode_actions(actions), states, True
    closest = min(range(len(states)), key=lambda i: (distance[states[i]], i))
    return encode_actions(actions[:closest]), states[: closest + 1], False
