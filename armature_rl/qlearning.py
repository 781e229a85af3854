"""One-step tabular Q-learning (thesis step 5, Fig. 3.2) and its greedy walk.

An episode starts at the segment's start pose and ends when the hand enters
the goal region (terminal: no bootstrap) or after ``step_cap`` steps
(truncated).  epsilon is ``1 - elapsed / total`` at the start of each
episode; rewards and the terminal test are the `world.Goal`'s.  Q rows are
created on first visit, so memory grows with the states visited, not with
the grid.  All randomness comes from the generator passed in.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Generator

import numpy as np

from .actions import encode_actions
from .params import LearningParams
from .world import GridWorld, Goal


@dataclass
class Episodes:
    """What a run of episodes learned: the Q table and its per-episode curves."""

    table: list  # indexed by state: a row of Q per action, None for states never visited
    returns: list  # per episode, the sum of its rewards
    steps: list  # per episode, the steps taken


def q_learning_episodes(world: GridWorld, start_state: int, goal: Goal, params: LearningParams,
                        rng: np.random.Generator) -> Generator[None, None, Episodes]:
    """Run the episodes of Fig. 3.2, yielding after each; returns `Episodes`.

    The loop is plain Python over lists: numpy scalar indexing costs more
    than the arithmetic it would replace (measured in bench/).
    """
    action_count = world.action_count
    next_states = world.next_state_table
    terminal, rewards = goal.terminal, goal.rewards
    alpha, gamma = float(params.alpha), float(params.gamma)
    episodes, cap = params.episodes, params.step_cap
    # With "distance" a row starts at the return of staying put forever,
    # -d * horizon (gamma = 1 would make that infinite, so the horizon is
    # then the step cap); with "zero" at 0.  A row made on entering a state
    # outside the goal region starts at its reward (-d) * horizon.
    rows: list = [None] * world.state_count
    if params.q_init == "distance":
        horizon = 1.0 / (1.0 - gamma) if gamma < 1.0 else float(cap)
    else:
        horizon = 0.0
    start_row = [-float(goal.distance[start_state]) * horizon] * action_count
    returns, steps = [], []
    for episode in range(episodes):
        epsilon = 1.0 - episode / episodes
        draws = rng.random(2 * cap).tolist()
        explore, picks = draws[:cap], draws[cap:]
        state = start_state
        row = rows[state]
        if row is None:
            row = rows[state] = list(start_row)
        best = max(row)
        total = 0.0
        taken = cap
        for t in range(cap):
            # `best` is max(row), carried over from the previous update.
            if explore[t] < epsilon:
                action = int(picks[t] * action_count)
            elif row.count(best) == 1:
                action = row.index(best)
            else:
                ties = [a for a in range(action_count) if row[a] == best]
                action = ties[int(picks[t] * len(ties))]
            next_state = next_states[state * action_count + action]
            reward = rewards[next_state]
            if terminal[next_state]:
                row[action] += alpha * (reward - row[action])
                total += reward
                taken = t + 1
                break
            next_row = rows[next_state]
            if next_row is None:
                next_row = rows[next_state] = [reward * horizon] * action_count
            next_best = max(next_row)
            row[action] += alpha * (gamma * next_best + reward - row[action])
            total += reward
            # A move into a limit stays in the same row, just updated.
            best = next_best if next_state != state else max(row)
            state = next_state
            row = next_row
        returns.append(total)
        steps.append(taken)
        yield
    return Episodes(rows, returns, steps)


def greedy_path(world: GridWorld, start_state: int, table: list, goal: Goal, params: LearningParams,
                rng: np.random.Generator) -> tuple[str, list, bool]:
    """Follow the learned greedy policy from the start (ties at random).

    Stops in the goal region or after ``step_cap`` steps; an unreached walk
    is cut at its closest approach, so the arm does not wander on.
    Returns (action string, states visited, reached).
    """
    action_count = world.action_count
    terminal = goal.terminal
    state = start_state
    coordinates = world.coordinates(start_state)
    actions: list[int] = []
    states = [state]
    if terminal[state]:
        return "", states, True
    for _ in range(params.step_cap):
        row = table[state] or [0.0] * action_count
        best = max(row)
        ties = [a for a in range(action_count) if row[a] == best]
        action = ties[int(rng.random() * len(ties))] if len(ties) > 1 else ties[0]
        state = world.step(state, coordinates, action)
        actions.append(action)
        states.append(state)
        if terminal[state]:
            return encode_actions(actions), states, True
    distance = goal.distance
    closest = min(range(len(states)), key=lambda i: (distance[states[i]], i))
    return encode_actions(actions[:closest]), states[: closest + 1], False
