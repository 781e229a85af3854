"""The compact tables the learner and the planner walk a `world.GridWorld` by: `StateIndex`, ids for
the states they enter and each id's next id under every action, and `GoalTables`, a `world.Goal`'s
distance, reward and terminal flag by state and by id, made a block of states at a time.

Both read the world (and the goal) they are made for through its attributes; `world.py` makes them,
so this module names `GridWorld` and `Goal` in hints only.
"""

from __future__ import annotations

import math
from array import array
from bisect import bisect_left, bisect_right
from typing import Sequence

import numpy as np

# Blocks at least this many steps wide enter all their states' goal numbers at once (the learner
# uses a good share of them: 15 % on the 10 degree arm4 alphabet, where that is 1.5 times faster
# than state by state); narrower ones (2 steps on six to eight joints: 3.5 % used on arm7) enter
# each state's when it is asked for, which on arm7 holds a fifth of the memory.
EAGER_TILE_STEPS = 3
POSITIONAL_WIDE_MAX = 250_000  # a wide corridor's states up to which its ids are its positions (`StateIndex`)
# Corridor positions whose goal numbers are filled at once on a corridor of narrow blocks (about a
# block's worth, 2^6 on six joints, which cost as much for one state before).
FILL_RUN = 64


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
        # the goals' numbers are filled a run of positions at a time (`GoalTables.fill_id`). Every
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


class GoalTables(dict):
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
