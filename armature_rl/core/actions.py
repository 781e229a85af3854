"""Actions and action strings: the digit rule, parsing, validation and replay.

Action ``k`` moves joint ``k // 2`` one grid step up when ``k`` is even and
down when odd (sec. 3.3.2); a string is one digit per action (``0``-``9``,
then ``a``-``z`` for rigs with more than five joints).  This module is the
only place that rule is written.  Replay applies the same rule as learning:
a move past a joint's limit leaves that joint where it is.  A custom action
map replays strings recorded under another convention, such as the thesis's.
"""

from __future__ import annotations

import re
from typing import Sequence

import numpy as np

from ..common.errors import ActionStringError, ArmatureRLError
from .rig import Rig

DIGITS = "0123456789abcdefghijklmnopqrstuvwxyz"
Move = tuple  # (joint index, +1 or -1)


def action_move(action: int) -> tuple[int, int]:
    """The joint action ``action`` moves and the direction: up (+1) when even."""
    return action // 2, 1 if action % 2 == 0 else -1


def encode_actions(actions: Sequence[int]) -> str:
    """The action string of a sequence of action numbers."""
    return "".join(DIGITS[a] for a in actions)


def allowed_digits(joint_count: int) -> str:
    """The digits of a rig with ``joint_count`` joints, two per joint."""
    return DIGITS[: 2 * joint_count]


def default_action_map(rig: Rig) -> dict[str, Move]:
    """Each of the rig's digits and the move it makes."""
    return {digit: action_move(a) for a, digit in enumerate(allowed_digits(len(rig.joints)))}


def parse_action_map(text: str, rig: Rig) -> dict[str, Move]:
    """Parse ``0=shRoll+,1=shRoll-,...``; joint names are the rig's."""
    names = {j.name: k for k, j in enumerate(rig.joints)}
    mapping: dict[str, Move] = {}
    if not isinstance(text, str) or not text.strip():
        raise ArmatureRLError("an action map is a list like 0=shRoll+,1=shRoll-")
    for k, item in enumerate(text.split(",")):
        match = re.fullmatch(r"\s*([0-9a-z])\s*=\s*([A-Za-z_][A-Za-z0-9_]*)\s*([+-])\s*", item)
        if not match:
            raise ArmatureRLError(f"action map entry {k + 1} ({item.strip()!r}) is not DIGIT=JOINT+ or DIGIT=JOINT-")
        digit, joint, sign = match.groups()
        if joint not in names:
            raise ArmatureRLError(
                f"action map entry {k + 1}: unknown joint {joint!r}; {rig.id} has {', '.join(names)}"
            )
        if digit in mapping:
            raise ArmatureRLError(f"action map entry {k + 1}: digit {digit!r} is mapped twice")
        mapping[digit] = (names[joint], 1 if sign == "+" else -1)
    return mapping


def parse_actions(text: str, action_map: dict[str, Move]) -> list[Move]:
    """The moves of a string; the first bad character is named with its position."""
    if not isinstance(text, str):
        raise ActionStringError(f"an action string must be text, got {type(text).__name__}")
    moves = []
    for position, character in enumerate(text, start=1):
        move = action_map.get(character)
        if move is None:
            allowed = "".join(sorted(action_map))
            shown = repr(character) if character.isprintable() else f"U+{ord(character):04X}"
            raise ActionStringError(
                f"action string position {position}: {shown} is not an action (allowed: {allowed})"
            )
        moves.append(move)
    return moves


def validate_actions(text: str, rig: Rig) -> str:
    """The string unchanged if every character is one of the rig's actions."""
    parse_actions(text, default_action_map(rig))
    return text


def replay(rig: Rig, start_pose: Sequence[float], actions: str,
           action_map: dict[str, Move] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Poses (N+1, J) in degrees, start first, and the hand (N+1, 3) at each."""
    moves = parse_actions(actions, action_map or default_action_map(rig))
    rig.state_of_pose(start_pose)  # refuses a start off the grid
    current = [int(round((a - j.minimum) / j.step)) for a, j in zip(start_pose, rig.joints)]
    counts = rig.shape
    # A plain loop over Python ints: a move at a limit depends on every move
    # before it, and numpy scalar indexing would cost more than the loop.
    indices = [tuple(current)]
    for joint, direction in moves:
        moved = current[joint] + direction
        if 0 <= moved < counts[joint]:
            current[joint] = moved
        indices.append(tuple(current))
    steps = np.array(indices, dtype=np.int64)
    poses = rig.lows + steps * rig.steps
    return poses, rig.forward_kinematics(poses)
