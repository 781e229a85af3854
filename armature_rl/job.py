"""Learning jobs: figures (thesis chapter 6) and reach tasks learned segment by segment.

Sec. 6.2: for each pair of consecutive vertices learn I = v_i to G = v_{i+1}
and merge the strings.  Segment i starts at the pose where segment i-1
ended; the first starts at the grid pose nearest v_1.  Learning runs as a
`LearningJob` that can be advanced in time slices (the panel's timer) or run
to the end (scripts, background, the command line): one code path for both.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable, Iterable, Sequence

import numpy as np

from .errors import ArmatureRLError
from .figures import Figure
from .params import SEED_SPEC, LearningParams
from .segments import learn_segment_steps
from .world import GridWorld

# Transitions per second of the shipped learner, measured on a 2-core
# machine (bench/results.md); only used to announce long runs.
ESTIMATED_TRANSITIONS_PER_SECOND = 1_000_000
# The planner's breadth-first search is vectorised: (state, action) pairs per
# second, conservatively (about 6e8 measured on arm4, where it stops early).
ESTIMATED_PLANNER_VISITS_PER_SECOND = 100_000_000
LONG_RUN_SECONDS = 60.0
MAX_SEED = SEED_SPEC.maximum


@dataclass
class FigureResult:
    """One learned figure: its segments in order and what they cost."""

    figure: Figure
    vertices: np.ndarray
    params: LearningParams
    seed: int
    start_state: int
    segments: list
    grid_limits: list
    seconds: float = 0.0
    reused: int = 0
    backtracks: int = 0

    @property
    def actions(self) -> str:
        """The figure's action string: its segments' strings joined."""
        return "".join(s.actions for s in self.segments)

    @property
    def vertex_errors(self) -> list:
        """Per vertex, how far the hand is from it when it should be there."""
        first = self.grid_limits[0]
        return [first] + [s.error for s in self.segments]

    @property
    def complete(self) -> bool:
        return all(s.reached for s in self.segments)


def vertex_grid_limits(world: GridWorld, vertices: np.ndarray) -> list:
    """Distance from each vertex to the nearest grid pose's hand (exhaustive)."""
    return [world.nearest_state(v)[1] for v in vertices]


def check_reachable(world: GridWorld, figure_name: str, vertices: np.ndarray,
                    limits: Sequence[float], tolerance: float, first_number: int = 1) -> None:
    """Refuse a vertex whose nearest grid pose is farther than ``tolerance``."""
    for k, (vertex, limit) in enumerate(zip(vertices, limits), start=first_number):
        if limit > tolerance:
            shown = ", ".join(f"{c:g}" for c in np.round(vertex, 3))
            raise ArmatureRLError(
                f"figure {figure_name!r} vertex {k} ({shown}) is out of reach: the nearest grid pose "
                f"puts the hand {limit:.2f} away, over the tolerance {tolerance:g} "
                f"(rig {world.rig.id!r} reaches {world.rig.reach:g} from the shoulder)"
            )


@dataclass(frozen=True)
class Task:
    """One figure to learn.

    A figure on the board starts at the grid pose nearest its first vertex
    (``start_state`` None).  A task may instead give ``start_state`` and
    ``goals``, its vertices as 3D points in the thesis frame (a reach task:
    the start's hand, then the goal), which need no board.
    """

    figure: Figure
    start_state: int | None = None
    goals: tuple | None = None  # ((x, y, z), ...) in the thesis frame

    def vertices(self, board_z: float | None) -> np.ndarray:
        """The task's vertices in the thesis frame, (n, 3)."""
        if self.goals is not None:
            return np.asarray(self.goals, dtype=float)
        if board_z is None:
            raise ArmatureRLError(f"figure {self.figure.name!r} is drawn on a board, and the rig has none "
                                  f"(board_z); it learns reach tasks only")
        return self.figure.vertices(board_z)


class LearningJob:
    """Learn figures one segment at a time; advance in slices or run to the end."""

    def __init__(self, world: GridWorld, tasks: Sequence[Task], params: LearningParams,
                 seed: int = 0, cache: dict | None = None):
        if world.rig.board_z is None and any(t.goals is None for t in tasks):
            raise ArmatureRLError(
                f"rig {world.rig.id!r} has no board (board_z); it learns reach tasks only"
            )
        self.world = world
        self.params = params.validate()
        self.seed = SEED_SPEC.check(seed)
        self.cache = {} if cache is None else cache
        spacing = self.params.vertex_spacing
        # Figures on the board get their vertices every `vertex_spacing` units; reach goals stay as given.
        self.tasks = [Task(t.figure.with_spacing(spacing), t.start_state) if spacing and t.goals is None else t
                      for t in tasks]
        self._prepared = []
        for task in self.tasks:
            vertices = task.vertices(world.rig.board_z)
            limits = vertex_grid_limits(world, vertices)
            if task.start_state is None:
                check_reachable(world, task.figure.name, vertices, limits, self.params.tolerance)
            else:
                check_reachable(world, task.figure.name, vertices[1:], limits[1:], self.params.tolerance, 2)
            self._prepared.append((task, vertices, limits))
        self.total_segments = sum(len(v) - 1 for _, v, _ in self._prepared)
        self.done_segments = 0
        self.results: list[FigureResult] = []
        self.current_figure = ""
        self._episode = 0
        self._generator = self._run()
        self.finished = False

    @property
    def estimated_seconds(self) -> float:
        """A rough duration of the whole job, to announce long runs."""
        if self.params.solver == "planner":  # a breadth-first search: episodes do not matter
            visits = self.world.state_count * self.world.action_count
            return self.total_segments * visits / ESTIMATED_PLANNER_VISITS_PER_SECOND
        return (self.total_segments + self.params.backtracks * len(self.tasks)) * \
            self.params.budget_transitions() / ESTIMATED_TRANSITIONS_PER_SECOND

    @property
    def is_long(self) -> bool:
        return self.estimated_seconds > LONG_RUN_SECONDS

    @property
    def progress(self) -> float:
        """The share of the job done, from 0 to 1."""
        if self.finished:
            return 1.0
        inner = min(self._episode / max(self.params.episodes, 1), 1.0)
        return min((self.done_segments + inner) / max(self.total_segments, 1), 1.0)

    def _learn(self, state: int, goal, variant: int):
        """One segment, from the cache or learned episode by episode (yielding)."""
        key = (state, tuple(np.round(goal, 9)), self.params, self.seed, variant)
        result = self.cache.get(key)
        if result is not None:
            return result, True
        self._episode = 0
        generator = learn_segment_steps(self.world, state, goal, self.params, self.seed, variant)
        while True:
            try:
                next(generator)
            except StopIteration as stop:
                result = stop.value
                break
            self._episode += 1
            yield
        self.cache[key] = result
        return result, False

    def _run(self):
        backtrack_limit = self.params.backtracks
        for task, vertices, limits in self._prepared:
            self.current_figure = task.figure.name
            began = time.perf_counter()
            start = task.start_state if task.start_state is not None else self.world.nearest_state(vertices[0])[0]
            goals = vertices[1:]
            segments: list = []
            reused = 0
            # Where a segment ends decides how far the next one is: when a
            # segment is not reached, learn the ones before it again with new
            # seeds (a "variant"), one segment back the first time it fails,
            # two the second, ..., up to `backtracks` times per figure.
            variants = [0] * len(goals)
            failures = [0] * len(goals)
            backtracks = 0
            index = 0
            while index < len(goals):
                state = start if index == 0 else segments[index - 1].end_state
                result, cached = yield from self._learn(state, goals[index], variants[index])
                reused += cached
                del segments[index:]
                segments.append(result)
                if not result.reached and index > 0 and backtracks < backtrack_limit:
                    backtracks += 1
                    failures[index] += 1
                    back = min(failures[index], index)
                    for earlier in range(index - back, index):
                        variants[earlier] += 1
                    index -= back
                    self.done_segments -= back
                    continue
                index += 1
                self.done_segments += 1
                self._episode = 0
            self.results.append(FigureResult(task.figure, vertices, self.params, self.seed, start,
                                             segments, limits, time.perf_counter() - began, reused,
                                             backtracks))
            yield

    def advance(self, seconds: float = 0.03) -> bool:
        """Run for about ``seconds``; True once every figure is learned."""
        if self.finished:
            return True
        deadline = time.perf_counter() + seconds
        try:
            while time.perf_counter() < deadline:
                next(self._generator)
        except StopIteration:
            self.finished = True
        return self.finished

    def run(self, progress: Callable[["LearningJob"], None] | None = None,
            every: float = 0.25) -> list[FigureResult]:
        """Run to the end, calling ``progress`` about every ``every`` seconds."""
        while not self.advance(every):
            if progress is not None:
                progress(self)
        if progress is not None:
            progress(self)
        return self.results


def learn_figures(world: GridWorld, figures: Iterable[Figure], params: LearningParams,
                  seed: int = 0, cache: dict | None = None) -> list[FigureResult]:
    """Learn board figures to the end, in order."""
    return LearningJob(world, [Task(f) for f in figures], params, seed, cache).run()


def learn_figure(world: GridWorld, figure: Figure, params: LearningParams, seed: int = 0,
                 cache: dict | None = None) -> FigureResult:
    return learn_figures(world, [figure], params, seed, cache)[0]


def reach_task(world: GridWorld, start_pose: Sequence[float], goal: Sequence[float]) -> Task:
    """The thesis's own task (sec. 5.3): move the hand from the start pose to G."""
    if len(goal) != 3 or not all(math.isfinite(float(g)) for g in goal):
        raise ArmatureRLError(f"a goal is three numbers X,Y,Z, got {list(goal)!r}")
    start = world.rig.state_of_pose(start_pose)
    hand = tuple(float(c) for c in world.hands[start])
    target = tuple(float(g) for g in goal)
    # The figure's points are the vertices seen from above, (x, y); the
    # task's goals are the true 3D points.
    figure = Figure("reach", (hand[:2], target[:2]), {"name": "reach", "kind": "reach", "goal": list(target)})
    return Task(figure, start, (hand, target))
