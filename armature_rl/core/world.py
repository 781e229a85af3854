"""The finite MDP of a rig (thesis step 4): states, moves, goal and reward.

States are the joint-grid poses' row-major indices; actions follow the digit
rule of `actions.action_move`.  A move past a joint's limit leaves the arm
where it is: the action is still taken and rewarded like any other, so the
learner sees the wall instead of the action vanishing (documented in
docs/thesis.md).  A world may also have walls inside the grid (``allowed``, a set of
states: a corridor): a move into any other state is a wall, as a limit is.

Nothing is made over the whole grid, so the cost grows with the states the
learner visits, not with the grid: next states are computed from a state's
coordinates, hands are computed the first time a state of a block of
`tile_steps` grid steps per joint is needed (one batched forward-kinematics
call per block of at most `TILE_STATES` poses, kept for the world's life), and
a `Goal`'s distances, rewards and terminal flags are computed per block on
first use and entered per state.  The results are the same numbers as tables
over the whole grid would hold, bit for bit.

The learner and the planner walk the states they enter by compact ids
(`StateIndex`): dense arrays and lists indexed by id, grown a block at a
time, so a step is indexing, not a dictionary lookup and a Python call.
"""

from __future__ import annotations

import math
from array import array
from typing import Sequence

import numpy as np

from . import kinematics
from .actions import action_move
from .params import LearningParams
from .rig import Rig
from .state_tables import GoalTables, StateIndex, block_index

TILE = 4  # grid steps per joint in one block of hands (4^4 = 256 poses per FK call on arm4)
TILE_STATES = 256  # at most this many poses in one block: fewer steps per joint on a longer chain
HANDS_CHUNK = 1 << 16  # poses per FK call of `GridWorld.hands_of` (a fine corridor on arm7: 770,000)
PREFIX_KINEMATICS_MIN = 256  # states from which a chain's `hands_of` shares the bones' products (`Chain.prefix_kinematics`)
MOVES_CHUNK = 1 << 16  # states per pass of `GridWorld.corridor_moves`


def tile_steps(joints: int) -> int:
    """Grid steps per joint in one block: `TILE`, or fewer where TILE^joints would pass
    `TILE_STATES` (4 on arm2 and arm4, 3 on five joints, 2 on six to eight, then 1)."""
    steps = TILE
    while steps > 1 and steps ** joints > TILE_STATES:
        steps -= 1
    return steps


class GridWorld:
    """A rig's grid MDP with its lazily built caches; ``allowed`` None means no inner walls."""

    def __init__(self, rig: Rig, allowed: set | None = None, _caches: tuple | None = None):
        self.rig = rig
        self.shape = rig.shape
        self.state_count = rig.state_count
        self.action_count = rig.action_count
        self.strides = rig.strides()
        self.allowed = allowed
        # Per action: which joint, which way, and the change of state index.
        moves = [action_move(a) for a in range(self.action_count)]
        self.action_joint = tuple(joint for joint, _ in moves)
        self.action_direction = tuple(direction for _, direction in moves)
        self.action_delta = tuple(d * self.strides[j] for j, d in zip(self.action_joint, self.action_direction))
        self._moves = tuple(zip(self.action_joint, self.action_direction, self.action_delta))
        self._lo, self._steps = rig.lows, rig.steps
        self.tile_steps = tile_steps(len(self.shape))
        tiles = [math.ceil(count / self.tile_steps) for count in self.shape]
        self._tile_strides = tuple(math.prod(tiles[k + 1:]) for k in range(len(tiles)))
        self._locating = tuple(zip(self.strides, self.shape, self._tile_strides))
        # A block's grid coordinates are its first corner plus these, in state order.
        self._tile_size = self.tile_steps ** len(self.shape)
        self._tile_offsets = np.stack([g.ravel() for g in np.meshgrid(
            *[np.arange(self.tile_steps)] * len(self.shape), indexing="ij")], axis=1).astype(np.int64)
        self._shape_array = np.array(self.shape, dtype=np.int64)
        self._strides_array = np.array(self.strides, dtype=np.int64)
        # Shared with `restricted` views: hands do not depend on the walls.
        self._tiles, self._limits = _caches if _caches is not None else ({}, {})
        # A* results (`planner.shortest_path`) by start, goal and budget: they depend on the walls.
        self.optima: dict = {}
        self._index: StateIndex | None = None
        # A world with walls made by `restricted`: its states (ascending) and their hands, and the
        # moves between them as one table (`corridor_moves`), made when first asked for.
        self.corridor: tuple | None = None
        self._corridor_moves: tuple | None = None
        self._other_grids: dict[float, GridWorld] = {}
        self._axes: dict[tuple[int, int], np.ndarray] = {}  # (joint, grid index) -> a block's angles

    @property
    def index(self) -> "StateIndex":
        """The compact ids of the states the learner has entered (made on first use)."""
        if self._index is None:
            self._index = StateIndex(self)
        return self._index

    def on_grid(self, step: float) -> "GridWorld":
        """The world of the same rig on a grid of ``step`` degrees, made once per step: the corridor
        method's coarse grid, on which a user's chain's figures are placed and the job then checks the
        same vertices, so its grid limits (an IK search per point on a chain of six joints, about
        2 s for the thesis's alphabet) are worked out once and its blocks of hands shared.  Always
        a world of its own, even at the world's own step: the learners' ids (`index`) are per world."""
        found = self._other_grids.get(float(step))
        if found is None:
            found = self._other_grids[float(step)] = GridWorld(self.rig.with_step(step))
        return found

    def restricted(self, allowed: Sequence[int], hands: np.ndarray) -> "GridWorld":
        """The same grid with every state outside ``allowed`` a wall; ``hands`` (N, 3) are
        the allowed states' hands, kept in blocks of their own (only allowed states are entered)."""
        states = np.asarray(allowed, dtype=np.int64)
        coords = np.stack(np.unravel_index(states, self.shape), axis=1)
        keys = (coords // self.tile_steps) @ np.array(self._tile_strides, dtype=np.int64)
        order = np.lexsort((states, keys))  # by block, each block's states in ascending order
        keys, states, hands = keys[order], states[order], np.asarray(hands)[order]
        bounds = np.flatnonzero(np.diff(keys)) + 1
        tiles = {int(block_keys[0]): (block_states, block_hands) for block_keys, block_states, block_hands
                 in zip(np.split(keys, bounds), np.split(states, bounds), np.split(hands, bounds))}
        world = GridWorld(self.rig, set(states.tolist()), (tiles, self._limits))
        ascending = np.argsort(states, kind="stable")
        world.corridor = (states[ascending], hands[ascending])
        return world

    def corridor_moves(self) -> tuple:
        """A world from `restricted`: (its states ascending as an array('q'), each state's next index
        under every action as one array('i') of states x actions, a wall or a limit its own index),
        made once: the planner's moves on a corridor of narrow blocks, where `neighbours` in Python
        cost most of a search (a 6-DOF arm's "H": 816 of 1,175 s)."""
        if self._corridor_moves is None:
            states = self.corridor[0]
            joints = np.array(self.action_joint)
            directions = np.array(self.action_direction)
            deltas = np.array(self.action_delta, dtype=np.int64)
            strides = np.array(self.strides, dtype=np.int64)[joints]
            counts = np.array(self.shape, dtype=np.int64)[joints]
            table = array("i")
            for begin in range(0, len(states), MOVES_CHUNK):  # bounded temporaries on a large corridor
                part = states[begin:begin + MOVES_CHUNK, None]
                moved = part // strides % counts + directions
                targets = part + deltas
                at = np.minimum(np.searchsorted(states, targets), len(states) - 1)
                ok = (moved >= 0) & (moved < counts) & (states[at] == targets)
                own = np.arange(begin, begin + len(part))[:, None]
                table.frombytes(np.where(ok, at, own).astype(np.intc).tobytes())
            self._corridor_moves = (array("q", states.tobytes()), table)
        return self._corridor_moves

    # -- grid arithmetic ----------------------------------------------------
    def coordinates(self, state: int) -> list[int]:
        """The grid index of each joint at ``state`` (a list `step` changes in place)."""
        return [(int(state) // stride) % count for stride, count in zip(self.strides, self.shape)]

    def pose(self, state: int) -> tuple[float, ...]:
        return tuple(float(v) for v in self._lo + self._steps * np.array(self.coordinates(state)))

    def poses_of(self, states: Sequence[int]) -> np.ndarray:
        """The poses (N, J) of any states, in degrees."""
        states = np.asarray(states, dtype=np.int64)
        coordinates = np.stack(np.unravel_index(states, self.shape), axis=1) if states.size else \
            np.zeros((0, len(self.shape)))
        return self._lo + self._steps * coordinates

    def step(self, state: int, coordinates: list[int], action: int) -> int:
        """Apply one action in place on ``coordinates``; returns the new state."""
        joint = self.action_joint[action]
        moved = coordinates[joint] + self.action_direction[action]
        if 0 <= moved < self.shape[joint]:
            new = state + self.action_delta[action]
            if self.allowed is None or new in self.allowed:
                coordinates[joint] = moved
                return new
        return state

    def neighbours(self, state: int) -> list[int]:
        """The next state under every action (`step` of each, without a copy of the coordinates per
        action: the whole-grid A* on a chain of seven joints calls this for every state it expands)."""
        coordinates = self.coordinates(state)
        allowed, shape = self.allowed, self.shape
        found = []
        for joint, direction, delta in self._moves:
            new = state
            if 0 <= coordinates[joint] + direction < shape[joint]:
                new = state + delta
                if allowed is not None and new not in allowed:
                    new = state
            found.append(new)
        return found

    # -- hands, per block -----------------------------------------------------
    def tile(self, state: int) -> tuple[np.ndarray, np.ndarray]:
        """The states of the block holding ``state`` (ascending, int64) and their hands (T, 3),
        computed once."""
        return self.block(state)[1:]

    def block(self, state: int) -> tuple[int, np.ndarray, np.ndarray]:
        """`tile` with the block's key (its number among the blocks)."""
        return self.locate(state)[:3]

    def locate(self, state: int) -> tuple[int, np.ndarray, np.ndarray, int]:
        """`block` with where ``state`` is among the block's states: in a whole block (every state
        of its cube, in ascending order, which is the order of its offsets) by arithmetic, else by
        search (`block_index`; KeyError for a wall).  A learner on a chain of seven joints meets a new
        state every step or two, and the search cost a tenth of its time."""
        size = self.tile_steps
        key = index = 0
        state = int(state)
        for stride, count, tile_stride in self._locating:  # the block's key and the place in it at once
            block, within = divmod(state // stride % count, size)
            key += block * tile_stride
            index = index * size + within
        found = self._tiles.get(key)
        if found is None:
            coordinates = self.coordinates(state)
            corner = [(c // size) * size for c in coordinates]
            grid = np.array(corner, dtype=np.int64) + self._tile_offsets
            if any(c + size > count for c, count in zip(corner, self.shape)):  # a block cut by the grid's end
                grid = grid[(grid < self._shape_array).all(axis=1)]
            states = grid @ self._strides_array
            found = self._tiles[key] = (states, self._block_hands(corner, grid))
        states = found[0]
        if len(states) != self._tile_size:
            index = block_index(states, state)
        return key, states, found[1], index

    def _block_hands(self, corner: list, grid: np.ndarray) -> np.ndarray:
        """The hands of a block's grid coordinates (in state order) starting at ``corner``: for a chain,
        by its per-bone products (`chain.Chain.grid_kinematics`, the same numbers; a learner on seven
        joints enters a block every few steps and its forward kinematics was a third of its time)."""
        chain = self.rig.chain
        if chain is not None:
            axes = [self._axis_values(j, c) for j, c in enumerate(corner)]
            hands = chain.grid_kinematics(axes)
            if hands is not None:
                return hands
        return self.rig.forward_kinematics(self._lo + self._steps * grid)

    def _axis_values(self, joint: int, corner: int) -> np.ndarray:
        """A block's angles of ``joint`` from grid index ``corner`` on (kept: the learner enters many
        blocks that share them)."""
        found = self._axes.get((joint, corner))
        if found is None:
            values = np.arange(corner, min(corner + self.tile_steps, self.shape[joint]), dtype=np.int64)
            found = self._axes[(joint, corner)] = self._lo[joint] + self._steps[joint] * values
        return found

    def hand(self, state: int) -> tuple[float, float, float]:
        """The hand at ``state`` in the thesis frame."""
        _key, _states, hands, index = self.locate(state)
        return tuple(hands[index].tolist())

    def hands_of(self, states: Sequence[int]) -> np.ndarray:
        """Hands (N, 3) of any states, in FK calls of at most `HANDS_CHUNK` poses (not kept: for
        corridors and checks; a chain's FK holds a few 3x3 matrices per pose while it runs)."""
        states = np.asarray(states, dtype=np.int64)
        if states.size > HANDS_CHUNK:
            return np.concatenate([self.hands_of(states[begin:begin + HANDS_CHUNK])
                                   for begin in range(0, states.size, HANDS_CHUNK)])
        poses = self.poses_of(states)
        chain = self.rig.chain
        if chain is not None and states.size >= PREFIX_KINEMATICS_MIN and chain.prefix_joints is not None:
            # A state's leading digits are its joints up to a bone: the bones' shared products are made once.
            prefixes = [states // self.strides[joint] if joint >= 0 else np.zeros_like(states)
                        for joint in chain.prefix_joints]
            return chain.prefix_kinematics(poses, prefixes)
        return self.rig.forward_kinematics(poses)

    @property
    def cached_states(self) -> int:
        """How many states' hands are kept (the memory that grows with the states visited)."""
        return sum(len(states) for states, _ in self._tiles.values())

    def max_hand_move(self) -> float:
        """An upper bound of how far one action moves the hand: per joint, the
        hand's distance from the joint's axis (at most the links after it)
        times the step in radians, the largest over the joints."""
        return max(sum(math.hypot(link.a, link.d) for link in self.rig.dh[k:]) * math.radians(joint.step)
                   for k, joint in enumerate(self.rig.joints))

    # -- grid limits ------------------------------------------------------------
    @property
    def limits_estimated(self) -> bool:
        """Whether `grid_limits` estimates (a fine grid) instead of searching every pose."""
        return self.state_count > kinematics.EXACT_LIMIT_STATES

    def grid_limits(self, points: Sequence[Sequence[float]]) -> tuple[list[int], list[float]]:
        """The nearest grid state of each point and its hand's distance (see `kinematics`);
        exact on grids up to `kinematics.EXACT_LIMIT_STATES` states, else an estimate."""
        points = [tuple(float(c) for c in p) for p in points]
        missing = [p for p in dict.fromkeys(points) if p not in self._limits]
        if missing:
            if self.limits_estimated:
                coords, distances = kinematics.estimate_grid_limits(self.rig, missing)
                states = (coords @ np.array(self.strides, dtype=np.int64)).tolist()
            else:
                states, distances = kinematics.exact_grid_limits(self.rig, missing)
                states = states.tolist()
            self._limits.update(zip(missing, zip(states, distances.tolist())))
        found = [self._limits[p] for p in points]
        return [s for s, _ in found], [d for _, d in found]

    def nearest_state(self, point: Sequence[float]) -> tuple[int, float]:
        """The grid pose whose hand is closest to ``point`` (see `grid_limits`), and that distance."""
        states, distances = self.grid_limits([point])
        return states[0], distances[0]




class Goal:
    """A point for the hand, its goal region and the reward of reaching it.

    The region is the states whose hand is within ``radius`` of ``point``:
    the tolerance, or with a slack, min(tolerance, grid limit + slack), the
    grid limit being the nearest any grid pose's hand comes to the point (a
    caller may give the radius itself).  Entering a state at distance d is
    rewarded -d, plus ``goal_reward`` when the state is in the region, which
    ends the episode (terminal).  With a ``posture`` (reference pose,
    weight) the reward is -(d + weight * the L1 distance in degrees of the
    pose from the reference) instead: a departure from the thesis's reward
    that the `corridor` method uses (see `fine`).

    ``distance`` and ``rewards`` map states to numbers and ``terminal`` is
    the set of states in the region, computed a block of states at a time on
    first use (`fill`; a lookup of ``distance`` fills itself) and entered for
    the whole block at once, or, on a world of narrow blocks (a chain of many
    joints, where the learner meets a new block every few steps and uses few
    of its states: `EAGER_TILE_STEPS`), kept per block as arrays and entered
    a state at a time when it is asked for.  The learner and the planner read
    the same numbers by the world's `StateIndex` ids instead (`GoalTables.fill_id`).
    """

    def __init__(self, world: GridWorld, point: Sequence[float], params: LearningParams,
                 radius: float | None = None, posture: tuple[Sequence[float], float] | None = None):
        self.world = world
        self.point = tuple(float(g) for g in point)
        self.grid_limit = world.nearest_state(self.point)[1] if radius is None else None
        tolerance = float(params.tolerance)
        if radius is None:
            radius = tolerance if params.slack is None else min(tolerance, self.grid_limit + params.slack)
        self.radius = float(radius)
        self.goal_reward = float(params.goal_reward)
        self.posture = None if posture is None or not posture[1] else \
            (np.asarray(posture[0], dtype=float), float(posture[1]))
        self.distance = GoalTables(self)
        self.rewards, self.terminal, self.fill = self.distance.rewards, self.distance.terminal, self.distance.fill

    def is_terminal(self, d):
        """Whether a hand at distance ``d`` (a number or an array) is in the goal region."""
        return d <= self.radius

    def reward(self, d, extra=0.0):
        """The reward of entering a state at distance ``d`` (a number or an array),
        ``extra`` its posture term."""
        return self.distance.reward(d, extra)

    def cost(self, state: int) -> float:
        """What staying at ``state`` costs per step: the distance (plus the posture term)."""
        d = self.distance[state]
        if self.posture is None:
            return d
        reference, weight = self.posture
        return d + weight * float(np.abs(np.asarray(self.world.pose(state)) - reference).sum())
