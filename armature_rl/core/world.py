"""The finite MDP of a rig (thesis step 4): states, moves, goal and reward.

States are the joint-grid poses' row-major indices; actions follow the digit
rule of `actions.action_move`.  A move past a joint's limit leaves the arm
where it is: the action is still taken and rewarded like any other, so the
learner sees the wall instead of the action vanishing (documented in the
README).  A world may also have walls inside the grid (``allowed``, a set of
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
from bisect import bisect_left, bisect_right
from typing import Sequence

import numpy as np

from . import kinematics
from .actions import action_move
from .params import LearningParams
from .rig import Rig

TILE = 4  # grid steps per joint in one block of hands (4^4 = 256 poses per FK call on arm4)
TILE_STATES = 256  # at most this many poses in one block: fewer steps per joint on a longer chain
# Blocks at least this many steps wide enter all their states' goal numbers at once (the learner
# uses a good share of them: 15 % on the 10 degree arm4 alphabet, where that is 1.5 times faster
# than state by state); narrower ones (2 steps on six to eight joints: 3.5 % used on arm7) enter
# each state's when it is asked for, which on arm7 holds a fifth of the memory.
EAGER_TILE_STEPS = 3
HANDS_CHUNK = 1 << 16  # poses per FK call of `GridWorld.hands_of` (a fine corridor on arm7: 770,000)
POSITIONAL_WIDE_MAX = 250_000  # a wide corridor's states up to which its ids are its positions (`StateIndex`)
PREFIX_KINEMATICS_MIN = 256  # states from which a chain's `hands_of` shares the bones' products (`Chain.prefix_kinematics`)
MOVES_CHUNK = 1 << 16  # states per pass of `GridWorld.corridor_moves`
# Corridor positions whose goal numbers are filled at once on a corridor of narrow blocks (about a
# block's worth, 2^6 on six joints, which cost as much for one state before).
FILL_RUN = 64


def tile_steps(joints: int) -> int:
    """Grid steps per joint in one block: `TILE`, or fewer where TILE^joints would pass
    `TILE_STATES` (4 on arm2 and arm4, 3 on five joints, 2 on six to eight, then 1)."""
    steps = TILE
    while steps > 1 and steps ** joints > TILE_STATES:
        steps -= 1
    return steps


def block_index(states: np.ndarray, state: int) -> int:
    """Where ``state`` is in a block's ascending states; KeyError when the block does not hold it
    (a wall of a world with walls)."""
    index = int(np.searchsorted(states, state))
    if index == len(states) or states[index] != state:
        raise KeyError(state)
    return index


def point_distances(x: np.ndarray, y: np.ndarray, z: np.ndarray, point) -> np.ndarray:
    """The distances of hands (their columns) to ``point``, in the column arithmetic the whole-grid
    tables used: every goal's numbers (the learner's, the planner's) agree bit for bit."""
    gx, gy, gz = point
    total = np.square(x - gx)
    total += np.square(y - gy)
    total += np.square(z - gz)
    return np.sqrt(total, out=total)


def point_distance(x: float, y: float, z: float, point) -> float:
    """`point_distances` of one hand in Python floats: the same operations in the same order, each
    correctly rounded as numpy's are, so the same number bit for bit (`math.hypot` is not)."""
    gx, gy, gz = point
    dx, dy, dz = x - gx, y - gy, z - gz
    total = dx * dx
    total += dy * dy
    total += dz * dz
    return math.sqrt(total)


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


class StateIndex:
    """Compact ids for the states a world's learners enter, and each id's next id under every action.

    The learner's step is then list and array indexing, not a dictionary lookup per step and a
    Python call (`GridWorld.step`): on a world of wide blocks (`EAGER_TILE_STEPS`) a block's
    states get consecutive ids the first time one of them is entered, and their moves inside the
    block are computed for the whole block at once; a move into another block (or, on narrow
    blocks, where each state gets its id alone, any move) is worked out the first time it is taken
    (`resolve`) and kept.  ``next_ids[id * action_count + action]`` is the next id, -1 where not
    yet worked out.  Ids cover the entered blocks only, so memory still grows with the states
    visited, not with the grid; on a corridor (`positional`) they are its positions, and memory grows
    with the corridor, which is bounded and already held.
    """

    def __init__(self, world: GridWorld):
        self.world = world
        self.wide = world.tile_steps >= EAGER_TILE_STEPS
        # On a corridor every state is known before learning and its moves are a table already
        # (`GridWorld.corridor_moves`, the planner's): the ids are the corridor's positions and the
        # moves that table, so a step never stops to work out a move (a 6-DOF arm's "HI" worked out
        # 2.45 million one at a time; arm4's HELLO WORLD entered its wide blocks one at a time), and
        # the goals' numbers are filled a run of positions at a time (`_Tables.fill_id`). Every
        # learner then holds rows for the whole corridor (about 33 bytes a state): a wide corridor
        # past `POSITIONAL_WIDE_MAX` states enters its blocks as the learner reaches them instead.
        self.positional = world.corridor is not None and (
            not self.wide or len(world.corridor[0]) <= POSITIONAL_WIDE_MAX)
        self.count = 0
        self.states = array("q")  # id -> state
        # A C int per move, half of an int64's memory; an id past 2^31 raises on storing, never wraps.
        self.next_ids = array("i")
        if self.positional:
            self.states, self.next_ids = world.corridor_moves()
            self.count = len(self.states)
        self.firsts: list[int] = []  # per entered block (wide) in id order: its first id, its key
        self.keys: list[int] = []
        self._first_of: dict = {}  # block key -> first id (wide); state -> id (narrow)
        # Per action (one column each): its joint, its direction, its change of state; the joint's count.
        self._actions = (np.array(world.action_joint), np.array(world.action_direction),
                         np.array(world.action_delta, dtype=np.int64))
        self._counts = np.array(world.shape, dtype=np.int64)[self._actions[0]]
        # Per action, how its move across a block's face changes the block key.
        self._key_steps = self._actions[1] * np.array(world._tile_strides, dtype=np.int64)[self._actions[0]]

    def id_of(self, state: int) -> int:
        """The id of ``state``, entering its block (or, on narrow blocks, the state) if new;
        KeyError for a state a world with walls does not allow."""
        world = self.world
        if self.positional:
            at = bisect_left(self.states, state)
            if at == self.count or self.states[at] != state:
                raise KeyError(state)
            return at
        if not self.wide:
            found = self._first_of.get(state)
            if found is None:
                if world.allowed is not None and state not in world.allowed:
                    raise KeyError(state)
                found = self._first_of[state] = self.count
                self.count += 1
                self.states.append(state)
                self.next_ids.extend([-1] * world.action_count)
            return found
        key, states, _hands = world.block(state)
        first = self._first_of.get(key)
        if first is None:
            first = self._enter(key, states)
        return first + block_index(states, state)

    def _enter(self, key: int, states: np.ndarray) -> int:
        """Ids for a block's states, and its states' moves into itself and into the blocks entered
        before it, whose moves back into it are filled in too (a move is undone by the action of the
        same joint the other way); `resolve` is left the moves into blocks not yet entered."""
        world = self.world
        count, action_count = len(states), world.action_count
        first = self._first_of[key] = self.count
        self.firsts.append(first)
        self.keys.append(key)
        self.count += count
        self.states.extend(states.tolist())
        own = np.arange(first, first + count, dtype=np.int64)
        joints, directions, deltas = self._actions
        size = world.tile_steps
        coordinates = np.stack(np.unravel_index(states, world.shape), axis=1)[:, joints]  # (T, A)
        moved = coordinates + directions
        inside = (moved >= 0) & (moved < self._counts)
        crossing = inside & (moved // size != coordinates // size)
        targets = states[:, None] + deltas
        table = np.broadcast_to(own[:, None], (count, action_count)).copy()  # past a limit the arm stays
        same = inside & ~crossing
        at = np.minimum(np.searchsorted(states, targets[same]), count - 1)
        # A block holds every state of its cube the world allows: one it lacks is a wall.
        table[same] = np.where(states[at] == targets[same], first + at, own[np.nonzero(same)[0]])
        rows, actions = np.nonzero(crossing)
        patch_at = patch_ids = None
        if len(rows):
            # The moves into the neighbouring blocks: at most one per action, so a few; the states
            # of those entered are pooled and every crossing move looked up in the pool at once.
            neighbours, which = np.unique(key + self._key_steps[actions], return_inverse=True)
            entered = np.zeros(len(neighbours), dtype=bool)
            walled = np.zeros(len(neighbours), dtype=bool)
            pool_states, pool_ids = [], []
            for number, other in enumerate(neighbours.tolist()):
                other_first = self._first_of.get(other)
                tile = world._tiles.get(other)
                if other_first is not None:
                    entered[number] = True
                    pool_states.append(tile[0])
                    pool_ids.append(np.arange(other_first, other_first + len(tile[0]), dtype=np.int64))
                else:  # a world with walls that holds no state of that block
                    walled[number] = world.allowed is not None and tile is None
            values = np.full(len(rows), -1, dtype=np.int64)  # not entered: worked out when first taken
            walls = walled[which]
            values[walls] = own[rows[walls]]
            if pool_states:
                pool, ids = np.concatenate(pool_states), np.concatenate(pool_ids)
                order = np.argsort(pool, kind="stable")
                pool, ids = pool[order], ids[order]
                wanted = targets[rows, actions]
                at = np.minimum(np.searchsorted(pool, wanted), len(pool) - 1)
                hit = pool[at] == wanted
                into = entered[which]
                # A block holds every state of its cube the world allows: one it lacks is a wall.
                values[into] = np.where(hit, ids[at], own[rows])[into]
                hit &= into
                # Action ^ 1 is the same joint the other way (`actions.action_move`): the move back.
                patch_at = ids[at[hit]] * action_count + (actions[hit] ^ 1)
                patch_ids = own[rows[hit]]
            table[rows, actions] = values
        self.next_ids.extend(table.ravel().tolist())
        if patch_at is not None and len(patch_at):
            view = np.frombuffer(self.next_ids, dtype=np.intc)
            view[patch_at] = patch_ids
            del view  # an array exporting its buffer cannot grow
        return first

    def resolve(self, ident: int, action: int) -> int:
        """The next id of ``ident`` under ``action``, worked out and kept (entering a block if new)."""
        world = self.world
        state = self.states[ident]
        joint = world.action_joint[action]
        moved = (state // world.strides[joint]) % world.shape[joint] + world.action_direction[action]
        found = ident
        if 0 <= moved < world.shape[joint]:
            target = state + world.action_delta[action]
            if world.allowed is None or target in world.allowed:
                found = self.id_of(target)
        self.next_ids[ident * world.action_count + action] = found
        if found != ident:
            # The move back (action ^ 1: the same joint the other way) leads here: kept too, so a
            # learner on narrow blocks stepping back does not stop to work it out.
            back = found * world.action_count + (action ^ 1)
            if self.next_ids[back] < 0:
                self.next_ids[back] = ident
        return found

    def block_of(self, ident: int) -> tuple[int, int, np.ndarray, np.ndarray]:
        """The key of the block holding ``ident`` (wide blocks), its first id, states and hands."""
        number = bisect_right(self.firsts, ident) - 1
        key = self.keys[number]
        states, hands = self.world._tiles[key]
        return key, self.firsts[number], states, hands

    def table(self, rows: list, visited: Sequence[int]) -> dict:
        """The rows by id of the ``visited`` ids as a dictionary by state, in that order."""
        states = self.states
        return {states[ident]: rows[ident] for ident in visited}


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
    the same numbers by the world's `StateIndex` ids instead (`_Tables.fill_id`).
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
        self.distance = _Tables(self)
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


class _Tables(dict):
    """A goal's state -> distance, with its rewards and terminal set, filled a state at a time
    from numbers made a block at a time.

    It holds what it needs, not the `Goal`, so no reference cycle keeps a
    finished goal's tables alive until the cyclic collector runs."""

    def __init__(self, goal: Goal):
        super().__init__()
        self.world, self.point, self.radius = goal.world, goal.point, goal.radius
        self.goal_reward, self.posture = goal.goal_reward, goal.posture
        self.rewards: dict = {}
        self.terminal: set = set()
        self._blocks: dict = {}  # block key -> (distances, rewards, in the region), arrays in the block's order
        # The learner's and the planner's view, by `StateIndex` id: a distance and a reward (None where
        # not yet filled) and a terminal flag.
        self.id_distances: list = []
        self.id_rewards: list = []
        self.id_terminal = bytearray()

    def reward(self, d, extra=0.0):
        if self.posture is None:
            return -d + self.goal_reward * (d <= self.radius)
        return -(d + extra) + self.goal_reward * (d <= self.radius)

    def __missing__(self, state: int) -> float:
        self.fill(state)
        # A wall of a world with walls is in no block: asking again would recurse without end.
        if not dict.__contains__(self, state):
            raise KeyError(state)
        return dict.__getitem__(self, state)

    def fill(self, state: int) -> None:
        """The distances, rewards and terminal flags of the block holding ``state`` (in a world with
        walls, of its allowed states: the others are never entered), or on narrow blocks those of
        ``state`` (KeyError for a state a world with walls does not allow)."""
        key, states, hands, index = self.world.locate(state)
        if self.world.tile_steps >= EAGER_TILE_STEPS:
            distances, rewards, inside = self._block_numbers(key, states, hands)
            listed = states.tolist()
            self.update(zip(listed, distances.tolist()))
            self.rewards.update(zip(listed, rewards.tolist()))
            if inside.any():
                self.terminal.update(s for s, t in zip(listed, inside.tolist()) if t)
            return
        distances, rewards, inside = self._block_numbers(key, states, hands)
        dict.__setitem__(self, state, distances.item(index))
        self.rewards[state] = rewards.item(index)
        if inside.item(index):
            self.terminal.add(state)

    def grow(self, count: int) -> None:
        """Room in the by-id numbers for ``count`` ids."""
        missing = count - len(self.id_rewards)
        if missing > 0:
            self.id_distances.extend([None] * missing)
            self.id_rewards.extend([None] * missing)
            self.id_terminal.extend(bytes(missing))

    def fill_id(self, index: StateIndex, ident: int) -> None:
        """The by-id reward and terminal flag of ``ident``'s block (wide blocks) or of ``ident``,
        the same numbers `fill` enters by state."""
        if index.wide and not index.positional:
            key, first, states, hands = index.block_of(ident)
            distances, rewards, inside = self._block_numbers(key, states, hands)
            end = first + len(states)
            self.id_distances[first:end] = distances.tolist()
            self.id_rewards[first:end] = rewards.tolist()
            self.id_terminal[first:end] = inside.astype(np.uint8).tobytes()
            return
        if index.positional:
            begin = ident - ident % FILL_RUN
            end = min(begin + FILL_RUN, index.count)
            states, hands = self.world.corridor
            distances, rewards, inside = self._numbers(states[begin:end], hands[begin:end])
            self.id_distances[begin:end] = distances.tolist()
            self.id_rewards[begin:end] = rewards.tolist()
            self.id_terminal[begin:end] = inside.astype(np.uint8).tobytes()
            return
        state = index.states[ident]
        key, states, hands, at = self.world.locate(state)
        if self.posture is None and key not in self._blocks:
            # The state's own numbers (`point_distance`, and `reward` on a float): the block's bit for bit.
            # A learner on six joints uses 3 or 4 states of a block per goal: the block's 64 cost more.
            distance = point_distance(*hands[at].tolist(), self.point)
            self.id_distances[ident] = distance
            self.id_rewards[ident] = float(self.reward(distance))
            self.id_terminal[ident] = distance <= self.radius
            return
        numbers = self._block_numbers(key, states, hands)
        self.id_distances[ident] = numbers[0].item(at)
        self.id_rewards[ident] = numbers[1].item(at)
        self.id_terminal[ident] = bool(numbers[2].item(at))

    def _block_numbers(self, key: int, states: np.ndarray, hands: np.ndarray) -> tuple:
        """`_numbers` of a block, kept for the goal's life: the planner and the greedy walk ask by
        state, the learner by id, often for the same blocks."""
        numbers = self._blocks.get(key)
        if numbers is None:
            numbers = self._blocks[key] = self._numbers(states, hands)
        return numbers

    def _numbers(self, states: np.ndarray, hands: np.ndarray) -> tuple:
        """Distances, rewards and terminal flags of a block's states."""
        world = self.world
        d = point_distances(hands[:, 0], hands[:, 1], hands[:, 2], self.point)
        extra = 0.0
        if self.posture is not None:
            reference, weight = self.posture
            poses = world._lo + world._steps * np.stack(np.unravel_index(states, world.shape), axis=1)
            extra = weight * np.abs(poses - reference).sum(axis=1)
        return d, np.asarray(self.reward(d, extra), dtype=float), d <= self.radius
