"""Tasks with more than one limb (the thesis's future work, sec. 7.2.1): each limb its own chain and
world, learning its own reach task (sec. 5.3), the results put on one timeline so that the limbs
arrive together.

A clap: both hands to one point in front of the chest.  Each arm learns to reach the point from its
start pose with the same Q-learning; on the timeline the arm with fewer actions starts later by the
difference, so both hands are at the point on the same frame.

A human arm of 6 or 7 degrees of freedom on a 10 degree grid is a world of millions of states
where the distance alone has plateaus and dead ends (a T-posed arm must first swing down and
forward), so, as `fine`'s corridor does for figures, the reach is learned in a corridor: IK puts the
hand on the point from the start pose (pulled toward it), the corridor is the grid poses within a
few steps per joint of the joint-space line between the two poses, and the reward adds the
degrees from the IK pose (the posture term, a departure from the thesis's reward).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import NamedTuple, Sequence

import time

import numpy as np

from ..common.errors import ArmatureRLError
from ..core.corridor import REACH_POSTURE_WEIGHT, reach_corridor
from ..drawing.job import LearningJob, reach_task
from ..drawing.tasks import FigureResult
from ..core.params import LearningParams, load_params
from ..files.records import FigureRecord, figure_record
from ..core.rig import Rig
from ..core.segments import drain, learn_segment_steps
from ..core.world import Goal, GridWorld



class Limb(NamedTuple):
    """A limb to learn a reach for: its name (its record's figure name), its rig, its start pose
    (degrees) and its goal (x, y, z) in its rig's task frame."""

    name: str
    rig: Rig
    start: Sequence[float]
    goal: Sequence[float]


@dataclass
class LimbResult:
    """One limb's learned reach: its record (the figure named after the limb) and whether it got there."""

    name: str
    record: dict
    reached: bool


def reach_params(params: LearningParams, extra: Sequence = ()) -> LearningParams:
    """Learning settings for a limb's reach: with the corridor method (which follows a figure on a
    board) its coarse pass's settings on its grid, as the panel's reach; the goal region is the
    tolerance around the point (no slack: a clap needs the hands together, not the grid's best)."""
    if params.method == "corridor":
        params = replace(load_params(params.coarse_preset, extra), grid_step=params.coarse_step)
    return replace(params, slack=None).validate()


def corridor_reach(world: GridWorld, start: Sequence[float], goal: Sequence[float], params: LearningParams,
                   seed: int = 0) -> FigureResult:
    """Learn the reach from the grid pose ``start`` to ``goal`` in a corridor (see the module); refused
    when no pose within the joint limits puts the hand within the tolerance of the goal."""
    rig = world.rig
    task = reach_task(world, start, goal)
    start_state = world.rig.state_of_pose(start)
    target = np.asarray(goal, dtype=float)
    began = time.perf_counter()
    reach = reach_corridor(world, start_state, target, params.tolerance)
    if reach.left > params.tolerance:
        raise ArmatureRLError(f"the goal ({', '.join(f'{c:.1f}' for c in target)}) is out of reach of rig "
                              f"{rig.id!r}: the nearest the hand comes is {reach.left:.1f} units, over the tolerance "
                              f"{params.tolerance:g}")
    search, pose = reach.search, reach.pose
    corridor = search.world
    goal_region = Goal(corridor, target, params, radius=params.tolerance, posture=(pose, REACH_POSTURE_WEIGHT))
    segment = drain(learn_segment_steps(corridor, start_state, goal_region, params, seed))
    limits = [0.0, reach.left]
    return FigureResult(task.figure, np.asarray(task.goals, dtype=float), params, seed, start_state, [segment],
                        limits, time.perf_counter() - began, limits_source="corridor",
                        corridor_states=len(search.states), corridor_note=search.reason)


class CorridorReachJob(LearningJob):
    """One reach learned by `corridor_reach`, as a `LearningJob` the panel's session advances (its
    progress and results as any job's; the reach is one slice: it takes a fraction of a second)."""

    def __init__(self, world: GridWorld, start: Sequence[float], goal: Sequence[float], params: LearningParams,
                 seed: int = 0):
        params = replace(params, method="direct").validate()
        super().__init__(world, [reach_task(world, start, goal)], params, seed)
        # Learned now: a goal out of reach is refused before the session starts, like a figure's.
        self._result = corridor_reach(world, start, goal, params, seed)

    def _run(self):
        task = self.tasks[0]
        self.current_figure = task.figure.name
        self.started.append(task.figure.name)
        self.results.append(self._result)
        self.done_segments = self.total_segments
        yield


def learn_reaches(limbs: Sequence[Limb], params: LearningParams, seed: int = 0) -> list[LimbResult]:
    """Each limb learns its reach
    (`corridor_reach`); the limbs in order, each with its own seed (``seed`` + its index)."""
    results = []
    for index, (name, rig, start, goal) in enumerate(limbs):
        result = corridor_reach(GridWorld(rig), start, goal, params, seed + index)
        record = FigureRecord(figure_record(result, rig)).renamed(name).data
        results.append(LimbResult(name, record, bool(result.complete)))
    return results


def arrival_starts(action_counts: Sequence[int], frames_per_action: int, start_frame: int) -> tuple[list[int], int]:
    """Start frames that make every limb's last action end on the same frame, at a fixed number of
    frames per action: (each limb's start frame, the frame they arrive on)."""
    longest = max(action_counts) if action_counts else 0
    starts = [start_frame + frames_per_action * (longest - count) for count in action_counts]
    return starts, start_frame + frames_per_action * longest
