"""A plain Q-learning written straight from the thesis's Fig. 3.2, as a yardstick.

    Initialize Q(s, a)
    Repeat (for each episode):
        Initialize s
        Repeat (for each step of episode):
            Choose a from s using the policy derived from Q (epsilon-greedy)
            Take action a, observe r, s'
            Q(s, a) <- Q(s, a) + alpha [r + gamma max_a' Q(s', a') - Q(s, a)]
            s <- s'
        until s is terminal

Written the way one would write it first with numpy: Q is a dense
(states x actions) array, the next state comes from a precomputed
(states x actions) table, both indexed per step inside one Python loop.
It follows the same rules as the shipped learner so their transition rates
compare like with like:

- epsilon = 1 - episode / episodes at the start of each episode;
- a greedy choice breaks ties at random;
- the reward of a step into s' is -d(s') (distance of the hand to the goal),
  plus ``goal_reward`` when d(s') <= ``tolerance``, which is terminal (no
  bootstrap); an episode is cut after ``step_cap`` steps;
- Q starts at 0 (``q_init`` "zero") or at -d(s) / (1 - gamma) ("distance");
- random numbers are drawn per episode in one block (2 per step), as the
  shipped learner does, so the difference measured is the data structures,
  not the number of generator calls.

It uses only numpy and the rig's whole-grid hands (``Rig.hand_positions``)
and builds its own whole-grid next-state table: the dense tables the engine
no longer makes; it knows nothing of the shipped learner's internals.
"""

from __future__ import annotations

import numpy as np


def next_state_table(world) -> np.ndarray:
    """(S, A) next state of every state under every action (computed once per world)."""
    states = np.arange(world.state_count, dtype=np.int64)
    coords = np.unravel_index(states, world.shape)
    table = np.empty((world.state_count, world.action_count), dtype=np.int64)
    for action in range(world.action_count):
        joint = world.action_joint[action]
        moved = coords[joint] + world.action_direction[action]
        inside = (moved >= 0) & (moved < world.shape[joint])
        table[:, action] = np.where(inside, states + world.action_delta[action], states)
    return table


def distances(hands: np.ndarray, goal) -> np.ndarray:
    difference = hands - np.asarray(goal, dtype=float)
    return np.sqrt((difference * difference).sum(axis=1))


def learn_segment(hands: np.ndarray, next_state: np.ndarray, start_state: int, goal,
                  params, seed: int = 0) -> dict:
    """Q-learning from ``start_state`` to ``goal``; one attempt (no restarts)."""
    state_count, action_count = next_state.shape
    alpha, gamma = float(params.alpha), float(params.gamma)
    tolerance, goal_reward = float(params.tolerance), float(params.goal_reward)
    episodes, cap = int(params.episodes), int(params.step_cap)
    rng = np.random.default_rng([int(seed), int(start_state)])

    d = distances(hands, goal)
    if getattr(params, "q_init", "zero") == "distance":
        horizon = 1.0 / (1.0 - gamma) if gamma < 1.0 else float(cap)
        q = np.repeat((-d * horizon)[:, None], action_count, axis=1)
    else:
        q = np.zeros((state_count, action_count))

    transitions = 0
    for episode in range(episodes):
        epsilon = 1.0 - episode / episodes
        uniforms = rng.random(2 * cap)
        s = start_state
        for t in range(cap):
            transitions += 1
            if uniforms[2 * t] < epsilon:
                a = int(uniforms[2 * t + 1] * action_count)
            else:
                row = q[s]
                ties = np.flatnonzero(row == row.max())
                a = ties[int(uniforms[2 * t + 1] * ties.size)]
            s2 = next_state[s, a]
            distance = d[s2]
            if distance <= tolerance:
                q[s, a] += alpha * (goal_reward - distance - q[s, a])
                break
            q[s, a] += alpha * (-distance + gamma * q[s2].max() - q[s, a])
            s = s2

    # The learned greedy walk (ties at random), cut at the goal or the cap.
    s = start_state
    states = [s]
    reached = bool(d[s] <= tolerance)
    for _ in range(0 if reached else cap):
        row = q[s]
        ties = np.flatnonzero(row == row.max())
        s = int(next_state[s, ties[int(rng.random() * ties.size)]])
        states.append(s)
        if d[s] <= tolerance:
            reached = True
            break
    return {"train_steps": transitions, "states": states, "reached": reached,
            "error": float(d[states[-1]])}
