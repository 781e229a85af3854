"""Learning jobs: figures (thesis chapter 6) and reach tasks learned segment by segment.

Sec. 6.2: for each pair of consecutive vertices learn I = v_i to G = v_{i+1}
and merge the strings.  Segment i starts at the pose where segment i-1
ended; the first starts at the grid pose nearest v_1.  Learning runs as a
`LearningJob` that can be advanced in time slices (the panel's timer) or run
to the end (scripts, background, the command line): one code path for both.

The chaining of a figure's segments is `chaining.py`'s, the budget checks `budget.py`'s, the
tasks and results `tasks.py`'s.
"""

from __future__ import annotations

import copy
import math
import time
from dataclasses import replace
from typing import Callable, Iterable, Sequence

import numpy as np

from ..common.errors import ArmatureRLError
from .budget import (BYTES_PER_CORRIDOR_STATE, check_budget, check_reachable, memory_estimate, size_text,
                     vertex_grid_limits)
from .chaining import SegmentChaining
from .figures import Figure
from .fine import MAX_CORRIDOR_STATES, CorridorBudgetError, build_corridor
from .reference import MAX_RESEEDS, RESEED_EXCESS, figure_reference, start_candidates
from .tasks import FigureResult, Prepared, Task
from ..core.params import SEED_SPEC, LearningParams, load_params
from ..core.segments import SegmentResult
from ..core.world import GridWorld

# A run announces how long it has left once it has run this long (seconds) and would take over a minute.
REMAINING_AFTER = 3.0
LONG_RUN_SECONDS = 60.0
MAX_SEED = SEED_SPEC.maximum



class LearningJob(SegmentChaining):
    """Learn figures one segment at a time; advance in slices or run to the end.

    With the ``corridor`` method (`fine`) each figure is first learned on
    the coarse grid (its own vertices), then on this world's grid inside
    the corridor around that solution (its vertices every
    ``vertex_spacing``); both passes are slices of the same job.
    """

    def __init__(self, world: GridWorld, tasks: Sequence[Task], params: LearningParams,
                 seed: int = 0, cache: dict | None = None, coarse_tolerance: float | None = None):
        if world.rig.board_z is None and any(t.goals is None for t in tasks):
            raise ArmatureRLError(
                f"rig {world.rig.id!r} has no board (board_z); it learns reach tasks only"
            )
        self.world = world
        self.params = params.validate()
        self.seed = SEED_SPEC.check(seed)
        self.cache = {} if cache is None else cache
        self.corridor = self.params.method == "corridor"
        if self.corridor and any(t.goals is not None or t.start_state is not None for t in tasks):
            raise ArmatureRLError("the corridor method draws figures on the board; learn reach tasks with "
                                  "the direct method")
        spacing = self.params.vertex_spacing
        # Figures on the board get their vertices every `vertex_spacing` units; reach goals stay as given.
        self.tasks = [Task(t.figure.with_spacing(spacing), t.start_state) if spacing and t.goals is None else t
                      for t in tasks]
        self._originals = [t.figure for t in tasks]
        self.coarse_world = self.coarse_params = None
        if self.corridor:
            self.coarse_params = replace(load_params(self.params.coarse_preset),
                                         grid_step=self.params.coarse_step).validate()
            if coarse_tolerance is not None:  # a caller whose coarse pass only anchors the configuration
                self.coarse_params = replace(self.coarse_params, tolerance=float(coarse_tolerance)).validate()
            self.coarse_world = world.on_grid(self.params.coarse_step)
        # Where the vertices are checked for reach: the coarse grid's own vertices for the corridor method.
        checked = self.coarse_world if self.corridor else world
        tolerance = self.coarse_params.tolerance if self.corridor else self.params.tolerance
        own = [(t.figure if not self.corridor else o).vertices(world.rig.board_z) if t.goals is None
               else t.vertices(None) for t, o in zip(self.tasks, self._originals)]
        if own:  # every vertex at once: one pass over the grid where the limits are exact
            checked.grid_limits(np.concatenate(own))
        self._prepared: list[Prepared] = []
        for task, original, vertices in zip(self.tasks, self._originals, own):
            limits = vertex_grid_limits(checked, vertices)
            # A caller's coarse pass that only anchors the configuration (a text's strokes) is not
            # refused for a hole of its grid: the caller checked the reach by IK.
            if coarse_tolerance is None:
                if task.start_state is None:
                    check_reachable(checked, task.figure.name, vertices, limits, tolerance)
                else:
                    check_reachable(checked, task.figure.name, vertices[1:], limits[1:], tolerance, 2)
            fine = task.vertices(world.rig.board_z) if self.corridor else vertices
            self._prepared.append(Prepared(task, original, fine, vertices, limits))
        # Per figure, the segments its progress counts (the corridor method's coarse pass too).
        self.figure_segments = [len(p.vertices) - 1 + (len(p.own) - 1 if self.corridor else 0)
                                for p in self._prepared]
        self.figure_names = [p.task.figure.name for p in self._prepared]
        self.total_segments = sum(self.figure_segments)
        if not self.corridor:
            check_budget(world, self.params, self.total_segments, len(self.tasks))
        self.done_segments = 0
        self.results: list[FigureResult] = []
        self.current_figure = ""
        self.started: list[str] = []  # the figures begun so far, in order
        self._began: float | None = None
        self._episode = 0
        self._episodes = self.params.episodes
        self._progress = 0.0
        self._generator = self._run()
        self.finished = False

    def memory_note(self) -> str:
        """What the run may hold, from the numbers `check_budget` judges (shown before it starts):
        the states it may visit and about how much memory that is; for the corridor method, its
        coarse pass's and the largest corridor a figure may have."""
        if not self.corridor:
            visited, need = memory_estimate(self.world, self.params, self.total_segments, len(self.tasks))
            return (f"this run may visit up to {visited:,} of the {self.world.state_count:,} grid states "
                    f"({self.total_segments} segments of up to {self.params.budget_transitions():,} transitions, "
                    f"and up to {self.params.backtracks} backtracks per figure): up to about {size_text(need)}")
        coarse_segments = sum(len(p.own) - 1 for p in self._prepared)
        visited, need = memory_estimate(self.coarse_world, self.coarse_params, coarse_segments, len(self.tasks))
        return (f"the coarse pass may visit up to {visited:,} of the {self.coarse_world.state_count:,} states of "
                f"its {self.params.coarse_step:g} degree grid: up to about {size_text(need)}; then each figure's corridor "
                f"holds at most {MAX_CORRIDOR_STATES:,} states (about "
                f"{size_text(MAX_CORRIDOR_STATES * BYTES_PER_CORRIDOR_STATE)})")

    def remaining_seconds(self) -> float | None:
        """How long the job should still take, from the time and progress so far; None until
        REMAINING_AFTER seconds and a twentieth of the job have passed (before, a guess would mislead:
        how many steps an episode takes depends on what the learner finds)."""
        if self._began is None or self.finished:
            return None
        elapsed = time.perf_counter() - self._began
        progress = self.progress
        if elapsed < REMAINING_AFTER or progress < 0.05:
            return None
        return elapsed * (1.0 - progress) / progress

    @property
    def progress(self) -> float:
        """The share of the job done, from 0 to 1; it never goes back (a backtrack
        relearns segments, and the share waits until it is passed again)."""
        if self.finished:
            return 1.0
        inner = min(self._episode / max(self._episodes, 1), 1.0)
        self._progress = max(self._progress, min((self.done_segments + inner) / max(self.total_segments, 1), 1.0))
        return self._progress


    def _run(self):
        for task, original, vertices, own, limits in self._prepared:
            self.current_figure = task.figure.name
            self.started.append(task.figure.name)
            began = time.perf_counter()
            source = "estimate" if self.world.limits_estimated else "grid"
            corridor_states = corridor_note = None
            if self.corridor:
                start = self.coarse_world.nearest_state(own[0])[0]
                anchors, reference = yield from self._anchored_reference(original, vertices, own, start)
                try:
                    corridor = build_corridor(self.world, original, vertices, anchors, self.params, reference)
                except CorridorBudgetError as error:  # this figure fails; the others are still learned
                    self.results.append(self._not_learned(task, vertices, began, str(error)))
                    self.done_segments += len(vertices) - 1
                    yield
                    continue
                yield
                start, limits = corridor.start_state, corridor.limits
                source, corridor_states, where = "corridor", corridor.states, (task.figure.name,)
                corridor_note = corridor.search.reason
                segments, reused, backtracks = yield from self._chain_corridor(corridor, self.params, start, where,
                                                                              original, vertices)
            else:
                world, goals, where = self.world, vertices[1:], ()
                start = task.start_state if task.start_state is not None else world.nearest_state(vertices[0])[0]
                figure = original if task.start_state is None and task.goals is None else None
                segments, reused, backtracks = yield from self._chain(world, self.params, start, goals, where, figure)
                start = segments[0].start_state if segments else start
            self.results.append(FigureResult(task.figure, vertices, self.params, self.seed, start,
                                             segments, limits, time.perf_counter() - began, reused,
                                             backtracks, source, corridor_states, corridor_note))
            yield

    def _not_learned(self, task: Task, vertices: np.ndarray, began: float, reason: str) -> FigureResult:
        """A figure that could not be learned: every segment unreached, of no actions, from the grid pose
        nearest its first vertex; ``reason`` says why (the record's corridor note)."""
        start, limit = self.world.nearest_state(vertices[0])
        hand = np.asarray(self.world.hand(start))
        segments = [SegmentResult(start, tuple(float(c) for c in v), "", [start], False,
                                  float(np.linalg.norm(hand - v)), None, 0, 0, "none", 0.0, "not learned")
                    for v in vertices[1:]]
        return FigureResult(task.figure, vertices, self.params, self.seed, start, segments,
                            [limit] * len(vertices), time.perf_counter() - began, limits_source="corridor",
                            corridor_note=reason)

    def _anchored_reference(self, original: Figure, vertices: np.ndarray, own: np.ndarray, start: int):
        """The coarse pass of a figure from ``start`` and the reference path around its poses
        (`reference.figure_reference`): (anchors, reference).  Where the reference cannot follow the
        figure in the coarse pass's configuration (`reference.RESEED_EXCESS` beyond the reach), the
        coarse pass is learned again from other starts in other configurations
        (`reference.start_candidates`), up to `reference.MAX_RESEEDS` times; the best reference is kept."""
        coarse = self.coarse_world
        best = None
        starts = [start]
        counted = None  # the progress after the first coarse pass: a retry is not more of the job
        while starts:
            asked = first = starts.pop(0)
            # Its segments only anchor the configuration: not scored against the optimum.
            segments, _, _ = yield from self._chain(coarse, self.coarse_params, first, own[1:], (), original,
                                                    score=False)
            first = segments[0].start_state if segments else first  # where a dead end made it start again
            if counted is None:
                counted = self.done_segments
            self.done_segments = counted
            anchors = np.array([coarse.pose(s) for s in [first] + [s.end_state for s in segments]])
            yield
            reference = figure_reference(self.world.rig, original, vertices, anchors)
            if best is None or reference.excess < best[1].excess:
                best = (anchors, reference)
            if best[1].excess <= RESEED_EXCESS:
                break
            if asked == start:  # the other configurations, tried only when the first cannot draw
                tolerance = self.coarse_params.tolerance
                starts = [s for s in start_candidates(coarse, own[0], tolerance) if s != start][:MAX_RESEEDS]
        return best

    def only(self, index: int) -> "LearningJob":
        """This job narrowed to its figure ``index``, not yet begun: a worker's share
        (`processes.run_in_processes`).  The same world, coarse grid, parameters and cache, so the
        figure is learned by the very code, and to the very strings, of the whole job."""
        narrowed = copy.copy(self)
        narrowed._prepared = [self._prepared[index]]
        narrowed.figure_segments = [self.figure_segments[index]]
        narrowed.figure_names = [self.figure_names[index]]
        narrowed.total_segments = self.figure_segments[index]
        narrowed.results, narrowed.started = [], []
        narrowed.done_segments, narrowed._progress, narrowed._began, narrowed.finished = 0, 0.0, None, False
        narrowed._generator = narrowed._run()
        return narrowed

    def begin(self) -> None:
        """Start the clock `remaining_seconds` reads (the first `advance` does)."""
        if self._began is None:
            self._began = time.perf_counter()

    def figure_done(self, index: int) -> None:
        """Progress of a job whose figures are learned elsewhere (worker processes): figure ``index`` is done."""
        self.started.append(self.figure_names[index])
        self.done_segments += self.figure_segments[index]

    def finished_with(self, results: list, progress: Callable[["LearningJob"], None] | None = None) -> list:
        """End a job whose figures were learned elsewhere with their ``results`` (in the job's order)."""
        self.results, self.finished = list(results), True
        if progress is not None:
            progress(self)
        return self.results

    def advance(self, seconds: float = 0.03) -> bool:
        """Run for about ``seconds``; True once every figure is learned."""
        if self.finished:
            return True
        self.begin()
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
    hand = world.hand(start)
    target = tuple(float(g) for g in goal)
    # The figure's points are the vertices seen from above, (x, y); the
    # task's goals are the true 3D points.
    figure = Figure("reach", (hand[:2], target[:2]), {"name": "reach", "kind": "reach", "goal": list(target)})
    return Task(figure, start, (hand, target))
