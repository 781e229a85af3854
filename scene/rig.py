"""The rig as an armature: bones from the engine's DH frames, a simple body, poses.

Each joint is one bone whose local Z axis is the joint's DH z axis; the
joint angle is the bone's Z Euler rotation, so Blender's evaluated pose is
the engine's forward kinematics.  The engine rig travels with the object as
the ``armrl_rig`` custom property (JSON of `Rig.to_dict()`).
"""

from __future__ import annotations

import json
import math
from functools import lru_cache
from typing import Sequence

import bmesh
import bpy
import numpy as np
from mathutils import Matrix

from ..armature_rl.common.errors import ArmatureRLError
from ..armature_rl.core.rig import Rig
from ..armature_rl.core.rig_file import rig_from_dict
from .chain_posing import set_chain_pose
from .convention import (C, chalk_material, ensure_object_mode, is_ours, is_rig_object, link, mark, material,
                         object_in_scene, our_children, remove_object, to_local, to_thesis, update, view_layer_of)

STUB_LENGTH = 6.0  # thesis units: bones of links with a = 0 (shoulder roll and yaw)


def _bone_rest_matrices(rig: Rig) -> list[tuple[str, Matrix, float]]:
    """(bone name, armature-local rest matrix, length) per joint, from the zero pose."""
    frames = rig.dh_frames(np.zeros((1, len(rig.joints))))[0]
    bones = []
    for k, joint in enumerate(rig.joints):
        head = rig.unit * (C @ frames[k][:3, 3])
        z_axis = C @ frames[k][:3, 2]          # the joint axis
        y_axis = C @ frames[k + 1][:3, 0]      # the link direction
        x_axis = np.cross(y_axis, z_axis)
        matrix = Matrix.Identity(4)
        for row in range(3):
            matrix[row][0], matrix[row][1], matrix[row][2] = x_axis[row], y_axis[row], z_axis[row]
            matrix[row][3] = head[row]
        a = rig.dh[k].a
        length = rig.unit * (a if a > 1e-9 else STUB_LENGTH)
        bones.append((joint.bone, matrix, length))
    return bones


def _rig_to_rebuild(name: str):
    """Our rig made earlier under ``name`` (by `build_rig`, to reuse), or None; never a user's object."""
    obj = bpy.data.objects.get(name)
    if obj is not None and obj.type == 'ARMATURE' and is_ours(obj, "rig"):
        return obj
    # A user's object took the name earlier: ours was suffixed, find it by tag.
    for obj in bpy.data.objects:
        if obj.type == 'ARMATURE' and is_ours(obj, "rig") and obj.get("armrl_name") == name:
            return obj
    return None


def build_rig(scene, rig: Rig, name: str = "ArmatureRL") -> bpy.types.Object:
    """The rig as an armature object in ``scene``, with a simple visible body.

    An armature this extension made earlier under ``name`` is reused (its
    animation and any user children survive) and its bones and body rebuilt;
    a user's object of that name is never touched.
    """
    ensure_object_mode()
    obj = _rig_to_rebuild(name)
    armature = bpy.data.armatures.new(name)
    mark(armature, "rig")
    armature.display_type = 'OCTAHEDRAL'
    if obj is None:
        obj = bpy.data.objects.new(name, armature)
    else:
        old = obj.data
        obj.data = armature
        if old is not None and old.users == 0:
            bpy.data.armatures.remove(old)
        for child in our_children(obj, "body"):
            remove_object(child)
    mark(obj, "rig", armrl_name=name)
    obj["armrl_rig"] = json.dumps(rig.to_dict())
    obj.show_in_front = True
    link(obj, scene.collection)

    view_layer = view_layer_of(scene)
    previous = view_layer.objects.active
    view_layer.objects.active = obj
    rest = _bone_rest_matrices(rig)
    bpy.ops.object.mode_set(mode='EDIT')
    try:
        parent = None
        for bone_name, matrix, length in rest:
            ebone = armature.edit_bones.new(bone_name)
            ebone.head = (0.0, 0.0, 0.0)
            ebone.tail = (0.0, length, 0.0)
            # The matrix setter keeps the length and sets head, direction and roll.
            ebone.matrix = matrix
            ebone.parent = parent
            ebone.use_connect = False  # stub bones' tails are not the next head
            parent = ebone
    finally:
        bpy.ops.object.mode_set(mode='OBJECT')
    if previous is not None and previous != obj:
        view_layer.objects.active = previous

    for joint in rig.joints:
        pbone = obj.pose.bones[joint.bone]
        pbone.rotation_mode = 'XYZ'
        pbone.rotation_euler = (0.0, 0.0, 0.0)
        pbone.lock_rotation = (True, True, False)
        pbone.lock_location = (True, True, True)
        pbone.lock_scale = (True, True, True)
        # Limit Rotation's non-legacy behaviour (the default since 4.2) keeps
        # ranges wider than 180 degrees: measured on 4.5 and 5.0, every grid
        # angle of shPitch 0..240 evaluates unchanged, while legacy mode folds
        # 180..240 to 0.  So every joint gets its full range here.
        limit = pbone.constraints.new('LIMIT_ROTATION')
        limit.name = "Armature RL range"
        limit.owner_space = 'LOCAL'
        if hasattr(limit, "use_legacy_behavior"):
            limit.use_legacy_behavior = False
        limit.use_limit_x = limit.use_limit_y = limit.use_limit_z = True
        limit.min_x = limit.max_x = limit.min_y = limit.max_y = 0.0
        limit.min_z = math.radians(joint.minimum)
        limit.max_z = math.radians(joint.maximum)
    _build_body(scene, obj, rig, rest)
    update(obj)
    return obj


def _mesh_object(name: str, build, skin, arm_obj, bone: str | None, basis: Matrix, collection):
    """A smooth mesh of our body, parented to ``bone`` (at its tail, in its frame) or, with no
    bone, to the armature object (in armature-local coordinates)."""
    mesh = bpy.data.meshes.new(name)
    geometry = bmesh.new()
    try:
        build(geometry)
        geometry.to_mesh(mesh)
    finally:
        geometry.free()
    for polygon in mesh.polygons:
        polygon.use_smooth = True
    mesh.materials.append(skin)
    mark(mesh, "body")
    obj = bpy.data.objects.new(name, mesh)
    mark(obj, "body")
    obj.parent = arm_obj
    if bone is not None:
        # A bone child sits at the bone's tail in the bone's frame (Y along the
        # bone); ``basis`` places the mesh relative to that.
        obj.parent_type = 'BONE'
        obj.parent_bone = bone
    obj.matrix_parent_inverse = Matrix.Identity(4)
    obj.matrix_basis = basis
    obj.hide_select = True  # clicks select the rig, not its skin
    link(obj, collection)
    return obj


def _build_body(scene, arm_obj, rig: Rig, rest) -> None:
    unit = rig.unit
    skin = material("ArmRL skin", (0.80, 0.58, 0.46), roughness=0.7)
    chalk = chalk_material()
    along_y = Matrix.Rotation(math.pi / 2, 4, 'X')  # a cone's Z onto the bone's Y
    first_bone, _, first_length = rest[0]
    _mesh_object(f"{arm_obj.name} shoulder",
                 lambda geometry: bmesh.ops.create_uvsphere(geometry, u_segments=16, v_segments=8, radius=9 * unit),
                 skin, arm_obj, first_bone, Matrix.Translation((0, -first_length, 0)), scene.collection)
    radii = [(7.0, 5.0), (5.0, 3.5)]
    links = [(bone, length) for (bone, _, length), link in zip(rest, rig.dh) if link.a > 1e-9]
    for i, (bone, length) in enumerate(links):
        r1, r2 = radii[min(i, len(radii) - 1)]
        _mesh_object(f"{arm_obj.name} {bone}",
                     lambda geometry, r1=r1, r2=r2, length=length: bmesh.ops.create_cone(
                         geometry, cap_ends=True, segments=16, radius1=r1 * unit, radius2=r2 * unit, depth=length),
                     skin, arm_obj, bone, Matrix.Translation((0, -length / 2, 0)) @ along_y, scene.collection)
    last_bone = rest[-1][0]
    chalk_length = 8 * unit
    _mesh_object(f"{arm_obj.name} chalk",
                 lambda geometry: bmesh.ops.create_cone(geometry, cap_ends=True, segments=12, radius1=1.6 * unit,
                                                  radius2=0.7 * unit, depth=chalk_length),
                 chalk, arm_obj, last_bone, Matrix.Translation((0, -chalk_length / 2, 0)) @ along_y,
                 scene.collection)
    if rig.board_z is not None:
        _build_torso(scene, arm_obj, unit, skin)


# The rest of the character, in thesis units and frame: the drawing arm is its right arm
# (thesis x points to the character's left), the shoulder at the origin, the board in front (+z).
TORSO = ((40.0, -62.0, -8.0), (36.0, 62.0, 15.0))  # centre, semi-axes
NECK = ((40.0, 8.0, -6.0), 7.0, 26.0)  # centre, radius, length
HEAD = ((40.0, 34.0, -5.0), 15.0)  # centre, radius
OTHER_ARM = ((80.0, -4.0, -8.0), 135.0)  # the left shoulder, the arm's length hanging down


def _build_torso(scene, arm_obj, unit: float, skin) -> None:
    """A simple trunk, head and hanging left arm, so a render reads as a person at the board."""
    cloth = material("ArmRL shirt", (0.16, 0.22, 0.42), roughness=0.8)

    def placed(centre, scale=(1.0, 1.0, 1.0)) -> Matrix:
        x, y, z = to_local([centre], 1.0)[0] * unit
        sx, sy, sz = scale
        # thesis (x, y, z) semi-axes are local (x, z, y)
        return Matrix.Translation((x, y, z)) @ Matrix.Diagonal((sx, sz, sy, 1.0))

    (centre, axes) = TORSO
    _mesh_object(f"{arm_obj.name} torso",
                 lambda geometry: bmesh.ops.create_uvsphere(geometry, u_segments=24, v_segments=12, radius=unit),
                 cloth, arm_obj, None, placed(centre, axes), scene.collection)
    (centre, radius, length) = NECK
    _mesh_object(f"{arm_obj.name} neck",
                 lambda geometry: bmesh.ops.create_cone(geometry, cap_ends=True, segments=16, radius1=radius * unit,
                                                        radius2=radius * unit, depth=length * unit),
                 skin, arm_obj, None, placed(centre), scene.collection)
    (centre, radius) = HEAD

    def head(geometry) -> None:  # a nose toward the board, so a render shows where the head looks
        bmesh.ops.create_uvsphere(geometry, u_segments=20, v_segments=10, radius=radius * unit)
        nose = Matrix.Translation(to_local([(0.0, -2.0, radius)], unit)[0]) @ Matrix.Rotation(math.pi / 2, 4, 'X')
        bmesh.ops.create_cone(geometry, cap_ends=True, segments=10, radius1=4.5 * unit, radius2=0.8 * unit,
                              depth=10 * unit, matrix=nose)

    made = _mesh_object(f"{arm_obj.name} head", head, skin, arm_obj, None, placed(centre), scene.collection)
    made["armrl_part"] = "head"  # what the bake's look keys (`scene.look`)
    (shoulder, length) = OTHER_ARM
    hang = Matrix.Translation(to_local([(0.0, -length / 2, 0.0)], unit)[0])  # the origin at the shoulder: it swings
    made = _mesh_object(f"{arm_obj.name} left arm",
                        lambda geometry: bmesh.ops.create_cone(geometry, cap_ends=True, segments=16,
                                                               radius1=7 * unit, radius2=4 * unit,
                                                               depth=length * unit, matrix=hang),
                        cloth, arm_obj, None, placed(shoulder), scene.collection)
    made["armrl_part"] = "free arm"


@lru_cache(maxsize=4)
def _rig_of_text(text: str) -> Rig:
    """The engine rig of an armrl_rig text, kept for the last 4 texts (as many as `Rig.derived` shares:
    a kept chain rig holds its learner's bone rotations, tens of MB): `evaluated_hand` reads it for
    every frame a caller samples (half a millisecond a time to parse and check again)."""
    try:
        data = json.loads(text)
    except (ValueError, RecursionError) as error:
        raise ArmatureRLError(f"its armrl_rig property is not valid JSON ({error})") from None
    try:
        return rig_from_dict(data)
    except ArmatureRLError as error:
        raise ArmatureRLError(f"its armrl_rig property is not a rig: {error}") from None


def rig_of_object(obj) -> Rig:
    """The engine rig stored on an armature built by `build_rig`, checked against the armature.

    Everything that poses, bakes or measures the rig comes through here
    first, so a property edited by hand, a renamed or deleted bone, or an
    armature with no bones is refused before anything in the scene changes.
    """
    text = obj.get("armrl_rig") if obj is not None else None
    name = getattr(obj, "name", None)
    if not isinstance(text, str):
        raise ArmatureRLError(
            f"{name!r} is not an Armature RL rig (it has no armrl_rig property); build one first"
            if obj is not None else "no object given: select an Armature RL rig")
    try:
        rig = _rig_of_text(text)
    except ArmatureRLError as error:
        raise ArmatureRLError(f"{name!r}: {error}") from None
    if obj.type != 'ARMATURE':
        raise ArmatureRLError(f"{name!r} is a {obj.type.lower()}, not an armature")
    # A chain's bones, each once (a bone with two joints is one bone to rename back).
    wanted = [b.name for b in rig.chain.bones] if rig.chain is not None else [j.bone for j in rig.joints]
    missing = [bone for bone in dict.fromkeys(wanted) if obj.pose is None or obj.pose.bones.get(bone) is None]
    if missing:
        fix = ("choose the chain's First Bone and Last Bone again and press Use Bone Chain" if rig.chain is not None
               else "press Create Rig for a new arm")
        raise ArmatureRLError(f"{name!r} has no bone {', '.join(map(repr, missing))} for the rig's joints "
                              f"(renamed or deleted?): rename it back, or {fix}")
    return rig


def set_pose(obj, rig: Rig, pose_degrees: Sequence[float]) -> None:
    """Put the joints at ``pose_degrees`` (one angle per joint) and update the view layer."""
    pose = [float(a) for a in pose_degrees]
    if len(pose) != len(rig.joints):
        raise ArmatureRLError(
            f"a pose of rig {rig.id!r} has {len(rig.joints)} angles "
            f"({', '.join(j.name for j in rig.joints)}), got {len(pose)}")
    if rig.chain is not None:  # a user's chain: each bone in its own rotation mode
        set_chain_pose(obj, rig, pose)
        return
    for joint, angle in zip(rig.joints, pose):
        obj.pose.bones[joint.bone].rotation_euler = (0.0, 0.0, math.radians(angle))
    update(obj)


def evaluated_hand(obj, depsgraph=None) -> np.ndarray:
    """The hand (tail of the last bone) as Blender evaluates it, in the thesis frame."""
    rig = rig_of_object(obj)
    update(obj)
    source = obj.evaluated_get(depsgraph) if depsgraph is not None else obj
    tail = source.pose.bones[rig.joints[-1].bone].tail
    return to_thesis([tuple(tail)], rig.unit)[0]


def require_rig(scene) -> tuple[bpy.types.Object, Rig]:
    """The scene's chosen Armature RL rig and its engine rig, or a user error saying why not."""
    obj = scene.armrl.armature
    if obj is None:
        raise ArmatureRLError("this scene has no Armature RL rig: press Create Rig in the Rig panel")
    if not object_in_scene(obj, scene):
        chain = '"kinematics": "chain"' in str(obj.get("armrl_rig", ""))
        raise ArmatureRLError(
            f"the rig {obj.name!r} is no longer in scene {scene.name!r} (was it deleted?): "
            + ("choose your armature and press Use Bone Chain, or pick a rig in the Rig panel" if chain
               else "press Create Rig, or pick a rig in the Rig panel"))
    if not is_rig_object(obj):
        raise ArmatureRLError(f"{obj.name!r} is not an Armature RL rig (it has no 'armrl_rig' property)")
    return obj, rig_of_object(obj)


def current_pose(obj, rig: Rig) -> list[float]:
    """The rig's current pose in degrees, snapped to the learning grid."""
    pose = []
    for joint in rig.joints:
        bone = obj.pose.bones.get(joint.bone)
        if bone is None:
            raise ArmatureRLError(f"the rig {obj.name!r} has no bone {joint.bone!r} (joint {joint.name})")
        angle = math.degrees(bone.rotation_euler[2])
        k = round((angle - joint.minimum) / joint.step)
        k = min(max(k, 0), joint.count - 1)
        pose.append(joint.minimum + k * joint.step)
    return pose


def thesis_point(obj, rig: Rig, world_point) -> tuple[float, float, float]:
    """A world-space point in the rig's thesis frame (inverse of local = unit * (x, -z, y))."""
    local = obj.matrix_world.inverted_safe() @ world_point
    x, y, z = to_thesis([tuple(local)], rig.unit)[0]
    return (float(x), float(y), float(z))
