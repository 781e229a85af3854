"""A rig's parts read strictly from its JSON: its joints on their grids (`Joint`), its DH rows and its
base rotation, each number checked, with a one-line message naming what is wrong.

`rig_file.rig_from_dict` builds the `Rig` from them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..common.errors import ArmatureRLError
from ..common.values import is_real

# Grid values per joint above which a step is refused before any arithmetic
# on the count (a step of 1e-320 degrees would overflow).
MAX_JOINT_VALUES = 1_000_000


@dataclass(frozen=True)
class Joint:
    name: str
    minimum: float
    maximum: float
    step: float = 10.0
    bone: str = ""
    plus: str = ""
    minus: str = ""

    @property
    def count(self) -> int:
        return int(round((self.maximum - self.minimum) / self.step)) + 1

    def values(self) -> np.ndarray:
        return self.minimum + self.step * np.arange(self.count, dtype=float)



def check_count(intervals: float, what: str, joint: str) -> None:
    if not (math.isfinite(intervals) and intervals <= MAX_JOINT_VALUES):
        raise ArmatureRLError(
            f"{what} gives joint {joint} more than {MAX_JOINT_VALUES:,} grid values: use a coarser step"
        )


def number_of(data: dict, key: str, where: str, default=None) -> float:
    value = data.get(key, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not is_real(value):
        raise ArmatureRLError(f"{where}: {key!r} must be a number, got {value!r:.40}")
    return float(value)



def joints_of(joints_data: list, where: str) -> tuple[Joint, ...]:
    """A rig's joints from its JSON list: each with a name, a range its step divides, and distinct names."""
    joints = []
    for k, item in enumerate(joints_data):
        if not isinstance(item, dict) or not isinstance(item.get("name"), str):
            raise ArmatureRLError(f"{where}: joint {k} needs a 'name'")
        joint_where = f"{where} joint {item['name']!r}"
        lo, hi = number_of(item, "min", joint_where), number_of(item, "max", joint_where)
        step = number_of(item, "step", joint_where, 10.0)
        if step <= 0 or hi < lo:
            raise ArmatureRLError(f"{joint_where}: needs min <= max and a positive step")
        check_count((hi - lo) / step, f"{joint_where}: step {step:g}", item["name"])
        if abs((hi - lo) / step - round((hi - lo) / step)) > 1e-9:
            raise ArmatureRLError(f"{joint_where}: step {step:g} does not divide {lo:g}..{hi:g}")
        joints.append(Joint(item["name"], lo, hi, step, str(item.get("bone") or item["name"]),
                            str(item.get("plus") or item["name"] + "+"),
                            str(item.get("minus") or item["name"] + "-")))
    names = [j.name for j in joints]
    if len(set(names)) != len(names):
        raise ArmatureRLError(f"{where}: joint names must be distinct")
    return tuple(joints)


def dh_rows_of(dh_data: list, links: dict, where: str) -> tuple[dict, ...]:
    """A DH rig's rows: each value a number, or the name of one of its ``links``."""
    dh_rows = []
    for k, row in enumerate(dh_data):
        if not isinstance(row, dict):
            raise ArmatureRLError(f"{where}: dh row {k + 1} must be an object")
        checked = {}
        for key in ("a", "alpha", "d", "theta_offset"):
            value = row.get(key, 0)
            if isinstance(value, str):
                if value not in links:
                    raise ArmatureRLError(f"{where}: dh row {k + 1} names unknown link {value!r}")
                checked[key] = value
            else:
                checked[key] = number_of({key: value}, key, f"{where} dh row {k + 1}")
        dh_rows.append(checked)
    return tuple(dh_rows)


def base_of(data: dict, where: str) -> np.ndarray:
    """A DH rig's base rotation (the identity when it gives none), a proper 3x3 rotation."""
    base = data.get("base", [[1, 0, 0], [0, 1, 0], [0, 0, 1]])
    try:
        base_array = np.asarray(base, dtype=float) if isinstance(base, list) else None
    except (ValueError, TypeError, OverflowError):  # ragged rows, text, huge numbers
        base_array = None
    if base_array is None or base_array.shape != (3, 3) or not np.allclose(
        base_array @ base_array.T, np.eye(3), atol=1e-9
    ) or np.linalg.det(base_array) < 0:
        raise ArmatureRLError(f"{where}: 'base' must be a 3x3 rotation matrix")
    return base_array
