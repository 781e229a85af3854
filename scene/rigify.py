"""A generated Rigify rig: keys go on its FK controls, and each limb's FK/IK switch is set to FK so
the deform bones follow them (measured: shared/blender-notes.md)."""

from __future__ import annotations

from typing import Sequence

from .convention import update

# A generated Rigify limb's FK/IK switch: a custom property of its parent control, 1 for FK.
RIGIFY_SWITCH = "IK_FK"
RIGIFY_FK = 1.0


def set_fk_switches(obj, names: Sequence[str]) -> list[str]:
    """On a generated Rigify rig, keys on the FK controls (``upper_arm_fk.L`` ...) move the deform bones
    only with the limb's FK/IK switch at FK: set every switch of the chain's limbs to FK (its parent
    control, ``upper_arm_parent.L``, holds it).  What was switched, as 'bone["IK_FK"]'."""
    if obj.data.get("rig_id") is None:  # not a generated Rigify rig
        return []
    switched = []
    for name in names:
        if "_fk" not in name:
            continue
        holder = obj.pose.bones.get(name.replace("_fk", "_parent", 1))
        if holder is not None and RIGIFY_SWITCH in holder.keys() and holder[RIGIFY_SWITCH] != RIGIFY_FK:
            holder[RIGIFY_SWITCH] = RIGIFY_FK
            switched.append(f'{holder.name}["{RIGIFY_SWITCH}"]')
    if switched:
        update(obj)
    return switched
