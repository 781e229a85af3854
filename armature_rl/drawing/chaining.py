"""How a learning job chains a figure's segments: each vertex learned from where the last segment
ended, with backtracks past a dead end, and under the corridor method the fallbacks inside the
corridor (other starts, a longer search).  `SegmentChaining` is `job.LearningJob`'s base: it reads
the job's world, parameters, seed, cache and episode counters.
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Sequence

import numpy as np

from .figures import Figure
from .fine import CorridorBudgetError, build_corridor
from .reference import tracking_starts
from .tasks import Chained
from ..core.kinematics import solve_ik
from ..core.params import LearningParams
from ..core.segments import NEAR_OPTIMUM_SEARCH, SegmentResult, learn_near_optimum_steps, learn_segment_steps
from ..core.world import GridWorld, Goal

# A figure's chain that still misses a vertex after its second ways is learned once more in its
# corridor with this many times the episodes per segment (`SegmentChaining._chain_corridor`).
LONGER_SEARCH = 4


def _misses(chain: list) -> tuple:
    """How far a chain of segments is from done: its unreached segments, then its worst error."""
    return sum(not s.reached for s in chain), max((s.error for s in chain), default=0.0)


class SegmentChaining:
    """The segment-chaining steps of `job.LearningJob` (generators it runs in slices)."""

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
        (`reference.tracking_starts`) instead of backtracking: the segments before it are learned again with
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
