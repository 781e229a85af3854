"""Corridors: the grid states around a joint-space path, searched until they join a start to its goals.

Every method that learns in a corridor (a figure's `fine` corridor, a pen-up move and a landing of
the writing job, a limb's reach) does the same thing: take the grid poses within some width of a
path, keep those whose tip meets the task's rule, make every other state a wall, and check that
the goals are reachable from the start by one-joint moves (the learner cannot leave the start's
component).  When they are not, the next, looser attempt is tried.  `connected_corridor` is that
search, once: it returns the corridor of the first attempt that connects, or the last one with
where and why it stayed disconnected, so the record and the terminal can say it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, NamedTuple, Sequence

import numpy as np

from .kinematics import jacobian, solve_ik
from .world import GridWorld

REACH_WIDTHS = (1, 2, 3)  # grid steps per joint around a reach's joint-space line, tried in turn
REACH_POSTURE_WEIGHT = 1.5  # as `fine`'s: a reach's reward less this per degree from the IK pose


def filled(poses: np.ndarray, steps: np.ndarray) -> np.ndarray:
    """The path with poses added so consecutive ones are at most half a grid step apart per joint:
    near full extension a small move of the hand is a large move of the elbow."""
    gaps = np.ceil(np.abs(np.diff(poses, axis=0) / steps).max(axis=1) * 2).astype(int).clip(1)
    parts = [poses[k] + np.linspace(0, 1, g, endpoint=False)[:, None] * (poses[k + 1] - poses[k])
             for k, g in enumerate(gaps)]
    return np.concatenate(parts + [poses[-1:]])


def box_states(world: GridWorld, path: np.ndarray, width) -> np.ndarray:
    """The grid states within ``width`` steps (one number, or one per joint) of the path's poses
    (the cell's corners and ``width - 1`` beyond), unique."""
    lo = world.rig.lows
    steps = world.rig.steps
    jn = path.shape[1]
    widths = np.broadcast_to(np.asarray(width, dtype=int), (jn,))
    offsets = np.stack(np.meshgrid(*[np.arange(-w + 1, w + 1) for w in widths], indexing="ij"), -1).reshape(-1, jn)
    # A path filled at half a grid step has several poses in most cells: each cell's box once.
    base = np.unique(np.floor((path - lo) / steps).astype(np.int64), axis=0)
    counts = np.array(world.shape)
    states = []
    # Bounded temporaries: at most 512 path poses, and about a million coordinates (a box of
    # (2 width)^J offsets is 256 on arm4 but 16,384 on a chain of seven joints).
    rows = max(1, min(512, (1 << 20) // len(offsets)))
    for begin in range(0, len(base), rows):
        coords = (base[begin:begin + rows, None, :] + offsets[None]).reshape(-1, jn)
        coords = coords[np.all((coords >= 0) & (coords < counts), axis=1)]
        states.append(np.unique(coords @ np.array(world.strides, dtype=np.int64)))
    return np.unique(np.concatenate(states))


def tip_moves(rig, poses: np.ndarray) -> np.ndarray:
    """How far one grid step of each joint moves the tip at most along ``poses`` (J,), in units."""
    _hands, jac = jacobian(rig, poses)
    return np.linalg.norm(jac, axis=1).max(axis=0) * rig.steps


def component(world: GridWorld, allowed: np.ndarray, start: int) -> np.ndarray:
    """The allowed states (sorted, unique) reachable from ``start`` by one-joint moves,
    breadth first over whole frontiers at once."""
    deltas = np.array(world.action_delta, dtype=np.int64)
    joints, directions = np.array(world.action_joint), np.array(world.action_direction)
    strides, shape = np.array(world.strides, dtype=np.int64), np.array(world.shape, dtype=np.int64)
    seen = np.zeros(len(allowed), dtype=bool)
    seen[np.searchsorted(allowed, start)] = True
    frontier = np.array([start], dtype=np.int64)
    while frontier.size:
        moved = (frontier[:, None] // strides[joints][None] % shape[joints][None]) + directions[None]
        inside = (moved >= 0) & (moved < shape[joints][None])
        candidates = (frontier[:, None] + deltas[None])[inside]
        index = np.clip(np.searchsorted(allowed, candidates), 0, len(allowed) - 1)
        fresh = np.unique(index[(allowed[index] == candidates) & ~seen[index]])
        seen[fresh] = True
        frontier = allowed[fresh]
    return allowed[seen]


@dataclass(frozen=True)
class Region:
    """A place the corridor must join to its start: the states whose hand is within ``radius`` of
    ``point``, or, with ``state``, that one state (a landing ends on the next stroke's first pose)."""

    point: tuple
    radius: float
    state: int | None = None
    name: str = "goal"


@dataclass(frozen=True)
class Attempt:
    """One try of a search: the corridor's states (the start and ``keep`` are added to them), and
    what the try was, for the message when none connects."""

    states: np.ndarray
    label: str
    keep: tuple = ()


@dataclass
class CorridorSearch:
    """What a search ended with: the corridor of the first attempt that connected, or of the last
    one tried, and, when not connected, the first region its start's component does not reach."""

    world: GridWorld
    states: np.ndarray  # the corridor's states, sorted
    hands: np.ndarray  # their hands, (N, 3)
    start: int
    regions: tuple
    attempts: int
    label: str
    broken: int | None = None  # the index of the first region not joined, or None
    gap: float | None = None  # how near the start's component comes to that region's point
    stopped: str | None = None  # why no looser attempt was tried (a budget), if that is why it ended
    joined: np.ndarray | None = None  # per state of ``states``, whether the start's component holds it

    @property
    def connected(self) -> bool:
        return self.broken is None

    @property
    def reason(self) -> str | None:
        """Why the corridor does not join its start to every region (None when it does)."""
        if self.broken is None:
            return None
        region = self.regions[self.broken]
        where = ", ".join(f"{c:.1f}" for c in region.point)
        wanted = "its pose" if region.state is not None else f"within {region.radius:.2f}"
        return (f"the corridor does not join the start to {region.name} at ({where}) ({wanted}): the nearest "
                f"pose connected to the start has its hand {self.gap:.2f} units away, after {self.attempts} "
                f"attempt{'s' if self.attempts != 1 else ''} (the last: {self.label})"
                + (f"; no wider one was tried: {self.stopped}" if self.stopped else ""))


def _first_unjoined(states: np.ndarray, hands: np.ndarray, joined: np.ndarray,
                    regions: Sequence[Region]) -> tuple[int | None, float | None]:
    for index, region in enumerate(regions):
        distances = np.linalg.norm(hands - np.asarray(region.point, dtype=float), axis=1)
        if region.state is not None:
            if joined[np.searchsorted(states, region.state)]:
                continue
        elif np.any(joined & (distances <= region.radius)):
            continue
        gap = float(distances[joined].min()) if joined.any() else float("inf")
        return index, gap
    return None, None


def connected_corridor(world: GridWorld, attempt: Callable[[int, "CorridorSearch | None"], "Attempt | str | None"],
                       start: int | Callable[[np.ndarray, np.ndarray], int],
                       regions: Sequence[Region] | Callable[[np.ndarray, np.ndarray], Sequence[Region]]
                       ) -> CorridorSearch:
    """Try ``attempt(number, last search)`` for corridors on ``world``'s grid until one joins
    ``start`` to every region in order, or ``attempt`` returns None; the search it ended with.

    ``start`` and ``regions`` may be functions of a corridor's (states, hands) where they depend
    on it (a figure starts at the corridor's pose nearest its first vertex).  ``attempt`` may
    return a text instead of None: why it tries no more (the search's ``stopped``)."""
    found: CorridorSearch | None = None
    number = 0
    while True:
        trial = attempt(number, found)
        if trial is None or isinstance(trial, str):
            if found is None:
                raise ValueError("a corridor search needs at least one attempt")
            found.stopped = trial
            return found
        number += 1
        states = np.asarray(trial.states, dtype=np.int64)
        fixed = [start] if not callable(start) else []
        if fixed or trial.keep:
            states = np.union1d(states, np.array(fixed + list(trial.keep), dtype=np.int64))
        hands = world.hands_of(states)
        first = start(states, hands) if callable(start) else int(start)
        corridor = world.restricted(states, hands)
        targets = tuple(regions(states, hands) if callable(regions) else regions)
        joined = np.isin(states, component(corridor, states, first))
        broken, gap = _first_unjoined(states, hands, joined, targets)
        found = CorridorSearch(corridor, states, hands, first, targets, number, trial.label, broken, gap,
                               joined=joined)
        if broken is None:
            return found


def attempts_of(tries: Sequence, make: Callable[..., "Attempt"]) -> Callable[[int, "CorridorSearch | None"], "Attempt | None"]:
    """An ``attempt`` function for `connected_corridor` that makes ``make(*tries[number])`` in turn."""
    def attempt(number: int, _last: CorridorSearch | None) -> Attempt | None:
        return make(*tries[number]) if number < len(tries) else None
    return attempt


class ReachCorridor(NamedTuple):
    """A reach's corridor (`reach_corridor`): the search, the IK pose that puts the hand on the goal
    (degrees, (J,)) and how far that pose's hand is from the goal."""

    search: CorridorSearch
    pose: np.ndarray
    left: float


def reach_corridor(world: GridWorld, start_state: int, target: Sequence[float], radius: float) -> ReachCorridor:
    """The corridor of a reach from ``start_state`` to within ``radius`` of ``target``: IK puts the
    hand on the target from the start pose, pulled toward it (a redundant arm keeps its posture), and
    the corridor is the grid poses within `REACH_WIDTHS` steps per joint of the joint-space line
    between the two poses, the first width that joins the start to the goal region."""
    first = np.asarray(world.pose(start_state), dtype=float)
    goal = np.asarray(target, dtype=float)
    pose, left = solve_ik(world.rig, goal[None], first[None], posture=first[None])
    path = filled(np.vstack([first, pose]), world.rig.steps)
    search = connected_corridor(world, attempts_of([(w,) for w in REACH_WIDTHS], lambda width: Attempt(
        box_states(world, path, width), f"{width} grid steps per joint")), int(start_state),
        [Region(tuple(goal.tolist()), float(radius), name="the goal")])
    return ReachCorridor(search, pose[0], float(left[0]))


def nearest_pose_in_region(search: CorridorSearch, point: Sequence[float], radius: float,
                           pose: np.ndarray) -> np.ndarray | None:
    """Of the poses of a search's corridor joined to its start whose hand is within ``radius`` of
    ``point``, the one nearest ``pose`` (summed degrees); None when there is none."""
    inside = search.joined & (np.linalg.norm(search.hands - np.asarray(point, dtype=float), axis=1) <= radius)
    if not inside.any():
        return None
    poses = search.world.poses_of(search.states[inside])
    return poses[int(np.argmin(np.abs(poses - pose).sum(axis=1)))]
