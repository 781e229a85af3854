"""A user's bone chain posed: what its bones' rotation channels hold at a pose, set or read back
as Blender evaluates them, and task-frame points as armature-local ones.

The chain is read into a rig by `chain`; Euler bones key only their DOF axes, quaternion and
axis-angle bones all their channels (the values of `BoneChannels`).
"""

from __future__ import annotations

import math
from typing import NamedTuple, Sequence

import numpy as np
from mathutils import Euler, Matrix, Quaternion, Vector

from ..armature_rl.core.chain import EULER_ORDERS, euler_matrices
from ..armature_rl.core.rig import Rig
from .convention import update


class BoneChannels(NamedTuple):
    """What one bone's rotation channels hold at N instants: the data path (``rotation_euler``,
    ``rotation_quaternion`` or ``rotation_axis_angle``), the channel indices, and the values (N, k)."""

    path: str
    indices: list
    values: np.ndarray


def bone_values(rig: Rig, poses: np.ndarray) -> dict[str, BoneChannels]:
    """Per bone, what its rotation channels hold at each pose (N, J degrees); Euler bones only their DOF axes, quaternion and axis-angle bones all channels
    (their signs kept continuous, so interpolation takes the short way)."""
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    chain = rig.chain
    result = {}
    for b, bone in enumerate(chain.bones):
        axes = [axis for bone_index, axis in chain.dofs if bone_index == b]
        if not axes:
            continue
        if bone.rotation_mode in EULER_ORDERS:
            columns = [j for j, (bone_index, _axis) in enumerate(chain.dofs) if bone_index == b]
            result[bone.name] = BoneChannels("rotation_euler", axes, np.radians(poses[:, columns]))
            continue
        angles = np.tile(np.radians(np.asarray(bone.fixed, dtype=float)), (len(poses), 1))
        for j, (bone_index, axis) in enumerate(chain.dofs):
            if bone_index == b:
                angles[:, axis] = np.radians(poses[:, j])
        quaternions = np.array([tuple(Euler(a, 'XYZ').to_quaternion()) for a in angles])
        for k in range(1, len(quaternions)):
            if np.dot(quaternions[k], quaternions[k - 1]) < 0:
                quaternions[k] = -quaternions[k]
        if bone.rotation_mode == 'QUATERNION':
            result[bone.name] = BoneChannels("rotation_quaternion", [0, 1, 2, 3], quaternions)
        else:
            values = []
            for q in quaternions:
                axis, angle = Vector(q[1:]).normalized() if np.linalg.norm(q[1:]) > 1e-12 else Vector((0, 1, 0)), \
                    2 * math.atan2(np.linalg.norm(q[1:]), q[0])
                values.append((angle, *axis))
            result[bone.name] = BoneChannels("rotation_axis_angle", [0, 1, 2, 3], np.array(values))
    return result


def set_chain_pose(obj, rig: Rig, pose: Sequence[float]) -> None:
    """Put the chain's bones at ``pose`` (degrees, one per joint) in each bone's rotation mode."""
    for name, (path, indices, values) in bone_values(rig, [pose]).items():
        channel = getattr(obj.pose.bones[name], path)
        for index, value in zip(indices, values[0]):
            channel[index] = float(value)
    update(obj)


def rotations_of_channels(rig: Rig, channels: dict[str, BoneChannels]) -> list[np.ndarray]:
    """Each bone's local rotation (N, 3, 3) from what its channels hold at N instants, as Blender
    evaluates them (a quaternion normalised): ``channels`` maps a bone to its channels; a bone not given holds its fixed angles."""
    chain = rig.chain
    count = len(next(iter(channels.values())).values)
    rotations = []
    for bone in chain.bones:
        path, indices, values = channels.get(bone.name, BoneChannels("", [], np.zeros((count, 0))))
        if path == "rotation_quaternion":
            rotations.append(np.array([np.array(Quaternion(row).normalized().to_matrix()) for row in values]))
        elif path == "rotation_axis_angle":
            rotations.append(np.array([np.array(Matrix.Rotation(row[0], 3, Vector(row[1:]))) for row in values]))
        else:
            angles = np.tile(np.radians(np.asarray(bone.fixed, dtype=float)), (count, 1))
            for index, column in zip(indices, values.T):
                angles[:, index] = column
            rotations.append(euler_matrices(bone.order, angles))
    return rotations


def evaluated_end(obj, rig: Rig, depsgraph=None) -> np.ndarray:
    """The end effector as Blender evaluates the armature now, in the rig's task frame."""
    update(obj)
    source = obj.evaluated_get(depsgraph) if depsgraph is not None else obj
    chain = rig.chain
    last = source.pose.bones[chain.bones[-1].name]
    armature_point = last.matrix @ Vector(chain.end)
    task = np.linalg.inv(np.asarray(chain.frame)) @ np.append(np.array(armature_point), 1.0)
    return task[:3]


def task_to_local(rig: Rig, points) -> np.ndarray:
    """Task-frame points (n, 3) of a chain rig as armature-local points (what its children hold)."""
    frame = np.asarray(rig.chain.frame, dtype=float)
    return np.atleast_2d(np.asarray(points, dtype=float)) @ frame[:3, :3].T + frame[:3, 3]


def channels_of_curves(curves, count: int, values_of) -> dict[str, BoneChannels]:
    """`rotations_of_channels`' input from a chain bake's F-curves (grouped by bone, one data path per
    bone): ``values_of(curve)`` gives a curve's values at the ``count`` instants sampled."""
    channels = {}
    for curve in curves:
        path = curve.data_path.rsplit(".", 1)[1]
        _path, indices, columns = channels.setdefault(curve.group.name, (path, [], []))
        indices.append(curve.array_index)
        columns.append(values_of(curve))
    return {name: BoneChannels(path, indices, np.column_stack(columns).reshape(count, len(indices)))
            for name, (path, indices, columns) in channels.items()}
