"""A user's own bone chain read into an engine rig (`armature_rl.core.chain`), and its pose now.

Posing the chain and reading its evaluated end effector: `chain_posing`; the constraints that
would override its keys: `user_chain`.

`read_chain` turns the bones FIRST..LAST of any armature (a Rigify metarig's
``upper_arm.L:hand.L``, a Mixamo import's ``mixamorig:LeftArm:mixamorig:LeftHand``)
into a rig of the ``chain`` kind: each bone's rest matrix relative to its
parent (the pose's location folded in), its rotation mode, the angles its
non-DOF axes hold now, the chain's parent pose, and the task frame.

The task frame (see `armature_rl.core.chain`): origin at the first bone's head as
posed now, thesis x = world X, y = world Z (up), z = world -Y (the front a
Blender character faces), or with a board object z along the board's normal
away from the shoulder and x level along it (y the board's up; on a board lying flat, x along its
own X), the drawing plane the contact distance in front of its surface; lengths scaled so the
chain measures `TASK_LENGTH` (140, the thesis arm), so the board distance,
figure sizes and tolerances of the presets keep their meaning.

Degrees of freedom per bone (`chain_dofs`), in this order of precedence: the bone's Limit
Rotation constraint (local space: a limited axis with a range is a DOF with
that range, one limited to a single angle is not a DOF), else its IK settings
(``lock_ik_*`` removes an axis, ``use_ik_limit_*`` gives its range), else the
human ranges of `HUMAN_RANGES` by the bone's place in the chain; axes with
``lock_rotation`` set are never DOFs.  Ranges are snapped inward to the grid.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass

import bpy
import numpy as np
from mathutils import Matrix, Vector

from ..armature_rl.drawing.chalk import DEFAULT_CONTACT
from ..armature_rl.core.chain import EULER_ORDERS, TASK_LENGTH
from ..armature_rl.common.errors import ArmatureRLError
from ..armature_rl.core.rig import Rig
from ..armature_rl.core.rig_file import rig_from_dict
from .chain_dofs import FRONT, default_dofs, elbow_forward
from .convention import update

# A board whose normal is within this cosine of the vertical lies flat: its own X gives the task's x.
BOARD_LEVEL = 0.95
OUR_BOARD = 63.0  # task units from the shoulder to the board we make (`user_chain.BOARD_Z`, above this module)


@dataclass(frozen=True)
class Fields:
    """How a message on a chain names what the user gave: the command line's flags, or the panel's
    own fields and button (a message points to the fix where the user is)."""

    chain: str
    first: str
    last: str
    end_effector: str
    board: str
    again: str  # how to read the chain again after the armature changed


FLAGS = Fields("--chain", "--chain's FIRST", "--chain's LAST", "--end-effector", "--board",
               "run the command again with --chain")
PANEL = Fields("First Bone and Last Bone", "First Bone", "Last Bone", "End Effector", "Board",
               "choose First Bone and Last Bone again and press Use Bone Chain")


def nearest_bone(obj, name: str) -> str | None:
    """The bone of ``obj`` whose name is closest to ``name`` (a typo's fix), or None if none is close."""
    found = difflib.get_close_matches(name, [b.name for b in obj.data.bones], n=1, cutoff=0.6)
    return found[0] if found else None


def no_bone(obj, name: str) -> str:
    """That ``obj`` has no bone ``name``, with the nearest name it has."""
    nearest = nearest_bone(obj, name)
    hint = f"did you mean {nearest!r}?" if nearest else f"it has {len(obj.data.bones)} bones, none of a near name"
    return f"no bone {name!r} ({hint})"


def split_chain(obj, text: str, fields: Fields = FLAGS) -> tuple[str, str]:
    """FIRST:LAST of ``text``, where bone names may hold colons themselves (``mixamorig:LeftArm``):
    the one split whose both sides are bones of ``obj``; a mistyped name is named, with the nearest."""
    bones = obj.data.bones
    cuts = [(text[:i], text[i + 1:]) for i, c in enumerate(text) if c == ":"]
    splits = [(a, b) for a, b in cuts if bones.get(a) is not None and bones.get(b) is not None]
    if len(splits) == 1:
        return splits[0]
    if not cuts or bones.get(text) is not None:
        raise ArmatureRLError(f"{fields.chain} {text!r}: expected FIRST:LAST, two bones of {obj.name!r}")
    if not splits:
        # The cut with the most names right (or nearly right): its wrong sides are the typos.
        def score(cut):
            return sum(2 if bones.get(n) is not None else nearest_bone(obj, n) is not None for n in cut)

        wrong = [no_bone(obj, n) for n in max(cuts, key=score) if bones.get(n) is None]
        raise ArmatureRLError(f"{fields.chain} {text!r}: armature {obj.name!r} has {'; '.join(wrong)}")
    raise ArmatureRLError(f"{fields.chain} {text!r} splits into bones more than one way: "
                          f"{'; '.join(f'{a} to {b}' for a, b in splits)}")


def chain_bones(obj, first: str, last: str, fields: Fields = FLAGS) -> list[str]:
    """The bones from ``first`` down to ``last`` (parent to child), or a user error."""
    for field, name in ((fields.first, first), (fields.last, last)):
        if obj.data.bones.get(name) is None:
            raise ArmatureRLError(f"{field} {name!r}: armature {obj.name!r} has {no_bone(obj, name)}")
    names, bone = [], obj.data.bones[last]
    while bone is not None:
        names.append(bone.name)
        if bone.name == first:
            return names[::-1]
        bone = bone.parent
    raise ArmatureRLError(f"{fields.first} {first!r} is not {last!r} or one of its parents in {obj.name!r}: "
                          f"a chain goes from a bone down to one of its descendants")


def _euler_angles(pbone) -> tuple[float, float, float]:
    """The bone's rotation now as X, Y, Z angles in degrees (Euler XYZ for quaternion bones)."""
    if pbone.rotation_mode in EULER_ORDERS:
        return tuple(math.degrees(v) for v in pbone.rotation_euler)
    if pbone.rotation_mode == 'QUATERNION':
        rotation = pbone.rotation_quaternion.normalized()
    else:
        angle, *axis = pbone.rotation_axis_angle
        rotation = Matrix.Rotation(angle, 3, Vector(axis)).to_quaternion()
    return tuple(math.degrees(v) for v in rotation.to_euler('XYZ'))


def _check_bone(obj, pbone, first: bool = False) -> None:
    """A bone the chain's kinematics holds for: a later bone inherits its parent's rotation (the first
    bone's parent is fixed while the chain moves, whatever it inherits: a Rigify FK control inherits
    its parent's scale averaged); no bone is posed with a scale, so how a later bone inherits scale
    (Rigify's FK forearm: aligned) does not change where it is."""
    bone = pbone.bone
    if not first and not bone.use_inherit_rotation:
        raise ArmatureRLError(f"bone {bone.name!r} of {obj.name!r} does not inherit its parent's rotation "
                              f"(Inherit Rotation): a chain needs it")
    if any(abs(s - 1.0) > 1e-6 for s in pbone.scale):
        raise ArmatureRLError(f"bone {bone.name!r} of {obj.name!r} is posed with scale "
                              f"{tuple(round(s, 4) for s in pbone.scale)}: apply it or set it to 1")


def _task_frame(obj, origin_world: Vector, length_world: float, board=None) -> Matrix:
    """World from task: axes per the module's convention, scaled so the chain measures TASK_LENGTH."""
    if board is None:
        x, z = Vector((1, 0, 0)), Vector((0, -1, 0))
    else:
        rotation = board.matrix_world.to_3x3().normalized()
        z = rotation.col[2].normalized()
        if z.dot(board.matrix_world.translation - origin_world) < 0:
            z = -z
        up = Vector((0, 0, 1))
        if abs(z.dot(up)) < BOARD_LEVEL:
            # x level on the board, so y is the board's up as the world has it: text written on it
            # reads upright whichever way the plane object was turned about its normal.
            x = up.cross(z)
        else:  # a board lying almost flat (a table): its own X, laid in its plane
            x = rotation.col[0] - rotation.col[0].dot(z) * z
        x.normalize()
    y = z.cross(x)
    matrix = Matrix.Identity(4)
    scale = length_world / TASK_LENGTH
    for row in range(3):
        matrix[row][0], matrix[row][1], matrix[row][2] = scale * x[row], scale * y[row], scale * z[row]
        matrix[row][3] = origin_world[row]
    return matrix


def _end_point(obj, last: str, end_effector: str | None, fields: Fields = FLAGS) -> tuple[Vector, str]:
    """The end effector in the last bone's frame (as posed now) and its name: the last bone's tail,
    another bone's tail, or an object's origin (a chalk held in the hand)."""
    pbone = obj.pose.bones[last]
    if not end_effector:
        return Vector((0.0, pbone.bone.length, 0.0)), f"{last} tail"
    other = obj.pose.bones.get(end_effector)
    if other is not None:
        point, name = other.tail, f"{end_effector} tail"
    else:
        target = bpy.data.objects.get(end_effector)
        if target is None:
            raise ArmatureRLError(f"{fields.end_effector} {end_effector!r} is neither a bone of {obj.name!r} "
                                  f"nor an object")
        point, name = obj.matrix_world.inverted_safe() @ target.matrix_world.translation, end_effector
    return pbone.matrix.inverted_safe() @ Vector(point), name


def _check_board(board, world_from_task: Matrix, shoulder: Vector, length_world: float, field: str,
                 first: str) -> None:
    """Refuse a board the chain cannot draw on, saying why (both were told "move the text within the
    reach"): a mesh that is not flat (a body given as the board), a plane beyond the chain's length."""
    normal = world_from_task.col[2].to_3d().normalized()
    origin = board.matrix_world.translation
    if board.type == 'MESH' and len(board.data.vertices):
        local = np.empty(3 * len(board.data.vertices))
        board.data.vertices.foreach_get("co", local)
        world = local.reshape(-1, 3) @ np.array(board.matrix_world.to_3x3()).T
        depth = float(np.abs(world @ np.array(normal)).max())  # each vertex off the plane through the origin
        if depth > DEFAULT_CONTACT * length_world / TASK_LENGTH:  # more than the chalk's contact band
            raise ArmatureRLError(f"{field} {board.name!r} is not a plane: its mesh reaches {depth:.3f} m off the "
                                  f"plane of its origin and Z axis, where the chain would draw; give a flat "
                                  f"object (Add > Mesh > Plane) placed on the surface")
    distance = float((origin - shoulder).dot(normal))
    if distance > length_world:
        raise ArmatureRLError(f"{field} {board.name!r} is {distance:.2f} m from the shoulder {first!r}, "
                              f"{distance - length_world:.2f} m beyond the chain's reach ({length_world:.2f} m "
                              f"stretched): move it nearer, about {OUR_BOARD * length_world / TASK_LENGTH:.2f} m in front "
                              f"of the shoulder (where our own board stands)")


def read_chain(obj, chain: str | tuple[str, str], end_effector: str | None = None, step: float = 10.0,
               board=None, rig_id: str | None = None, board_z: float | None = None,
               fields: Fields = FLAGS) -> Rig:
    """The chain FIRST:LAST of armature ``obj`` (text, or the two names) as an engine rig of the chain
    kind (see the module); messages name ``fields`` (the flags, or the panel's fields).

    ``board``: an object whose plane the task frame's z follows (``board_z`` its distance,
    else the given ``board_z``, else none: reach tasks only); a board behind the character is
    refused (a human arm does not draw facing it)."""
    if obj is None or obj.type != 'ARMATURE':
        raise ArmatureRLError(f"{getattr(obj, 'name', obj)!r} is not an armature object")
    scale = obj.matrix_world.to_scale()
    if max(scale) - min(scale) > 1e-6 * max(scale):
        raise ArmatureRLError(f"armature {obj.name!r} has a non-uniform scale {tuple(round(s, 4) for s in scale)}: "
                              f"apply it first")
    update(obj)
    first, last = split_chain(obj, chain, fields) if isinstance(chain, str) else chain
    names = chain_bones(obj, first, last, fields)
    bones, joints, human = [], [], []
    for index, name in enumerate(names):
        pbone = obj.pose.bones[name]
        _check_bone(obj, pbone, first=index == 0)
        bone = pbone.bone
        rest = bone.matrix_local if index == 0 else bone.parent.matrix_local.inverted() @ bone.matrix_local
        if pbone.location.length > 0:
            rest = rest @ Matrix.Translation(pbone.location)
        mode = pbone.rotation_mode if pbone.rotation_mode in EULER_ORDERS or pbone.rotation_mode == 'QUATERNION' \
            else 'AXIS_ANGLE'
        bones.append({"name": name, "rest": [list(row) for row in rest], "rotation_mode": mode,
                      "fixed": list(_euler_angles(pbone))})
        dofs, defaulted = default_dofs(obj, names, index, step)
        human.append(defaulted)
        for axis, lo, hi in dofs:
            joints.append({"name": f"{name}.{axis.lower()}", "bone": name, "axis": axis,
                           "min": lo, "max": hi, "step": step})
    if not joints:
        raise ArmatureRLError(f"chain {first}..{last} has no degree of freedom (every axis locked or limited)")
    root = obj.pose.bones[first]
    # The first bone's pose is parent @ rest @ basis for a fixed ``parent``, whatever it inherits
    # (a Rigify FK control inherits no rotation): that parent, from the bone's matrix now.
    parent = root.matrix @ (root.bone.matrix_local @ root.matrix_basis).inverted_safe()
    point, end_name = _end_point(obj, last, end_effector, fields)
    heads = [obj.matrix_world @ obj.pose.bones[n].head for n in names]
    tip = obj.matrix_world @ (obj.pose.bones[last].matrix @ point)
    length_world = sum((b - a).length for a, b in zip(heads, heads[1:] + [tip]))
    if length_world <= 0:
        raise ArmatureRLError(f"chain {first}..{last} has no length")
    world_from_task = _task_frame(obj, heads[0], length_world, board)
    frame = obj.matrix_world.inverted_safe() @ world_from_task
    if board is not None:
        facing = world_from_task.col[2].to_3d().normalized()
        if facing.dot(FRONT) < 0:
            behind = (board.matrix_world.translation - heads[0]).dot(-FRONT)
            raise ArmatureRLError(f"{fields.board} {board.name!r} is behind the character ({behind:.2f} m behind "
                                  f"the shoulder {first!r}, facing its back): an arm cannot draw on it facing it "
                                  f"with a human elbow; put the board in front of the character")
        _check_board(board, world_from_task, heads[0], length_world, fields.board, first)
        local = world_from_task.inverted_safe() @ board.matrix_world.translation
        # The drawing plane z = board_z lies the contact distance in front of the user's surface, as
        # our own board stands that far beyond it (`board.BOARD_GAP_BOARD`): the tip, within the
        # contact distance of the drawing plane while it draws, touches the surface and never goes
        # into it (with board_z on the surface it sank a contact distance, 4.3 mm on a metarig arm).
        board_z = float(local[2]) - DEFAULT_CONTACT
    data = {"id": rig_id or f"{obj.name}:{first}:{last}", "name": f"{obj.name} {first} to {last}",
            "description": f"bones {', '.join(names)} of armature {obj.name!r}; end effector {end_name}",
            "kinematics": "chain", "joints": joints, "bones": bones,
            "end_effector": {"name": end_name, "point": list(point)},
            "parent": [list(row) for row in parent], "frame": [list(row) for row in frame],
            "board_z": board_z}
    rig = rig_from_dict(data)
    hinge = next((k for k, j in enumerate(joints) if len(names) > 1 and j["bone"] == names[1]), None)
    front = np.linalg.inv(np.array(world_from_task))[:3, :3] @ np.array(FRONT)
    if hinge is not None and human[1] and not elbow_forward(rig, hinge, front / np.linalg.norm(front)):
        # The elbow's documented range bends toward the front, whichever sign that is on this rig.
        joints[hinge]["min"], joints[hinge]["max"] = -joints[hinge]["max"] + 0.0, -joints[hinge]["min"] + 0.0
        rig = rig_from_dict(data)
    return rig


def chain_pose(obj, rig: Rig) -> list[float]:
    """The chain's pose now (its bones' angles on their DOF axes, Euler XYZ for quaternion bones), in
    degrees, snapped to the rig's grid."""
    pose = []
    for joint, (bone, axis) in zip(rig.joints, rig.chain.dofs):
        angle = _euler_angles(obj.pose.bones[rig.chain.bones[bone].name])[axis]
        k = min(max(round((angle - joint.minimum) / joint.step), 0), joint.count - 1)
        pose.append(joint.minimum + k * joint.step)
    return pose


