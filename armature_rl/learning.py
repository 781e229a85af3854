"""One-step tabular Q-learning (thesis step 5, Fig. 3.2) on a `GridWorld`.

An episode starts at the segment's start pose and ends when the hand comes
within ``tolerance`` of the goal (terminal: no bootstrap) or after
``step_cap`` steps (truncated).  epsilon is ``1 - elapsed / total`` at the
start of each episode; the reward of a step into ``s'`` is minus the hand's
distance to the goal at ``s'``, plus ``goal_reward`` when ``s'`` is terminal
(0 in the thesis preset).  Q starts at 0 and its rows are created on first
visit, so memory grows with the states visited, not with the grid.

All randomness comes from one seeded ``numpy.random.Generator`` per attempt,
derived from (seed, start state, goal, attempt): the same inputs give the
same action string, and a segment shared by two figures is learned once.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Generator, Iterable, Sequence

import numpy as np

from .errors import ArmatureRLError
from .presets import load_preset, preset_names
from .world import GridWorld

DIGITS = "0123456789abcdefghijklmnopqrstuvwxyz"


@dataclass(frozen=True)
class LearningParams:
    alpha: float = 0.5
    gamma: float = 0.5
    episodes: int = 200
    tolerance: float = 5.0
    step_cap: int = 60
    goal_reward: float = 0.0
    restarts: int = 0
    solver: str = "qlearning"
    # Fig. 3.2 says "Initialize Q(s, a) arbitrarily".  "zero" is the usual
    # reading; "distance" starts a state's row at -d(s) / (1 - gamma), the
    # return of staying where it is, which equals potential-based shaping
    # (Wiewiora 2003) and keeps the learner from chasing every untried pair.
    q_init: str = "zero"
    # The goal region is the hand within `tolerance` of the goal; with a
    # slack it shrinks to within (grid limit + slack) where that is closer,
    # the grid limit being the nearest any grid pose comes to the goal.
    slack: float | None = None
    # A figure's segment not reached makes the one before it learn again
    # with new seeds (it may end elsewhere), up to this many times per figure.
    backtracks: int = 0

    def validate(self) -> "LearningParams":
        def bad(name, allowed):
            raise ArmatureRLError(f"{name} = {getattr(self, name)!r} is out of range: allowed {allowed}")

        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in ("solver", "q_init") or (f.name == "slack" and value is None):
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ArmatureRLError(f"{f.name} must be a number, got {value!r}")
        if not 0 < self.alpha <= 1:
            bad("alpha", "(0, 1]")
        if not 0 <= self.gamma <= 1:
            bad("gamma", "[0, 1]")
        if int(self.episodes) != self.episodes or self.episodes < 1:
            bad("episodes", "a whole number >= 1")
        if self.tolerance < 0:
            bad("tolerance", ">= 0")
        if int(self.step_cap) != self.step_cap or self.step_cap < 1:
            bad("step_cap", "a whole number >= 1")
        if int(self.restarts) != self.restarts or not 0 <= self.restarts <= 100:
            bad("restarts", "a whole number from 0 to 100")
        if int(self.backtracks) != self.backtracks or not 0 <= self.backtracks <= 100:
            bad("backtracks", "a whole number from 0 to 100")
        if self.solver not in ("qlearning", "planner"):
            bad("solver", "'qlearning' or 'planner'")
        if self.slack is not None and self.slack < 0:
            bad("slack", ">= 0, or null for none")
        if self.q_init not in ("zero", "distance"):
            bad("q_init", "'zero' or 'distance'")
        return replace(self, episodes=int(self.episodes), step_cap=int(self.step_cap),
                       restarts=int(self.restarts), backtracks=int(self.backtracks))

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> "LearningParams":
        if not isinstance(data, dict):
            raise ArmatureRLError("learning parameters must be a JSON object")
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known - {"name", "description"})
        if unknown:
            raise ArmatureRLError(
                f"unknown learning parameter(s) {', '.join(unknown)}; known: {', '.join(sorted(known))}"
            )
        return cls(**{k: v for k, v in data.items() if k in known}).validate()

    def budget_transitions(self) -> int:
        """Upper bound of transitions one segment may take (for time estimates)."""
        return self.episodes * self.step_cap * (self.restarts + 1)


def load_params(name: str, extra: Iterable = ()) -> LearningParams:
    return LearningParams.from_dict(load_preset("learning", name, extra))


def params_names(extra: Iterable = ()) -> list[str]:
    return preset_names("learning", extra)


@dataclass
class SegmentResult:
    """What one learning task (I to G) produced."""

    start_state: int
    goal: tuple
    actions: str
    states: list
    reached: bool
    error: float
    optimal_steps: int | None
    train_steps: int
    attempts: int
    solver: str
    goal_radius: float = 0.0
    episode_returns: list = field(default_factory=list)
    episode_steps: list = field(default_factory=list)

    @property
    def end_state(self) -> int:
        return self.states[-1]


def attempt_rng(seed: int, start_state: int, goal: Sequence[float], attempt: int) -> np.random.Generator:
    goal_key = zlib.crc32(repr(tuple(round(float(g), 9) for g in goal)).encode())
    sequence = np.random.SeedSequence(entropy=int(seed), spawn_key=(int(start_state), goal_key, int(attempt)))
    return np.random.Generator(np.random.PCG64(sequence))


def q_learning_episodes(
    world: GridWorld,
    start_state: int,
    distance: list,
    params: LearningParams,
    rng: np.random.Generator,
    returns: list,
    steps: list,
) -> Generator[None, None, list]:
    """Run the episodes of Fig. 3.2, yielding after each; returns the Q table
    as a list indexed by state (None for states never visited).

    The loop is plain Python over lists: numpy scalar indexing costs more
    than the arithmetic it would replace (measured in bench/).
    """
    action_count = world.action_count
    next_states = world.next_state_table
    alpha, gamma = float(params.alpha), float(params.gamma)
    tolerance, goal_reward = float(params.tolerance), float(params.goal_reward)
    episodes, cap = params.episodes, params.step_cap
    # Rows are made on first visit, in a list indexed by state (faster than
    # a dict and only a pointer per state); with "distance" a row starts at
    # the return of staying put forever (gamma = 1 would make that infinite,
    # so the horizon is then the step cap), with "zero" at 0.
    rows: list = [None] * world.state_count
    if params.q_init == "distance":
        horizon = 1.0 / (1.0 - gamma) if gamma < 1.0 else float(cap)
    else:
        horizon = 0.0
    for episode in range(episodes):
        epsilon = 1.0 - episode / episodes
        draws = rng.random(2 * cap).tolist()
        explore, picks = draws[:cap], draws[cap:]
        state = start_state
        row = rows[state]
        if row is None:
            row = rows[state] = [-distance[state] * horizon] * action_count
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
            d = distance[next_state]
            if d <= tolerance:
                reward = goal_reward - d
                row[action] += alpha * (reward - row[action])
                total += reward
                taken = t + 1
                break
            next_row = rows[next_state]
            if next_row is None:
                next_row = rows[next_state] = [-d * horizon] * action_count
            next_best = max(next_row)
            row[action] += alpha * (gamma * next_best - d - row[action])
            total -= d
            # A move into a limit stays in the same row, just updated.
            best = next_best if next_state != state else max(row)
            state = next_state
            row = next_row
        returns.append(total)
        steps.append(taken)
        yield
    return rows


def greedy_path(world: GridWorld, start_state: int, table: list, distance: list,
                params: LearningParams, rng: np.random.Generator) -> tuple[str, list, bool]:
    """Follow the learned greedy policy from the start (ties at random).

    Stops in the goal region or after ``step_cap`` steps; an unreached walk
    is cut at its closest approach, so the arm does not wander on.
    """
    action_count = world.action_count
    state = start_state
    coordinates = world.coordinates(start_state)
    actions: list[int] = []
    states = [state]
    tolerance = params.tolerance
    if distance[state] <= tolerance:
        return "", states, True
    for _ in range(params.step_cap):
        row = table[state] or [0.0] * action_count
        best = max(row)
        ties = [a for a in range(action_count) if row[a] == best]
        action = ties[int(rng.random() * len(ties))] if len(ties) > 1 else ties[0]
        state = world.step(state, coordinates, action)
        actions.append(action)
        states.append(state)
        if distance[state] <= tolerance:
            return encode_actions(actions), states, True
    closest = min(range(len(states)), key=lambda i: (distance[states[i]], i))
    return encode_actions(actions[:closest]), states[: closest + 1], False


def encode_actions(actions: Sequence[int]) -> str:
    return "".join(DIGITS[a] for a in actions)


def shortest_path(world: GridWorld, start_state: int, distance: np.ndarray,
                  tolerance: float) -> tuple[str, list] | None:
    """Breadth-first search for the fewest actions into the goal region.

    The exact optimum on the same graph the learner walks; None when no
    grid pose lies within ``tolerance`` of the goal.
    """
    goal_region = distance <= tolerance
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


def learn_segment_steps(world: GridWorld, start_state: int, goal: Sequence[float],
                        params: LearningParams, seed: int,
                        variant: int = 0) -> Generator[None, None, SegmentResult]:
    """Learn to move the hand from ``start_state`` to ``goal``, yielding per episode.

    Restarts (``params.restarts``) retry an unreached segment with fresh
    generators; the first attempt that reaches wins, else the closest.
    ``variant`` k draws from the generators of attempts after the k-th
    round, so a backtracked segment is learned afresh, yet reproducibly.
    """
    goal = tuple(float(g) for g in goal)
    distance_array = world.distances(goal)
    if params.slack is not None:
        radius = min(params.tolerance, float(distance_array.min()) + params.slack)
        params = replace(params, tolerance=radius)
    optimum = shortest_path(world, start_state, distance_array, params.tolerance)
    optimal_steps = None if optimum is None else len(optimum[0])
    # A pause after the setup (distances and the optimum over the whole
    # grid), so a caller slicing time, such as the panel's timer, can return
    # to the interface before the episodes begin.
    yield
    if params.solver == "planner":
        if optimum is None:
            state = int(start_state)
            return SegmentResult(state, goal, "", [state], False, float(distance_array[state]),
                                 None, 0, 0, "planner", params.tolerance)
        actions, states = optimum
        return SegmentResult(int(start_state), goal, actions, states, True,
                             float(distance_array[states[-1]]), optimal_steps, 0, 0, "planner",
                             params.tolerance)
    distance = distance_array.tolist()
    best: SegmentResult | None = None
    returns: list = []
    steps: list = []
    for attempt in range(params.restarts + 1):
        rng = attempt_rng(seed, start_state, goal, variant * (params.restarts + 1) + attempt)
        table = yield from q_learning_episodes(world, start_state, distance, params, rng, returns, steps)
        actions, states, reached = greedy_path(world, start_state, table, distance, params, rng)
        result = SegmentResult(int(start_state), goal, actions, states, reached,
                               float(distance[states[-1]]), optimal_steps, int(sum(steps)),
                               attempt + 1, "qlearning", params.tolerance, returns, steps)
        if best is None or (result.reached, -result.error) > (best.reached, -best.error):
            best = result
        if reached:
            break
    best.train_steps = int(sum(steps))
    best.attempts = attempt + 1
    return best


def drain(generator: Generator) -> object:
    """Run a stepping generator to its end and return its value."""
    while True:
        try:
            next(generator)
        except StopIteration as stop:
            return stop.value


def learn_segment(world: GridWorld, start_state: int, goal: Sequence[float],
                  params: LearningParams, seed: int = 0) -> SegmentResult:
    return drain(learn_segment_steps(world, start_state, goal, params.validate(), seed))
