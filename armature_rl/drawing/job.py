"""Learning jobs: figures (thesis chapter 6) and reach tasks learned segment by segment.

Sec. 6.2: for each pair of consecutive vertices learn I = v_i to G = v_{i+1}
and merge the strings.  Segment i starts at the pose where segment i-1
ended; the first starts at the grid pose nearest v_1.  Learning runs as a
`LearningJob` that can be advanced in time slices (the panel's timer) or run
to the end (scripts, background, the command line): one code path for both.
"""

from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass, replace
from typing import Callable, Iterable, NamedTuple, Sequence

import numpy as np

from ..common.errors import ArmatureRLError
from .figures import Figure
from .fine import (MAX_CORRIDOR_STATES, MAX_RESEEDS, RESEED_EXCESS, CorridorBudgetError, build_corridor,
                   figure_reference, start_candidates, tracking_starts)
from ..core.kinematics import solve_ik
from ..core.params import SEED_SPEC, LearningParams, load_params
from ..core.segments import NEAR_OPTIMUM_SEARCH, SegmentResult, learn_near_optimum_steps, learn_segment_steps
from ..core.world import GridWorld, Goal
from ..core.state_tables import EAGER_TILE_STEPS

# What a direct run may hold: the states it can visit (each segment enters at
# most its transitions; the hands are kept per block of `world.tile_steps` steps)
# at about `BYTES_PER_VISITED_STATE` bytes each (measured: 162 MiB peak for
# the 5 degree tuned alphabet, 555,672 states kept: about 230 bytes each).
MEMORY_BUDGET_BYTES = 4 * 2**30
BYTES_PER_VISITED_STATE = 300
# On narrow blocks (fewer than `state_tables.EAGER_TILE_STEPS` steps per joint: chains of six to eight
# joints) the learner meets a new block of hands every few steps and keeps it: measured 1.0 to
# 1.45 KB above the imports per transition taken on bench/rigs/arm7.json's figures with tuned, so
# `BLOCK_BYTES_PER_VISITED_STATE` more per visited state; but the blocks never hold more than the
# grid, at about `BYTES_PER_BLOCK_STATE` each (a hand, a state number, a goal's numbers).
BLOCK_BYTES_PER_VISITED_STATE = 1200
BYTES_PER_BLOCK_STATE = 50
# What a corridor state holds (its hand, its place in the walls and its goal numbers: `fine`).
BYTES_PER_CORRIDOR_STATE = 200
# A run announces how long it has left once it has run this long (seconds) and would take over a minute.
REMAINING_AFTER = 3.0
LONG_RUN_SECONDS = 60.0
# A figure's chain that still misses a vertex after its second ways is learned once more in its
# corridor with this many times the episodes per segment (`LearningJob._chain_corridor`).
LONGER_SEARCH = 4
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
    # Where grid_limits come from: "grid" (every pose searched), "estimate"
    # (IK on a fine grid: an upper bound) or "corridor" (the nearest corridor state).
    limits_source: str = "grid"
    corridor_states: int | None = None
    # Why the corridor does not join the start to every vertex (None when it does, or without one).
    corridor_note: str | None = None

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
    """Distance from each vertex to the nearest grid pose's hand (an estimate on fine
    grids: `GridWorld.limits_estimated`)."""
    return world.grid_limits(vertices)[1]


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


def memory_estimate(world: GridWorld, params: LearningParams, segments: int, figures: int) -> tuple[int, int]:
    """What a direct run may visit, at most min(grid, the transitions of every segment, backtracks
    included) states, and about how many bytes that would hold."""
    transitions = (segments + params.backtracks * figures) * params.budget_transitions()
    visited = min(world.state_count, transitions + segments + 1)
    need = visited * BYTES_PER_VISITED_STATE
    if world.tile_steps < EAGER_TILE_STEPS:
        need += min(visited * BLOCK_BYTES_PER_VISITED_STATE, world.state_count * BYTES_PER_BLOCK_STATE)
    return visited, need


def size_text(count: float) -> str:
    """Bytes as MiB, or GiB from 1 GiB on."""
    return f"{count / 2**30:.1f} GiB" if count >= 2**30 else f"{count / 2**20:.0f} MiB"


def check_budget(world: GridWorld, params: LearningParams, segments: int, figures: int) -> None:
    """Refuse, before any work, a direct run whose visited states could exceed the memory budget
    (`memory_estimate`)."""
    visited, need = memory_estimate(world, params, segments, figures)
    if need > MEMORY_BUDGET_BYTES:
        raise ArmatureRLError(
            f"this run may visit up to {visited:,} of the {world.state_count:,} grid states "
            f"({segments} segments of up to {params.budget_transitions():,} transitions); that would need about "
            f"{need / 2**30:.1f} GiB, over the budget of {MEMORY_BUDGET_BYTES / 2**30:.0f} GiB: use fewer "
            f"episodes, a coarser step or the corridor method"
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


class Prepared(NamedTuple):
    """A task as the job learns it: the figure as given (``original``, before the vertex spacing),
    the vertices learned (``vertices``: the fine grid's, every `vertex_spacing`), the vertices the
    reach was checked at (``own``: the coarse pass's own under the corridor method, else
    ``vertices``) and their grid limits."""

    task: Task
    original: Figure
    vertices: np.ndarray
    own: np.ndarray
    limits: list


class Chained(NamedTuple):
    """What `LearningJob._chain` learned: the segments in order, how many came from the cache, and
    how many backtracks it took."""

    segments: list
    reused: int
    backtracks: int


def _misses(chain: list) -> tuple:
    """How far a chain of segments is from done: its unreached segments, then its worst error."""
    return sum(not s.reached for s in chain), max((s.error for s in chain), default=0.0)


class LearningJob:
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

    def _learn(self, world: GridWorld, params: LearningParams, state: int, goal, variant: int, where: tuple,
               near: bool = False, score: bool = True):
        """One segment, from the cache or learned episode by episode (yielding); with ``near``, its second
        way near its A* optimum (`segments.learn_near_optimum_steps`: a result, or None); without
        ``score``, without its A* optimum (`segments.learn_segment_steps`)."""
        point = goal.point if isinstance(goal, Goal) else goal
        key = ((state, tuple(np.round(point, 9)), params, self.seed, variant) + where
               + (("near",) if near else ()) + (() if score else ("not scored",)))
        if key in self.cache:
            return self.cache[key], True
        self._episode, self._episodes = 0, params.episodes * (NEAR_OPTIMUM_SEARCH if near else 1)
        if near:
            generator = learn_near_optimum_steps(world, state, goal, params, self.seed, variant)
        else:
            generator = learn_segment_steps(world, state, goal, params, self.seed, variant, score)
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

    def _chain(self, world: GridWorld, params: LearningParams, start: int, goals: Sequence, where: tuple = (),
               figure: Figure | None = None, near: bool = False, score: bool = True):
        """Sec. 6.2: the segments start -> goals[0] -> goals[1] ..., each from where the
        previous ended, with backtracking (a generator, like every step of the job).

        Given the ``figure`` (one drawn on the board from the grid pose nearest its first vertex, on
        the whole grid, with the segments' second way), a segment still unreached from a dead end (IK
        from its start cannot put the hand in its goal region: a configuration that cannot go on) makes
        the chain start again, once, from a start whose configuration can follow the whole figure
        (`fine.tracking_starts`) instead of backtracking: the segments before it are learned again with
        new seeds, but from the same start, and end in the same configuration (arm7's backslash line,
        6 backtracks).  The chain's start is its first segment's.  With ``near`` (a corridor's chain
        learned again, `_chain_corridor`), a segment unreached is learned once more near its A*
        optimum (`segments.learn_near_optimum_steps`) before the segments before it are.  Without
        ``score`` its segments are learned without their A* optimum (a coarse pass)."""
        segments: list = []
        reused = 0
        reseed = figure is not None and world.allowed is None and params.second_way == "corridor"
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
            result, cached = yield from self._learn(world, params, state, goals[index], variants[index], where,
                                                    score=score)
            reused += cached
            del segments[index:]
            segments.append(result)
            if not result.reached and reseed and self._dead_end(world, state, result):
                reseed = False
                yield
                starts = [s for s in tracking_starts(world, figure, params.tolerance, world.rig.board_z)
                          if s != start]
                if starts:
                    self.done_segments -= index  # the progress waits until the new chain passes it again
                    start, segments, index = starts[0], [], 0
                    variants, failures, backtracks = [0] * len(goals), [0] * len(goals), 0
                    continue
            if not result.reached and near and world.allowed is not None:
                # Before a backtrack, the segment's second way: near its A* optimum.
                again, cached = yield from self._learn(world, params, state, goals[index], variants[index],
                                                       where, near=True)
                reused += cached
                if again is not None and again.reached:
                    result = segments[index] = again
            if not result.reached and index > 0 and backtracks < params.backtracks:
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
        return Chained(segments, reused, backtracks)

    @staticmethod
    def _dead_end(world: GridWorld, state: int, result: SegmentResult) -> bool:
        """Whether IK from ``state``'s pose, pulled toward it, leaves the hand outside the goal region
        of the unreached segment ``result``: the arm is in a configuration that cannot reach it."""
        pose = np.asarray(world.pose(state), dtype=float)[None]
        _solved, left = solve_ik(world.rig, np.asarray(result.goal, dtype=float)[None], pose, posture=pose)
        return bool(left[0] > result.goal_radius)

    def _chain_corridor(self, corridor, params: LearningParams, start: int, where: tuple,
                        figure: Figure | None = None, vertices: np.ndarray | None = None):
        """`_chain` in a figure's corridor, with the second ways for a chain that misses a vertex:
        learned again with each segment that misses learned near its A* optimum before it is
        backtracked over (`_chain`'s ``near``); then from ``start`` a segment at a time, each in its
        section of the corridor (`fine.Sections`); then, given the ``figure`` and its dense
        ``vertices``, the same in a corridor around a reference solved again from ``start``'s pose
        (`_resolved_corridor`).  The chain with the fewest misses is kept (the nearest on a tie)."""
        best, reused, backtracks = yield from self._chain(corridor.world, params, start, corridor.goals, where)
        if all(s.reached for s in best):
            return Chained(best, reused, backtracks)
        tries = []
        # First, the chain again with each segment that misses learned near its A* optimum before it is
        # backtracked over: in a corridor of seven joints a vertex 6 moves away round a bend stalled
        # arm7's horizontal line at its 4th of 78 segments through 20 backtracks.
        counted = self.done_segments  # the progress of the figure's first chain: this is not more of the job
        again, more, _ = yield from self._chain(corridor.world, params, start, corridor.goals, where + ("near",),
                                                near=True)
        self.done_segments = counted
        reused += more
        tries.append(again)
        if corridor.sections is not None and not all(s.reached for s in again):
            again, state = [], start
            for index in range(len(corridor.goals)):
                world, goal = corridor.section(index, state)
                yield
                result, cached = yield from self._learn(world, params, state, goal, 0, where + ("section",))
                reused += cached
                again.append(result)
                state = result.end_state
            tries.append(again)
        if figure is not None and not all(s.reached for s in min([best] + tries, key=_misses)):
            resolved = self._resolved_corridor(figure, vertices, start)
            yield
            if resolved is not None:
                again, more, _ = yield from self._chain_corridor(resolved, params, start, where + ("resolved",))
                reused += more
                tries.append(again)
        if figure is not None and not all(s.reached for s in min([best] + tries, key=_misses)):
            # Last, a longer search in the first corridor: near full extension a vertex 2 units on may
            # be 14 one-degree moves away round a bend, which 40 episodes did not find (arm4's
            # horizontal line on 4 seeds of 20, one segment each, 1.16 from a region of 1).
            longer = replace(params, episodes=params.episodes * LONGER_SEARCH)
            counted = self.done_segments  # the progress of the figure's first chain: this is not more of the job
            again, more, _ = yield from self._chain(corridor.world, longer, start, corridor.goals, where + ("longer",))
            self.done_segments = counted
            reused += more
            tries.append(again)
        return Chained(min([best] + tries, key=_misses), reused, backtracks)

    def _resolved_corridor(self, figure: Figure, vertices: np.ndarray, state: int, include: bool = True):
        """The corridor of ``figure`` around a reference path solved again from ``state``'s pose: the
        IK pulled toward that one pose all along, so the arm keeps the configuration the hand is in
        (the coarse pass may change configuration within a short stroke: a comma's reference swept
        shYaw by 30 degrees over 4 units), with ``state`` in it unless ``include`` is False (a pose in
        front of the board, that lands on it); None over the corridor budget."""
        pose = np.asarray(self.world.pose(state), dtype=float)
        anchors = np.repeat(pose[None], len(figure.points), axis=0)
        try:
            corridor = build_corridor(self.world, figure, vertices, anchors, self.params)
        except CorridorBudgetError:
            return None
        return corridor.including(state) if include else corridor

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
        (`fine.figure_reference`): (anchors, reference).  Where the reference cannot follow the
        figure in the coarse pass's configuration (`fine.RESEED_EXCESS` beyond the reach), the
        coarse pass is learned again from other starts in other configurations
        (`fine.start_candidates`), up to `fine.MAX_RESEEDS` times; the best reference is kept."""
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
