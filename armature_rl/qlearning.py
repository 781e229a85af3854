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
    action_count = world.action_count
    # The step is list and array indexing by the compact ids of `world.StateIndex`: the states'
    # next ids, the goal's rewards and terminal flags, and the Q rows, each grown when a move first
    # enters a new block (the slow path, `resolve`).
    index = world.index
    next_ids = index.next_ids
    tables = goal.distance
    rewards, terminal = tables.id_rewards, tables.id_terminal
    alpha, gamma = float(params.alpha), float(params.gamma)
    episodes, cap = params.episodes, params.step_cap
    # With "distance" a row starts at the return of staying put forever,
    # -cost * horizon (gamma = 1 would make that infinite, so the horizon is
    # then the step cap); with "zero" at 0.  A row made on entering a state
    # outside the goal region starts at its reward (-cost) * horizon.
    if params.q_init == "distance":
        horizon = 1.0 / (1.0 - gamma) if gamma < 1.0 else float(cap)
    else:
        horizon = 0.0
    start_row = [-goal.cost(start_state) * horizon] * action_count
    start_id = index.id_of(int(start_state))
    rows: list = [None] * index.count
    # Each row's max, kept as the row changes: a step reads the next row's instead of taking it.
    maxes: list = [None] * index.count
    visited = [start_id]  # the ids with a row, in the order their rows were made
    tables.grow(index.count)
    returns, steps = [], []
    for episode in range(episodes):
        if index.count > len(rows):  # another learner on this world entered blocks while this one paused
            grown = index.count - len(rows)
            rows.extend([None] * grown)
            maxes.extend([None] * grown)
            tables.grow(index.count)
        epsilon = 1.0 - episode / episodes
        # The draws of the whole cap are taken (the stream must not depend on when an episode
        # ends) but made Python floats a few at a time: a pen-up move's cap is 400 steps, its
        # episodes often a handful.
        draws = rng.random(2 * cap)
        explore, picks = draws[:DRAWS_CHUNK].tolist(), draws[cap:cap + DRAWS_CHUNK].tolist()
        here = start_id
        row = rows[here]
        if row is None:
            row = rows[here] = list(start_row)
            maxes[here] = max(row)
        best = maxes[here]
        total = 0.0
        taken = cap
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
            elif row.count(best) == 1:
                action = row.index(best)
            else:
                ties = [a for a in range(action_count) if row[a] == best]
                action = ties[int(picks[t] * len(ties))]
            there = next_ids[here * action_count + action]
            if there < 0:
                there = index.resolve(here, action)
                if index.count > len(rows):
                    grown = index.count - len(rows)
                    rows.extend([None] * grown)
                    maxes.extend([None] * grown)
                    tables.grow(index.count)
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
                total += reward
                taken = t + 1
                break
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
        returns.append(total)
        steps.append(taken)
        yield
    return Episodes(index.table(rows, visited), returns, steps)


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
