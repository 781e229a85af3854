"""The smooth motion's keys (`armature_rl.motion.stage.PlayedMotion`, laid out by the engine) on the rig.

The engine fitted sparse Bezier keys per joint, shared frames, ALIGNED handles at the thirds, in
degrees.  On our arm each joint is one F-curve (its Z rotation), keyed as fitted, in radians.  On a
user's chain only the chain's bones are keyed: an Euler bone's DOF channels are its joint angles,
keyed as fitted; a quaternion or axis-angle bone's channels are not linear in the joint angles, so
each is keyed at the key frames with FREE handles that make its Bezier pass through the channel's
own values at each segment's thirds (a cubic is fixed by four values: the two keys and the thirds),
which Blender then normalises as it plays.  Handle types are ALIGNED or FREE so Blender keeps the
handles as written (AUTO ones it would recompute).
"""

from __future__ import annotations

import bpy
import numpy as np

from ..armature_rl.core.rig import Rig
from ..armature_rl.motion.bezier_keys import BezierKeys, evaluate
from ..armature_rl.motion.timeline import LaidFigure
from .chain_posing import bone_values
from .keys import interpolation_value, new_channels

_KEYFRAME = bpy.types.Keyframe.bl_rna.properties
ALIGNED = _KEYFRAME["handle_left_type"].enum_items["ALIGNED"].value
FREE = _KEYFRAME["handle_left_type"].enum_items["FREE"].value


def fill_bezier(curve, keys: BezierKeys, handle_type: int) -> None:
    """All of one F-curve's keys at once, BEZIER with the handles of ``keys`` (values as given)."""
    count = len(keys.frames)
    points = curve.keyframe_points
    points.add(count)
    points.foreach_set("interpolation", [interpolation_value("BEZIER")] * count)
    points.foreach_set("handle_left_type", [handle_type] * count)
    points.foreach_set("handle_right_type", [handle_type] * count)
    points.foreach_set("co", np.column_stack([keys.frames, keys.values]).astype(np.float32).ravel())
    points.foreach_set("handle_left", np.asarray(keys.left, dtype=np.float32).ravel())
    points.foreach_set("handle_right", np.asarray(keys.right, dtype=np.float32).ravel())
    curve.update()


def in_radians(keys: BezierKeys) -> BezierKeys:
    """Keys in degrees as keys in radians (the handles' frames kept)."""
    scale = np.array([1.0, np.pi / 180.0])
    return BezierKeys(keys.frames, np.radians(keys.values), keys.left * scale, keys.right * scale)


def through_thirds(frames: np.ndarray, values: np.ndarray, thirds: np.ndarray) -> BezierKeys:
    """Keys at ``frames`` holding ``values`` (k,) whose Bezier segments, handles at the thirds in frame,
    pass through ``thirds`` (k-1, 2): the values at each segment's first and second third."""
    p0, p3 = values[:-1], values[1:]
    a = 27 * thirds[:, 0] - 8 * p0 - p3  # 12 P1 + 6 P2
    b = 27 * thirds[:, 1] - p0 - 8 * p3  # 6 P1 + 12 P2
    p1, p2 = (2 * a - b) / 18, (2 * b - a) / 18
    gaps = np.diff(frames) / 3
    right_values = np.concatenate([p1, [2 * values[-1] - p2[-1]]])  # the end keys' outer handles mirror
    left_values = np.concatenate([[2 * values[0] - p1[0]], p2])
    right_frames = frames + np.concatenate([gaps, gaps[-1:]])
    left_frames = frames - np.concatenate([gaps[:1], gaps])
    return BezierKeys(frames, values, np.column_stack([left_frames, left_values]),
                      np.column_stack([right_frames, right_values]))


def played_curves(action, arm_obj, figure: LaidFigure) -> tuple:
    """The played motion's keys in ``action`` for ``arm_obj``: (slot, curves)."""
    rig, played = figure.rig, figure.played
    if rig.chain is not None:
        return _chain_curves(action, arm_obj, rig, figure)
    channels = [(f'pose.bones["{bpy.utils.escape_identifier(j.bone)}"].rotation_euler', 2, j.bone)
                for j in rig.joints]
    slot, curves = new_channels(action, arm_obj, 'OBJECT', channels)
    for curve, keys in zip(curves, played.keys):
        fill_bezier(curve, in_radians(keys), ALIGNED)
    return slot, curves


def _chain_curves(action, arm_obj, rig: Rig, figure: LaidFigure) -> tuple:
    played = figure.played
    chain = rig.chain
    frames = played.key_frames.astype(float)
    thirds = np.column_stack([frames[:-1] + np.diff(frames) / 3, frames[:-1] + 2 * np.diff(frames) / 3]).ravel()
    at = np.concatenate([frames, thirds])
    joints = np.column_stack([evaluate(keys, at) for keys in played.keys])
    values = bone_values(rig, joints)
    channels, fills = [], []
    for name, (path, indices, columns) in values.items():
        dofs = [j for j, (bone_index, _axis) in enumerate(chain.dofs) if chain.bones[bone_index].name == name]
        for k, channel in enumerate(indices):
            channels.append((f'pose.bones["{bpy.utils.escape_identifier(name)}"].{path}', channel, name))
            if path == "rotation_euler":
                fills.append((in_radians(played.keys[dofs[k]]), ALIGNED))
            else:
                column = columns[:, k]
                fills.append((through_thirds(frames, column[:len(frames)],
                                             column[len(frames):].reshape(-1, 2)), FREE))
    slot, curves = new_channels(action, arm_obj, 'OBJECT', channels)
    for curve, (keys, handle_type) in zip(curves, fills):
        fill_bezier(curve, keys, handle_type)
    return slot, curves
