"""A user's bone's degrees of freedom and their ranges (`chain.read_chain` reads a chain with them).

In this order of precedence: the bone's Limit Rotation constraint (local space: a limited axis with a
range is a DOF with that range, one limited to a single angle is not a DOF), else its IK settings
(``lock_ik_*`` removes an axis, ``use_ik_limit_*`` gives its range), else the human ranges of
`HUMAN_RANGES` by the bone's place in the chain; axes with ``lock_rotation`` set are never DOFs.
Ranges are snapped inward to the grid.  The elbow's human range bends toward the character's front
(`FRONT`), whichever sign that is on the bone (`elbow_forward`).
"""

from __future__ import annotations

import math
from typing import NamedTuple, Sequence

import numpy as np
from mathutils import Vector

from ..armature_rl.core.chain import AXES
from ..armature_rl.core.rig import Rig

# Documented default ranges (degrees) when a bone has no Limit Rotation and no IK limits, after
# the usual ranges of motion (AAOS): the first bone is a ball joint (shoulder: about 180 of
# flexion and abduction, kept to +-90 per local axis so the grid stays small), the second a
# hinge about its local X (the elbow: 0 to 150, on the side that brings the hand forward), the third
# a wrist (flexion about X +-60, deviation about Z +-30), any later bone +-45 about X.
HUMAN_RANGES = (
    {"X": (-90.0, 90.0), "Y": (-90.0, 90.0), "Z": (-90.0, 90.0)},
    {"X": (0.0, 150.0)},
    {"X": (-60.0, 60.0), "Z": (-30.0, 30.0)},
)
LATER_RANGE = {"X": (-45.0, 45.0)}
# The front a Blender character faces (world -Y): where a human elbow brings the hand, whatever the
# board (a board behind the character is refused, not drawn on with the elbow bent backwards).
FRONT = Vector((0.0, -1.0, 0.0))


def _snap(lo: float, hi: float, step: float) -> tuple[float, float]:
    # Blender stores the limits in float32 radians: 20 degrees reads back as 19.9999995.
    # Adding 0.0 turns -0.0 into 0.0, so a range prints as 0..150, never -0.
    return step * math.ceil(lo / step - 1e-4) + 0.0, step * math.floor(hi / step + 1e-4) + 0.0


class Dof(NamedTuple):
    """One degree of freedom of a bone: its axis ('X', 'Y' or 'Z') and range in degrees."""

    axis: str
    minimum: float
    maximum: float


def default_dofs(obj, names: Sequence[str], index: int, step: float) -> tuple[list[Dof], bool]:
    """Bone ``names[index]``'s degrees of freedom, by the precedence above, and whether they are
    the human defaults."""
    pbone = obj.pose.bones[names[index]]
    limit = next((c for c in pbone.constraints if c.type == 'LIMIT_ROTATION' and not c.mute
                  and c.owner_space == 'LOCAL'), None)
    ranges = {}
    if limit is not None:
        for axis in AXES:
            a = axis.lower()
            if getattr(limit, f"use_limit_{a}"):
                lo, hi = math.degrees(getattr(limit, f"min_{a}")), math.degrees(getattr(limit, f"max_{a}"))
                if hi > lo:
                    ranges[axis] = (lo, hi)
            else:
                ranges[axis] = (-180.0, 180.0)
    elif any(getattr(pbone, f"lock_ik_{a}") or getattr(pbone, f"use_ik_limit_{a}") for a in "xyz"):
        for axis in AXES:
            a = axis.lower()
            if getattr(pbone, f"lock_ik_{a}"):
                continue
            ranges[axis] = ((math.degrees(getattr(pbone, f"ik_min_{a}")), math.degrees(getattr(pbone, f"ik_max_{a}")))
                            if getattr(pbone, f"use_ik_limit_{a}") else (-180.0, 180.0))
    else:
        ranges = dict(HUMAN_RANGES[index] if index < len(HUMAN_RANGES) else LATER_RANGE)
    human = limit is None and not any(getattr(pbone, f"lock_ik_{a}") or getattr(pbone, f"use_ik_limit_{a}")
                                      for a in "xyz")
    dofs = []
    for axis, (lo, hi) in ranges.items():
        if pbone.lock_rotation[AXES.index(axis)]:
            continue
        lo, hi = _snap(lo, hi, step)
        if hi > lo:
            dofs.append(Dof(axis, lo, hi))
    return sorted(dofs, key=lambda d: AXES.index(d.axis)), human


def elbow_forward(rig: Rig, joint_index: int, front: np.ndarray) -> bool:
    """Whether bending the hinge by +90 degrees (the others at rest) puts the end effector farther
    toward ``front`` (the character's front in the task frame) than by -90: a human elbow brings the
    hand forward, wherever the board is."""
    poses = np.zeros((2, len(rig.joints)))
    poses[:, joint_index] = (90.0, -90.0)
    ahead = rig.forward_kinematics(poses) @ front
    return bool(ahead[0] >= ahead[1])
