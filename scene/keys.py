"""Keyframes through either animation system: the one place that knows both.

Blender 4.4 made actions layered (slot -> layer -> keyframe strip ->
channelbag) and 5.0 removed the legacy ``Action.fcurves``; 4.2 and 4.3
only have the legacy one.
"""

from __future__ import annotations

from typing import Sequence

import bpy
import numpy as np

from ..armature_rl.common.errors import ArmatureRLError
from ..armature_rl.motion.timeline import INTERPOLATIONS

LAYERED_ACTIONS = bpy.app.version >= (4, 4)
AUTO_CLAMPED = bpy.types.Keyframe.bl_rna.properties["handle_left_type"].enum_items["AUTO_CLAMPED"].value


def interpolation_value(name: str) -> int:
    if name not in INTERPOLATIONS:
        raise ArmatureRLError(f"interpolation must be one of {', '.join(INTERPOLATIONS)}, got {name!r}")
    return bpy.types.Keyframe.bl_rna.properties["interpolation"].enum_items[name].value


def new_channels(action, owner, id_type: str, channels: Sequence[tuple[str, int, str]]):
    """F-curves (data_path, index, group) in ``action`` for ``owner``: (slot, fcurves)."""
    if not LAYERED_ACTIONS:
        curves = [action.fcurves.new(path, index=index, action_group=group) if group else
                  action.fcurves.new(path, index=index) for path, index, group in channels]
        return None, curves
    from bpy_extras import anim_utils

    slot = action.slots.new(id_type=id_type, name=owner.name)
    layer = action.layers[0] if len(action.layers) else action.layers.new("Armature RL")
    strip = layer.strips[0] if len(layer.strips) else layer.strips.new(type='KEYFRAME')
    bag = anim_utils.action_get_channelbag_for_slot(action, slot)
    if bag is None:
        bag = strip.channelbag(slot, ensure=True)
    groups = {}
    curves = []
    for path, index, group in channels:
        curve = bag.fcurves.new(path, index=index)
        if group:
            # fcurves.new(group_name=...) is refused on a channelbag.
            if group not in groups:
                groups[group] = bag.groups.new(group)
            curve.group = groups[group]
        curves.append(curve)
    return slot, curves


def fill(curve, frames: np.ndarray, values: np.ndarray, interpolation: int) -> None:
    """All keys of one F-curve at once (keyframe_insert grows with the key count).

    Handles are auto-clamped, whatever the user's preference for new keys: a
    Bezier curve then never overshoots its keys, a key next to one of equal
    value gets a flat handle (so a joint that holds still between two keys
    holds still between them), and the joint path between two keys stays the
    linear one's (only its timing eases).
    """
    count = len(frames)
    curve.keyframe_points.add(count)
    co = np.column_stack([frames, values]).astype(np.float32).ravel()
    points = curve.keyframe_points
    points.foreach_set("co", co)
    points.foreach_set("interpolation", [interpolation] * count)
    clamped = [AUTO_CLAMPED] * count
    points.foreach_set("handle_left_type", clamped)
    points.foreach_set("handle_right_type", clamped)
    curve.update()


def clear_keys(curve) -> None:
    """Remove every key of one F-curve (to fill it anew)."""
    points = curve.keyframe_points
    if hasattr(points, "clear"):
        points.clear()
        return
    while len(points):  # older Blenders: from the end, so none moves
        points.remove(points[len(points) - 1], fast=True)


def assign(block, action, slot) -> None:
    """Make ``action`` (and its ``slot``, on layered actions) the active action of ``block``."""
    animation = block.animation_data_create()
    animation.action = action
    if slot is not None:
        animation.action_slot = slot


def thin_keys(times: np.ndarray, values: np.ndarray, tolerance: float, keep: Sequence[int],
              interpolation: str) -> np.ndarray:
    """Which keys of one curve to keep (a bool mask), as Blender's Clean Keyframes would.

    LINEAR: a run of keys goes where the straight line between the keys kept
    around it passes within ``tolerance`` of each; CONSTANT: a key that holds
    the value before it (within ``tolerance``) goes; BEZIER: a key inside a
    hold (the same value as the keys on both sides of it) goes, since the
    auto-clamped handles of the hold's first and last keys are flat and keep
    the curve at that value between them; any other Bezier key stays, since
    its easing depends on its neighbours.  The first and last keys and those
    in ``keep`` always stay.
    """
    count = len(times)
    mask = np.zeros(count, dtype=bool)
    mask[[0, count - 1]] = True
    mask[list(keep)] = True
    if tolerance <= 0 or count < 3:
        return np.ones(count, dtype=bool)
    if interpolation == "BEZIER":
        values32 = np.asarray(values, dtype=np.float32)  # as Blender compares them
        inside = np.zeros(count, dtype=bool)
        inside[1:-1] = (values32[1:-1] == values32[:-2]) & (values32[1:-1] == values32[2:])
        return mask | ~inside
    if interpolation == "CONSTANT":
        held = values[0]
        for k in range(1, count):
            if mask[k] or abs(values[k] - held) > tolerance:
                mask[k] = True
                held = values[k]
        return mask
    start = 0
    while start < count - 1:
        end = start + 1
        while end < count - 1 and not mask[end]:
            candidate = end + 1
            span_t, span_v = times[start:candidate + 1], values[start:candidate + 1]
            line = values[start] + (values[candidate] - values[start]) * (span_t - times[start]) / (
                times[candidate] - times[start])
            if np.abs(line - span_v).max() > tolerance:
                break
            end = candidate
        mask[end] = True
        start = end
    return mask
