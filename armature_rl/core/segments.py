"""One learning task: move the hand from a start pose to a goal point.

All randomness comes from one seeded ``numpy.random.Generator`` per attempt,
derived from (seed, start state, goal, attempt): the same inputs give the
same action string, and a segment shared by two figures is learned once.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass, field, replace
from typing import Generator, Sequence

import numpy as np

from .corridor import REACH_POSTURE_WEIGHT, nearest_pose_in_region, reach_corridor
from .params import LearningParams
from .planner import Search, shortest_path
from .qlearning import greedy_path, q_learning_episodes
from .world import GridWorld, Goal

NEAR_OPTIMUM_SEARCH = 4  # times the episodes a segment learned again near its A* optimum has


@dataclass
class SegmentResult:
    """What one learning task (I to G) produced."""

    start_state: int
    goal: tuple  # the goal point (x, y, z) in the thesis frame
    actions: str
    states: list
    reached: bool
    error: float
    optimal_steps: int | None  # the fewest actions (A*), None when the search did not finish
    train_steps: int
    attempts: int
    solver: str
    goal_radius: float = 0.0
    optimal_reason: str | None = None  # why optimal_steps is None: "unreachable" or "budget"
    # Per episode over every attempt, in order (empty for the planner).
    episode_returns: list = field(default_factory=list)
    episode_steps: list = field(default_factory=list)

    @property
    def end_state(self) -> int:
        return self.states[-1]


def attempt_rng(seed: int, start_state: int, goal: Sequence[float], attempt: int) -> np.random.Generator:
    """The generator of one attempt at one segment."""
    goal_key = zlib.crc32(repr(tuple(round(float(g), 9) for g in goal)).encode())
    sequence = np.random.SeedSequence(entropy=int(seed), spawn_key=(int(start_state), goal_key, int(attempt)))
    return np.random.Generator(np.random.PCG64(sequence))


def learn_segment_steps(world: GridWorld, start_state: int, goal_point: Sequence[float] | Goal,
                        params: LearningParams, seed: int,
                        variant: int = 0, score: bool = True) -> Generator[None, None, SegmentResult]:
    """Learn to move the hand from ``start_state`` to ``goal_point``, yielding per episode.

    ``goal_point`` is a point or a `Goal` made by the caller (its own radius
    or posture term).  ``params`` must be validated.  Restarts (``params.restarts``) retry an
    unreached segment with fresh generators; the first attempt that reaches
    wins, else the closest.  ``variant`` k draws from the generators of
    attempts after the k-th round, so a backtracked segment is learned
    afresh, yet reproducibly.  With ``score`` False (a pass whose segments only anchor a
    configuration: `fine`'s coarse pass) the A* optimum is not searched (``optimal_steps`` None,
    ``optimal_reason`` "not scored"): it measures, and on the whole 10 degree grid of a chain of seven
    joints it took a fifth of arm7's fine horizontal line.  What is learned is the same.
    """
    goal = goal_point if isinstance(goal_point, Goal) else Goal(world, goal_point, params)
    start_state = int(start_state)
    planned = score or params.solver == "planner"
    optimum = (shortest_path(world, start_state, goal, length_only=params.solver != "planner") if planned
               else Search(None, None, 0, "not scored"))
    optimal_steps, reason = optimum.steps, optimum.reason
    # A pause after the setup (the A* optimum), so a caller slicing time,
    # such as the panel's timer, can return to the interface before the
    # episodes begin.
    yield
    if params.solver == "planner":
        if optimum.actions is None:
            return SegmentResult(start_state, goal.point, "", [start_state], False,
                                 float(goal.distance[start_state]), None, 0, 0, "planner", goal.radius, reason)
        return SegmentResult(start_state, goal.point, optimum.actions, optimum.states, True,
                             float(goal.distance[optimum.states[-1]]), optimal_steps, 0, 0, "planner",
                             goal.radius)
    best: SegmentResult | None = None
    returns: list = []
    steps: list = []
    attempts = params.restarts + 1
    for attempt in range(attempts):
        rng = attempt_rng(seed, start_state, goal.point, variant * attempts + attempt)
        learned = yield from q_learning_episodes(world, start_state, goal, params, rng)
        returns += learned.returns
        steps += learned.steps
        actions, states, reached = greedy_path(world, start_state, learned.table, goal, params, rng)
        result = SegmentResult(start_state, goal.point, actions, states, reached,
                               float(goal.distance[states[-1]]), optimal_steps, 0, 0, "qlearning",
                               goal.radius, reason)
        if best is None or (result.reached, -result.error) > (best.reached, -best.error):
            best = result
        if reached:
            break
    best.train_steps = int(sum(steps))
    best.attempts = attempt + 1
    best.episode_returns, best.episode_steps = returns, steps
    if not best.reached and params.second_way == "corridor" and world.allowed is None:
        again = yield from _learned_in_reach_corridor(world, start_state, goal, params, seed, variant)
        if again is not None and again.reached:
            again.optimal_steps, again.optimal_reason = optimal_steps, reason
            again.error = float(goal.distance[again.end_state])
            again.train_steps += best.train_steps
            again.attempts += best.attempts
            again.episode_returns, again.episode_steps = returns + again.episode_returns, steps + again.episode_steps
            again.solver = "qlearning in a reach corridor"
            return again
    return best


def _learned_in_reach_corridor(world: GridWorld, start_state: int, goal: Goal, params: LearningParams, seed: int,
                               variant: int) -> Generator[None, None, "SegmentResult | None"]:
    """The segment's second way (``second_way`` "corridor"): the same Q-learning in the corridor
    around the joint path IK reaches the goal by (`corridor.reach_corridor`), with a posture term
    toward the goal region's corridor pose nearest the IK pose; None where that corridor does not join the start to the goal region.
    On a 10 degree grid of seven joints the whole grid's distance has plateaus near full extension
    that 300 episodes of mostly random moves rarely cross (arm7's horizontal line)."""
    reach = reach_corridor(world, start_state, goal.point, goal.radius)
    # The posture term pulls toward the goal region's grid pose nearest the IK pose, not toward the IK
    # pose itself: on a 10 degree grid the pose nearest that one may have its hand several units off,
    # outside a region of 2 to 3 units, and the learner would stop there.  It is per grid step (1.5),
    # not per degree: 1.5 a degree would outweigh the distance tenfold at 10 degrees.
    target = nearest_pose_in_region(reach.search, goal.point, goal.radius, reach.pose) \
        if reach.search.connected else None
    if target is None:
        return None
    weight = REACH_POSTURE_WEIGHT / float(np.max(world.rig.steps))
    inside = Goal(reach.search.world, goal.point, params, radius=goal.radius, posture=(target, weight))
    return (yield from learn_segment_steps(reach.search.world, start_state, inside, params, seed, variant))


def learn_near_optimum_steps(world: GridWorld, start_state: int, goal: "Goal | Sequence[float]",
                             params: LearningParams, seed: int, variant: int = 0) -> Generator[None, None, "SegmentResult | None"]:
    """A corridor segment's second way (`job.LearningJob._chain`, where a segment of the corridor method
    misses and the chain has no backtrack left): the same Q-learning, with the same goal region, in the
    part of its corridor within one grid step per joint of the states of its A* optimum (the planner only
    builds the walls: the learner still finds its way among a few thousand states), with
    `NEAR_OPTIMUM_SEARCH` times the episodes.  Near full extension a vertex 2 units on may be 6 to 14
    one-degree moves away round a bend of the corridor, which 40 episodes of 30 steps among its
    hundreds of thousands of states rarely find (arm7's horizontal line).  None where there is no
    optimum or it is the start alone."""
    goal = goal if isinstance(goal, Goal) else Goal(world, goal, params)
    optimum = shortest_path(world, int(start_state), goal)  # the segment's own search, kept with the world
    optimal = optimum.states
    if optimal is None or len(optimal) < 2:
        return None
    jn = len(world.shape)
    offsets = np.stack(np.meshgrid(*[np.arange(-1, 2)] * jn, indexing="ij"), -1).reshape(-1, jn)
    coords = np.stack(np.unravel_index(np.asarray(optimal, dtype=np.int64), world.shape), axis=1)
    near = (coords[:, None, :] + offsets[None]).reshape(-1, jn)
    near = near[np.all((near >= 0) & (near < np.array(world.shape)), axis=1)]
    states = np.unique(near @ np.array(world.strides, dtype=np.int64))
    if world.allowed is not None:
        states = states[np.fromiter((int(s) in world.allowed for s in states.tolist()), dtype=bool,
                                    count=len(states))]
    part = world.restricted(states, world.hands_of(states))
    # The posture term pulls toward the optimum's last pose, not the vertex's reference pose: each move
    # of the optimum brings the pose a step nearer it, so the cost falls along the optimum, where toward
    # the reference pose it had a basin 1.3 to 1.7 from a region of 1 (arm7's horizontal line).
    weight = goal.posture[1] if goal.posture is not None else params.posture_weight
    inside = Goal(part, goal.point, params, radius=goal.radius,
                  posture=(np.asarray(world.pose(optimal[-1]), dtype=float), weight))
    longer = replace(params, episodes=params.episodes * NEAR_OPTIMUM_SEARCH)
    again = yield from learn_segment_steps(part, start_state, inside, longer, seed, variant)
    again.optimal_steps, again.optimal_reason = optimum.steps, optimum.reason
    again.error = float(goal.distance[again.end_state])
    again.solver = "qlearning near the optimum"
    return again


def drain(generator: Generator) -> object:
    """Run a stepping generator to its end and return its value."""
    while True:
        try:
            next(generator)
        except StopIteration as stop:
            return stop.value


def learn_segment(world: GridWorld, start_state: int, goal_point: Sequence[float],
                  params: LearningParams, seed: int = 0) -> SegmentResult:
    """`learn_segment_steps` run to the end, with ``params`` validated first."""
    return drain(learn_segment_steps(world, start_state, goal_point, params.validate(), seed))
