"""Scene building for Armature RL: plain functions over bpy, no operators, no UI.

Every operator, the batch command line and the tests go through these, so
the rules live in one place:

* Thesis point ``p`` is armature-local ``unit * C @ p`` (docs/CONTRACT.md).
* Everything this extension creates carries the custom property
  ``armrl_made = True`` plus an ``armrl_role``; re-running a builder replaces
  only such data-blocks and never a user's object, action or material that
  happens to share a name (Blender then suffixes our new name instead).
* Objects that belong to a rig (body, board, guides, traces, camera) are
  parented to the armature object with an identity parent inverse, so their
  geometry is written in armature-local coordinates and follows the rig.
"""

from __future__ import annotations

import json
import math
import os
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Sequence

import bpy
import bmesh
import numpy as np
from mathutils import Matrix

from ..armature_rl.actions import replay
from ..armature_rl.errors import ArmatureRLError
from ..armature_rl.knowledge import check_output_path
from ..armature_rl.rig import Rig, rig_from_dict

# Thesis frame -> armature-local axes (x, -z, y): the thesis's y is up.
C = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])

LAYERED_ACTIONS = bpy.app.version >= (4, 4)
TRACK_NAME = "Armature RL"
TRACES_COLLECTION = "Armature RL traces"
INTERPOLATIONS = ("CONSTANT", "LINEAR", "BEZIER")
MAX_FRAME = 1048574  # Blender's last frame (Scene.frame_end's hard maximum)

# Sizes in thesis units, chosen for arms of about the presets' size (links of 85 and 55).
CHALK_WIDTH = 1.2
BOARD_SIZE = (360.0, 300.0)
BOARD_MARGIN = 20.0
# The board sits this far behind the drawing plane (away from the camera) so
# the trace in front of it is never inside it.  arm2 draws in the plane of
# its own body, so its board goes behind the arm's meshes.
BOARD_GAP_BOARD = 1.0
BOARD_GAP_PLANAR = 12.0
TRACE_LIFT = 0.0  # the trace lies on the drawing plane itself, BOARD_GAP in front of the board
STUB_LENGTH = 6.0  # bones of links with a = 0 (shoulder roll and yaw)


# ---------------------------------------------------------------------------
# small helpers

def to_local(points, unit: float) -> np.ndarray:
    """Thesis points (n,3) -> armature-local (n,3)."""
    return unit * (np.atleast_2d(np.asarray(points, dtype=float)) @ C.T)


def to_thesis(points, unit: float) -> np.ndarray:
    """Armature-local points (n,3) -> thesis frame (n,3); C is orthogonal."""
    return (np.atleast_2d(np.asarray(points, dtype=float)) @ C) / unit


def _mark(block, role: str, **props) -> None:
    block["armrl_made"] = True
    block["armrl_role"] = role
    for key, value in props.items():
        block[key] = value


def _made(block, role: str | None = None) -> bool:
    return bool(block.get("armrl_made")) and (role is None or block.get("armrl_role") == role)


def _view_layer(scene):
    # The context's view layer is the one the user sees; another scene has to
    # use its own first layer (mode_set and selection need the active one).
    if bpy.context.scene == scene:
        return bpy.context.view_layer
    return scene.view_layers[0]


def scene_of(obj) -> bpy.types.Scene:
    """The scene ``obj`` is in: the context's scene when it is one of them (or none is)."""
    scenes = list(obj.users_scene)
    if bpy.context.scene in scenes or not scenes:
        return bpy.context.scene
    return scenes[0]


def is_rig_object(obj) -> bool:
    """An Armature RL rig: an armature carrying the engine rig as ``armrl_rig``."""
    return obj is not None and obj.type == 'ARMATURE' and "armrl_rig" in obj


def find_rig_object(scene=None, name: str | None = None, several: str = "error",
                    hint: str = "") -> bpy.types.Object:
    """THE lookup of a rig object, for every caller (batch bake and render, render_still).

    Searches ``scene``'s objects, or the whole file when ``scene`` is None;
    ``name`` picks one by object name.  Without a name there must be one
    rig, unless ``several`` is "first" (then the first is taken).  ``hint``
    ends the message asking to choose (e.g. "choose one with --rig-object").
    """
    where = f"scene {scene.name!r}" if scene is not None else "the file"
    rigs = [o for o in (scene.objects if scene is not None else bpy.data.objects) if is_rig_object(o)]
    if name:
        rigs = [o for o in rigs if o.name == name]
        if not rigs:
            raise ArmatureRLError(f"{where} has no Armature RL rig named {name!r}")
    if not rigs:
        raise ArmatureRLError(f"{where} holds no Armature RL rig (an armature made by Create Rig or the "
                              f"draw command): build one first")
    if len(rigs) > 1 and several != "first":
        raise ArmatureRLError(f"{where} holds several rigs ({', '.join(o.name for o in rigs)})"
                              + (f"; {hint}" if hint else ""))
    return rigs[0]


def _update(obj) -> None:
    _view_layer(scene_of(obj)).update()


def _remove_object(obj) -> None:
    """Delete one of our objects, with its data and its action when only we used them."""
    data = obj.data
    actions = []
    for block in (obj, data):
        animation = getattr(block, "animation_data", None) if block is not None else None
        if animation is not None and animation.action is not None and _made(animation.action):
            actions.append(animation.action)
    bpy.data.objects.remove(obj, do_unlink=True)
    if data is not None and data.users == 0:
        for kind, collection in ((bpy.types.Mesh, bpy.data.meshes), (bpy.types.Curve, bpy.data.curves),
                                 (bpy.types.Armature, bpy.data.armatures),
                                 (bpy.types.Camera, bpy.data.cameras), (bpy.types.Light, bpy.data.lights)):
            if isinstance(data, kind):
                collection.remove(data)
                break
    for action in actions:
        if action.users <= (1 if action.use_fake_user else 0):
            bpy.data.actions.remove(action)


def _our_children(arm_obj, role: str) -> list:
    return [o for o in bpy.data.objects if o.parent == arm_obj and _made(o, role)]


def _link(obj, collection) -> None:
    if obj.name not in collection.objects:
        collection.objects.link(obj)


def _parent_local(obj, arm_obj) -> None:
    """Parent to the armature object so local coordinates are armature-local."""
    obj.parent = arm_obj
    obj.parent_type = 'OBJECT'
    obj.matrix_parent_inverse = Matrix.Identity(4)


def _material(key: str, color, roughness: float = 0.6, emission: float = 0.0, alpha: float = 1.0):
    """Our material named ``key``, created once; a user's material of that name is left alone."""
    for material in bpy.data.materials:
        if _made(material, "material") and material.get("armrl_key") == key:
            return material
    material = bpy.data.materials.new(key)
    _mark(material, "material", armrl_key=key)
    # 5.0 always uses nodes and deprecates the switch; 4.x needs it on.
    if material.node_tree is None:
        material.use_nodes = True
    rgba = (*color, 1.0)
    material.diffuse_color = (*color, alpha)  # Workbench and the solid viewport
    bsdf = next((n for n in material.node_tree.nodes if n.type == 'BSDF_PRINCIPLED'), None)
    if bsdf is None:
        bsdf = material.node_tree.nodes.new("ShaderNodeBsdfPrincipled")
        output = next(n for n in material.node_tree.nodes if n.type == 'OUTPUT_MATERIAL')
        material.node_tree.links.new(bsdf.outputs[0], output.inputs[0])
    inputs = bsdf.inputs
    inputs["Base Color"].default_value = rgba
    inputs["Roughness"].default_value = roughness
    if emission > 0:
        for name in ("Emission Color", "Emission"):  # 4.0 renamed Emission
            if name in inputs:
                inputs[name].default_value = rgba
                break
        if "Emission Strength" in inputs:
            inputs["Emission Strength"].default_value = emission
    if alpha < 1.0 and "Alpha" in inputs:
        inputs["Alpha"].default_value = alpha
    return material


def _check_output(path, force: bool, suffixes: Sequence[str]) -> Path:
    """A path we may write, by the engine's one check (`knowledge.check_output_path`), made absolute."""
    return check_output_path(path, force=force, suffixes=tuple(suffixes)).resolve()


def check_output(path, force: bool = False, suffixes: Sequence[str] = (".blend",)) -> Path:
    """The checks every writer here makes, for callers that check before any work."""
    return _check_output(path, force, tuple(suffixes))


# ---------------------------------------------------------------------------
# rig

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


def _ensure_object_mode() -> None:
    if bpy.context.mode != 'OBJECT' and bpy.context.view_layer.objects.active is not None:
        bpy.ops.object.mode_set(mode='OBJECT')


def _rig_to_rebuild(name: str):
    """Our rig made earlier under ``name`` (by `build_rig`, to reuse), or None; never a user's object."""
    obj = bpy.data.objects.get(name)
    if obj is not None and obj.type == 'ARMATURE' and _made(obj, "rig"):
        return obj
    # A user's object took the name earlier: ours was suffixed, find it by tag.
    for obj in bpy.data.objects:
        if obj.type == 'ARMATURE' and _made(obj, "rig") and obj.get("armrl_name") == name:
            return obj
    return None


def build_rig(scene, rig: Rig, name: str = "ArmatureRL") -> bpy.types.Object:
    """The rig as an armature object in ``scene``, with a simple visible body.

    An armature this extension made earlier under ``name`` is reused (its
    animation and any user children survive) and its bones and body rebuilt;
    a user's object of that name is never touched.
    """
    _ensure_object_mode()
    obj = _rig_to_rebuild(name)
    armature = bpy.data.armatures.new(name)
    _mark(armature, "rig")
    armature.display_type = 'OCTAHEDRAL'
    if obj is None:
        obj = bpy.data.objects.new(name, armature)
    else:
        old = obj.data
        obj.data = armature
        if old is not None and old.users == 0:
            bpy.data.armatures.remove(old)
        for child in _our_children(obj, "body"):
            _remove_object(child)
    _mark(obj, "rig", armrl_name=name)
    obj["armrl_unit"] = float(rig.unit)
    obj["armrl_rig"] = json.dumps(rig.to_dict())
    obj.show_in_front = True
    _link(obj, scene.collection)

    view_layer = _view_layer(scene)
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
    _update(obj)
    return obj


def _mesh_object(name: str, build, material, arm_obj, bone: str, basis: Matrix, collection):
    mesh = bpy.data.meshes.new(name)
    geometry = bmesh.new()
    try:
        build(geometry)
        geometry.to_mesh(mesh)
    finally:
        geometry.free()
    for polygon in mesh.polygons:
        polygon.use_smooth = True
    mesh.materials.append(material)
    _mark(mesh, "body")
    obj = bpy.data.objects.new(name, mesh)
    _mark(obj, "body")
    obj.parent = arm_obj
    obj.parent_type = 'BONE'
    obj.parent_bone = bone
    # A bone child sits at the bone's tail in the bone's frame (Y along the
    # bone); ``basis`` places the mesh relative to that.
    obj.matrix_parent_inverse = Matrix.Identity(4)
    obj.matrix_basis = basis
    obj.hide_select = True  # clicks select the rig, not its skin
    _link(obj, collection)
    return obj


def _build_body(scene, arm_obj, rig: Rig, rest) -> None:
    unit = rig.unit
    skin = _material("ArmRL skin", (0.80, 0.58, 0.46), roughness=0.7)
    chalk = _material("ArmRL chalk", (1.0, 1.0, 1.0), roughness=0.9, emission=1.5)
    along_y = Matrix.Rotation(-math.pi / 2, 4, 'X')  # a cone's Z onto the bone's Y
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


def rig_of_object(obj) -> Rig:
    """The engine rig stored on an armature built by `build_rig`."""
    text = obj.get("armrl_rig") if obj is not None else None
    name = getattr(obj, "name", None)
    if not isinstance(text, str):
        raise ArmatureRLError(
            f"{name!r} is not an Armature RL rig (it has no armrl_rig property); build one first"
            if obj is not None else "no object given: select an Armature RL rig")
    try:
        data = json.loads(text)
    except ValueError as error:
        raise ArmatureRLError(f"{name!r}: its armrl_rig property is not valid JSON ({error})") from None
    return rig_from_dict(data)


def set_pose(obj, rig: Rig, pose_degrees: Sequence[float]) -> None:
    """Put the joints at ``pose_degrees`` (one angle per joint) and update the view layer."""
    pose = [float(a) for a in pose_degrees]
    if len(pose) != len(rig.joints):
        raise ArmatureRLError(
            f"a {rig.id} pose has {len(rig.joints)} angles "
            f"({', '.join(j.name for j in rig.joints)}), got {len(pose)}")
    for joint, angle in zip(rig.joints, pose):
        obj.pose.bones[joint.bone].rotation_euler = (0.0, 0.0, math.radians(angle))
    _update(obj)


def evaluated_hand(obj, depsgraph=None) -> np.ndarray:
    """The hand (tail of the last bone) as Blender evaluates it, in the thesis frame."""
    rig = rig_of_object(obj)
    _update(obj)
    source = obj.evaluated_get(depsgraph) if depsgraph is not None else obj
    tail = source.pose.bones[rig.joints[-1].bone].tail
    return to_thesis([tuple(tail)], float(obj.get("armrl_unit", rig.unit)))[0]


# ---------------------------------------------------------------------------
# board

def _board_local_y(rig: Rig) -> float:
    board_z = rig.board_z if rig.board_z is not None else 0.0
    gap = BOARD_GAP_BOARD if rig.board_z is not None else BOARD_GAP_PLANAR
    # Local y = -unit * z; the camera looks from -y, so "behind" is +y.
    return rig.unit * (-board_z + gap)


def _drawing_local_y(rig: Rig) -> float:
    board_z = rig.board_z if rig.board_z is not None else 0.0
    return rig.unit * (-board_z - TRACE_LIFT)


def build_board(scene, rig: Rig, arm_obj, guides: Iterable = ()) -> bpy.types.Object:
    """The blackboard behind the drawing plane, with optional faint guides.

    ``guides`` is a list of (name, vertices (n,3) in the thesis frame), e.g.
    the ideal figures; the board is 360x300 thesis units centred on the
    shoulder, grown to hold the guides plus a margin.
    """
    guides = [(str(n), np.atleast_2d(np.asarray(v, dtype=float))) for n, v in guides]
    half_w, half_h = BOARD_SIZE[0] / 2, BOARD_SIZE[1] / 2
    x0, x1, y0, y1 = -half_w, half_w, -half_h, half_h
    for _, vertices in guides:
        if len(vertices):
            x0 = min(x0, vertices[:, 0].min() - BOARD_MARGIN)
            x1 = max(x1, vertices[:, 0].max() + BOARD_MARGIN)
            y0 = min(y0, vertices[:, 1].min() - BOARD_MARGIN)
            y1 = max(y1, vertices[:, 1].max() + BOARD_MARGIN)
    u, y = rig.unit, _board_local_y(rig)
    # Counter-clockwise seen from -y, so the face normal points at the camera.
    corners = [(x0 * u, y, y0 * u), (x1 * u, y, y0 * u), (x1 * u, y, y1 * u), (x0 * u, y, y1 * u)]
    mesh = bpy.data.meshes.new(f"{arm_obj.name} board")
    mesh.from_pydata(corners, [], [(0, 1, 2, 3)])
    mesh.update()
    mesh.materials.append(_material("ArmRL board", (0.015, 0.06, 0.035), roughness=0.95))
    _mark(mesh, "board")

    old = _our_children(arm_obj, "board")
    if old:
        board = old[0]
        previous = board.data
        board.data = mesh
        if previous.users == 0:
            bpy.data.meshes.remove(previous)
        for extra in old[1:]:
            _remove_object(extra)
    else:
        board = bpy.data.objects.new(f"{arm_obj.name} board", mesh)
    _mark(board, "board", armrl_bounds=[x0, x1, y0, y1])
    _parent_local(board, arm_obj)
    _link(board, scene.collection)

    for child in _our_children(arm_obj, "guide"):
        _remove_object(child)
    guide_material = _material("ArmRL guide", (0.25, 0.4, 0.3), roughness=1.0)
    for name, vertices in guides:
        if len(vertices) < 2:
            continue
        points = to_local(vertices, u)
        points[:, 1] = (y + _drawing_local_y(rig)) / 2  # between board and chalk
        curve = _poly_curve(f"{arm_obj.name} guide {name}", points, 0.25 * u)
        curve.materials.append(guide_material)
        _mark(curve, "guide")
        guide = bpy.data.objects.new(f"{arm_obj.name} guide {name}", curve)
        _mark(guide, "guide", armrl_figure=name)
        _parent_local(guide, arm_obj)
        guide.hide_select = True
        _link(guide, scene.collection)
    return board


def _poly_curve(name: str, points: np.ndarray, radius: float):
    curve = bpy.data.curves.new(name, 'CURVE')
    curve.dimensions = '3D'
    curve.bevel_depth = radius
    curve.bevel_resolution = 2
    curve.use_fill_caps = True
    spline = curve.splines.new('POLY')
    spline.points.add(len(points) - 1)
    co = np.column_stack([points, np.ones(len(points))]).astype(np.float32)
    spline.points.foreach_set("co", co.ravel())
    return curve


# ---------------------------------------------------------------------------
# actions

def _interpolation_value(name: str) -> int:
    if name not in INTERPOLATIONS:
        raise ArmatureRLError(f"interpolation must be one of {', '.join(INTERPOLATIONS)}, got {name!r}")
    return bpy.types.Keyframe.bl_rna.properties["interpolation"].enum_items[name].value


def _new_channels(action, owner, id_type: str, channels: Sequence[tuple[str, int, str]]):
    """F-curves (data_path, index, group) in ``action`` for ``owner``: (slot, fcurves).

    The one place that knows both animation systems: 4.4 made actions
    layered (slot -> layer -> keyframe strip -> channelbag) and 5.0 removed
    the legacy ``Action.fcurves``; 4.2 and 4.3 only have the legacy one.
    """
    if not LAYERED_ACTIONS:
        curves = [action.fcurves.new(path, index=index, action_group=group) for path, index, group in channels]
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


def _fill(curve, frames: np.ndarray, values: np.ndarray, interpolation: int) -> None:
    """All keys of one F-curve at once (keyframe_insert grows with the key count)."""
    count = len(frames)
    curve.keyframe_points.add(count)
    co = np.column_stack([frames, values]).astype(np.float32).ravel()
    curve.keyframe_points.foreach_set("co", co)
    curve.keyframe_points.foreach_set("interpolation", [interpolation] * count)
    curve.update()


def _assign(block, action, slot) -> None:
    animation = block.animation_data_create()
    animation.action = action
    if slot is not None:
        animation.action_slot = slot


def _figure_name(record: dict) -> str:
    try:
        name = record["figure"]["name"]
    except (KeyError, TypeError):
        raise ArmatureRLError("a record needs figure.name") from None
    return str(name)


def _action_string(record: dict) -> str:
    actions = record.get("actions") if isinstance(record, dict) else None
    if not isinstance(actions, str):
        raise ArmatureRLError(f"figure {_figure_name(record)!r}: a record needs its action string 'actions'")
    return actions


def replay_record(rig: Rig, record: dict) -> np.ndarray:
    """The poses (N+1, J) in degrees of a record, replayed by the engine from its
    ``start_pose`` and ``actions``.  A record's own ``poses`` are never read:
    a file may lack them or hold ones that contradict its string."""
    name = _figure_name(record)
    actions = _action_string(record)
    try:
        start_pose = [float(angle) for angle in record["start_pose"]]
    except (KeyError, TypeError, ValueError):
        raise ArmatureRLError(f"figure {name!r}: a record needs 'start_pose', a list of angles") from None
    try:
        poses, _hand = replay(rig, start_pose, actions)
    except ArmatureRLError as error:
        raise ArmatureRLError(f"figure {name!r}: {error}") from None
    return poses


def figure_frames(record: dict, start_frame: int, frames_per_action: int) -> tuple[int, int]:
    """First and last frame of a figure baked at ``start_frame``.

    A figure lasts at least one frame, even with no action: Blender gives
    every NLA strip at least one frame, and the next figure must start after it.
    """
    duration = max(len(_action_string(record)) * int(frames_per_action), 1)
    return int(start_frame), int(start_frame) + duration


def alphabet_starts(records: Sequence[dict], start_frame: int = 1, frames_per_action: int = 6,
                    gap_frames: int = 12) -> list[int]:
    """The start frame of each figure laid one after another (shared by bake and traces)."""
    starts, frame = [], int(start_frame)
    for record in records:
        starts.append(frame)
        frame = figure_frames(record, frame, frames_per_action)[1] + int(gap_frames)
    return starts


@dataclass(frozen=True)
class LaidFigure:
    """One figure placed on the timeline: its record, its replayed poses, its first and last frame."""

    name: str
    record: dict
    poses: np.ndarray
    first: int
    last: int


def lay_out(rig: Rig, records: Sequence[dict], start_frame: int = 1, frames_per_action: int = 6,
            gap_frames: int = 12) -> list[LaidFigure]:
    """Check every record and place it on the timeline, touching nothing in the scene.

    Every bake goes through this first, so a bad record (no action string, a
    start pose off the grid, two figures of one name) is refused before
    anything is removed or changed.
    """
    if int(frames_per_action) < 1:
        raise ArmatureRLError(f"frames per action must be at least 1, got {frames_per_action}")
    if int(gap_frames) < 0:
        raise ArmatureRLError(f"gap frames must be 0 or more, got {gap_frames}")
    if int(start_frame) < 0:
        raise ArmatureRLError(f"the start frame must be 0 or more, got {start_frame}")
    records = list(records)
    if not records:
        raise ArmatureRLError("no figures to bake")
    laid, seen = [], {}
    for index, (record, start) in enumerate(zip(records, alphabet_starts(records, start_frame, frames_per_action,
                                                                         gap_frames))):
        name = _figure_name(record)
        if name in seen:
            raise ArmatureRLError(f"figures {seen[name] + 1} and {index + 1} are both named {name!r}: "
                                  f"rename one (a figure's action and trace are found by its name)")
        seen[name] = index
        first, last = figure_frames(record, start, frames_per_action)
        if last > MAX_FRAME:
            raise ArmatureRLError(f"figure {name!r} would end at frame {last}, past Blender's last frame "
                                  f"{MAX_FRAME}: use fewer frames per action or bake fewer figures")
        laid.append(LaidFigure(name, record, replay_record(rig, record), first, last))
    return laid


def _action_name(figure: str) -> str:
    return f"ArmRL {figure}"


def _make_action(arm_obj, rig: Rig, figure: LaidFigure, frames_per_action: int, interpolation: str):
    """A new action with one key per pose on each joint's Z rotation: (action, slot).

    Nothing else changes: the figure's earlier action stays until
    `_retire_old_actions` (so a failure later leaves the scene as it was).
    """
    interpolation_value = _interpolation_value(interpolation)
    record = figure.record
    action = bpy.data.actions.new(_action_name(figure.name))  # named properly by _retire_old_actions
    _mark(action, "action", armrl_figure=figure.name, armrl_object=arm_obj.name,
          armrl_actions=_action_string(record), armrl_start_frame=int(figure.first),
          armrl_frames_per_action=int(frames_per_action), armrl_seed=int(record.get("seed", 0) or 0),
          armrl_params=json.dumps(record.get("params", {})), armrl_interpolation=interpolation)
    action.use_fake_user = True
    channels = [(f'pose.bones["{bpy.utils.escape_identifier(j.bone)}"].rotation_euler', 2, j.bone)
                for j in rig.joints]
    slot, curves = _new_channels(action, arm_obj, 'OBJECT', channels)
    frames = int(figure.first) + int(frames_per_action) * np.arange(len(figure.poses), dtype=float)
    for k, curve in enumerate(curves):
        _fill(curve, frames, np.radians(figure.poses[:, k]), interpolation_value)
    return action, slot


def _retire_old_actions(arm_obj, new_actions: Sequence) -> None:
    """Remove the actions we made earlier for these figures on this armature; name the new ones."""
    for action in new_actions:
        figure = action["armrl_figure"]
        for old in list(bpy.data.actions):
            if (old not in new_actions and _made(old, "action") and old.get("armrl_figure") == figure
                    and old.get("armrl_object") == arm_obj.name):
                bpy.data.actions.remove(old)
        action.name = _action_name(figure)  # a user's action of that name makes ours .001
    _drop_empty_strips(arm_obj)


def _drop_empty_strips(arm_obj) -> None:
    animation = arm_obj.animation_data
    if animation is None:
        return
    for track in animation.nla_tracks:
        if track.name == TRACK_NAME:
            for strip in list(track.strips):
                if strip.action is None:
                    track.strips.remove(strip)


def _set_frame_range(arm_obj, laid: Sequence[LaidFigure]) -> None:
    scene = scene_of(arm_obj)
    first, last = laid[0].first, laid[-1].last
    scene.frame_start, scene.frame_end = first, max(last, first + 1)


def _bake_active(arm_obj, rig: Rig, figure: LaidFigure, frames_per_action: int,
                 interpolation: str) -> bpy.types.Action:
    action, slot = _make_action(arm_obj, rig, figure, frames_per_action, interpolation)
    _assign(arm_obj, action, slot)
    _retire_old_actions(arm_obj, [action])
    _set_frame_range(arm_obj, [figure])
    return action


def _one_line(error: BaseException) -> str:
    return "; ".join(line.strip() for line in str(error).splitlines() if line.strip()) or type(error).__name__


def _bake_track(arm_obj, rig: Rig, laid: Sequence[LaidFigure], frames_per_action: int,
                interpolation: str) -> list:
    """The figures as strips of ONE new NLA track; the old track and actions go only once it is made."""
    had_animation = arm_obj.animation_data is not None
    animation = arm_obj.animation_data_create()
    made, track = [], None
    try:
        for figure in laid:
            made.append(_make_action(arm_obj, rig, figure, frames_per_action, interpolation))
        track = animation.nla_tracks.new()
        track.name = TRACK_NAME  # "Armature RL.001" while the old track is there
        for i, ((action, slot), figure) in enumerate(zip(made, laid)):
            strip = track.strips.new(action.name, int(figure.first), action)
            if slot is not None and hasattr(strip, "action_slot"):
                strip.action_slot = slot
            strip.blend_type = 'REPLACE'
            # The first strip holds its start pose before it; later ones hold
            # their last pose through the gap (HOLD is only legal on the first).
            strip.extrapolation = 'HOLD' if i == 0 else 'HOLD_FORWARD'
    except RuntimeError as error:  # Blender refused a strip: put everything back as it was
        if track is not None:
            animation.nla_tracks.remove(track)
        for action, _slot in made:
            bpy.data.actions.remove(action)
        if not had_animation:
            arm_obj.animation_data_clear()
        raise ArmatureRLError(f"Blender refused the figures' NLA strips ({_one_line(error)}); "
                              f"nothing was changed") from None
    for old in [t for t in animation.nla_tracks if t.name == TRACK_NAME and t != track]:
        animation.nla_tracks.remove(old)
    actions = [action for action, _slot in made]
    _retire_old_actions(arm_obj, actions)
    track.name = TRACK_NAME
    for strip, action in zip(track.strips, actions):
        strip.name = action.name
    animation.action = None  # an active action would play over the strips
    _set_frame_range(arm_obj, laid)
    return actions


def bake_action(arm_obj, rig: Rig, record: dict, start_frame: int = 1, frames_per_action: int = 6,
                interpolation: str = 'LINEAR') -> bpy.types.Action:
    """Bake one learned figure as the armature's active action and return it.

    The start pose is keyed at ``start_frame`` and each action's pose
    ``frames_per_action`` later (the poses replayed from the record's
    action string); baking the figure again replaces only the action we
    made for it on this armature.
    """
    _interpolation_value(interpolation)
    (figure,) = lay_out(rig, [record], start_frame, frames_per_action, 0)
    return _bake_active(arm_obj, rig, figure, frames_per_action, interpolation)


def bake_alphabet(arm_obj, rig: Rig, records: Sequence[dict], start_frame: int = 1,
                  frames_per_action: int = 6, gap_frames: int = 12,
                  interpolation: str = 'LINEAR') -> list:
    """Bake every figure, one after another, as strips on ONE NLA track "Armature RL".

    Each action is keyed at its own place on the timeline so strips map time
    one to one.  One track, not a track per figure: strips default to HOLD,
    and an upper track's strip would then cover every other frame.  Every
    record is checked and laid out first; the old track goes only when the
    new one is whole.
    """
    _interpolation_value(interpolation)
    laid = lay_out(rig, records, start_frame, frames_per_action, gap_frames)
    return _bake_track(arm_obj, rig, laid, frames_per_action, interpolation)


@dataclass
class Baked:
    """What `bake_figures` made: the actions, each figure's (first, last) frame, the traces."""

    actions: list
    frames: list
    traces: list
    removed_traces: list


def bake_figures(scene, arm_obj, rig: Rig, records: Sequence[dict], start_frame: int = 1,
                 frames_per_action: int = 6, gap_frames: int = 12, interpolation: str = 'LINEAR',
                 traces: bool = True, active_action: bool = False) -> Baked:
    """THE bake, for the panel and the command line alike: keys, then chalk traces.

    The figures go one after another on the "Armature RL" track, or, with
    ``active_action``, the only figure becomes the rig's active action.
    Every record is checked and laid out before the scene changes.  Traces
    of figures not baked now would grow while the arm draws something else,
    so they are removed; with ``traces`` False every trace of this rig goes
    (they would no longer match the new timing), otherwise each baked figure
    gets its trace anew.
    """
    _interpolation_value(interpolation)
    laid = lay_out(rig, records, start_frame, frames_per_action, gap_frames)
    if active_action:
        if len(laid) != 1:
            raise ArmatureRLError(f"an active action holds one figure, got {len(laid)}")
        actions = [_bake_active(arm_obj, rig, laid[0], frames_per_action, interpolation)]
    else:
        actions = _bake_track(arm_obj, rig, laid, frames_per_action, interpolation)
    names = [figure.name for figure in laid]
    removed = remove_traces(arm_obj, keep=names if traces else ())
    made = []
    if traces:
        collection = _traces_collection(scene)
        made = [_build_trace(scene, arm_obj, rig, figure, collection) for figure in laid]
    return Baked(actions, [(figure.first, figure.last) for figure in laid], made, removed)


# ---------------------------------------------------------------------------
# chalk traces

def _traces_collection(scene):
    collection = next((c for c in bpy.data.collections
                       if _made(c, "traces") and c.get("armrl_name") == TRACES_COLLECTION), None)
    if collection is None:
        collection = bpy.data.collections.new(TRACES_COLLECTION)
        _mark(collection, "traces", armrl_name=TRACES_COLLECTION)
    if collection.name not in scene.collection.children:
        scene.collection.children.link(collection)
    return collection


def build_trace(scene, arm_obj, rig: Rig, record: dict, action_start_frame: int, frames_per_action: int,
                collection=None, chalk_width: float = CHALK_WIDTH) -> bpy.types.Object:
    """The chalk line of one figure baked at ``action_start_frame``, growing with the animation."""
    (figure,) = lay_out(rig, [record], action_start_frame, frames_per_action, 0)
    return _build_trace(scene, arm_obj, rig, figure, collection, chalk_width)


def _build_trace(scene, arm_obj, rig: Rig, figure: LaidFigure, collection=None,
                 chalk_width: float = CHALK_WIDTH) -> bpy.types.Object:
    """The chalk line of one laid-out figure, growing with the animation.

    The hand is sampled every frame from Blender's own evaluation (so the
    line follows the interpolated joints, not straight segments) and laid
    on the drawing plane in front of the board.  ``bevel_factor_end`` is
    keyed LINEAR from 0 at the figure's first frame to 1 at its last, with
    'RESOLUTION' mapping: the factor is then a fraction of the points, one
    per frame, so the line ends at the hand's point of the current frame.
    ('SPLINE' maps it to arc length, which the hand does not cover at a
    steady speed; 'SEGMENTS' measured the same as 'SPLINE' on a POLY spline.)
    """
    name_of_figure, first, last = figure.name, figure.first, figure.last
    collection = collection if collection is not None else _traces_collection(scene)
    for old in _our_children(arm_obj, "trace"):
        if old.get("armrl_figure") == name_of_figure:
            _remove_object(old)
    _remove_our_actions(name_of_figure, arm_obj.name, "trace_action")

    previous = scene.frame_current
    hands = []
    try:
        for frame in range(first, last + 1):
            scene.frame_set(frame)
            hands.append(evaluated_hand(arm_obj))
    finally:
        scene.frame_set(previous)
    points = to_local(np.asarray(hands), rig.unit)
    points[:, 1] = _drawing_local_y(rig)
    if np.ptp(points, axis=0).max() < 1e-9:  # a hand that never moves still shows a dot
        points[-1] += [1e-4 * rig.unit, 0, 0]

    name = f"{arm_obj.name} trace {name_of_figure}"
    curve = _poly_curve(name, points, 0.5 * chalk_width * rig.unit)
    curve.bevel_factor_mapping_end = 'RESOLUTION'
    curve.bevel_factor_start = 0.0
    curve.bevel_factor_end = 1.0
    curve.materials.append(_material("ArmRL chalk", (1.0, 1.0, 1.0), roughness=0.9, emission=1.5))
    _mark(curve, "trace", armrl_figure=name_of_figure)
    obj = bpy.data.objects.new(name, curve)
    _mark(obj, "trace", armrl_figure=name_of_figure, armrl_first_frame=first, armrl_last_frame=last)
    _parent_local(obj, arm_obj)
    obj.hide_select = True
    _link(obj, collection)

    action = bpy.data.actions.new(f"ArmRL trace {name_of_figure}")
    _mark(action, "trace_action", armrl_figure=name_of_figure, armrl_object=arm_obj.name)
    slot, (fcurve,) = _new_channels(action, curve, 'CURVE', [("bevel_factor_end", 0, "")])
    _fill(fcurve, np.array([first, last], dtype=float), np.array([0.0, 1.0]), _interpolation_value('LINEAR'))
    _assign(curve, action, slot)
    return obj


def build_traces(scene, arm_obj, rig: Rig, records: Sequence[dict], start_frame: int = 1,
                 frames_per_action: int = 6, gap_frames: int = 12) -> list:
    """One trace per figure of an alphabet baked by `bake_alphabet` with the same timing."""
    laid = lay_out(rig, records, start_frame, frames_per_action, gap_frames)
    collection = _traces_collection(scene)
    return [_build_trace(scene, arm_obj, rig, figure, collection) for figure in laid]


def _remove_our_actions(figure: str, owner_name: str, role: str) -> None:
    for action in list(bpy.data.actions):
        if (_made(action, role) and action.get("armrl_figure") == figure
                and action.get("armrl_object") == owner_name):
            bpy.data.actions.remove(action)


def remove_traces(arm_obj, keep: Iterable[str] = ()) -> list[str]:
    """Delete this rig's traces (with their actions) but those of the figures in ``keep``.

    For a rig whose alphabet is baked anew: `bake_alphabet` replaces the
    whole track, so a trace of a figure no longer on it would grow while the
    arm draws something else.  Returns the figures whose traces went.
    """
    keep = {str(name) for name in keep}
    removed = []
    for obj in _our_children(arm_obj, "trace"):
        figure = obj.get("armrl_figure")
        if figure not in keep:
            _remove_object(obj)
            _remove_our_actions(figure, arm_obj.name, "trace_action")
            removed.append(str(figure))
    return removed


# ---------------------------------------------------------------------------
# files

def _rig_family(arm_obj) -> list:
    """The armature and every object we made under it (body, board, guides, traces, ...)."""
    return [arm_obj] + [o for o in bpy.data.objects if o.parent == arm_obj and _made(o)
                        and o.get("armrl_role") not in ("camera", "light")]


def _select_only(scene, objects) -> None:
    view_layer = _view_layer(scene)
    for obj in view_layer.objects:
        obj.select_set(False)
    for obj in objects:
        if obj.name in view_layer.objects:
            obj.hide_select = False  # select_set is ignored on unselectable objects
            obj.select_set(True)
    view_layer.objects.active = objects[0]


def _finished_mesh(obj, scene):
    """A new mesh of curve object ``obj`` as it looks when finished: a trace at full length.

    The curve is copied without its animation (a trace's ``bevel_factor_end``
    is keyed from 0 to 1), the copy evaluated on a temporary object and
    meshed; the copy and the temporary object are removed again.
    """
    data = obj.data.copy()
    temporary = None
    try:
        if data.animation_data is not None:
            data.animation_data_clear()
        if _made(obj, "trace"):
            data.bevel_factor_start, data.bevel_factor_end = 0.0, 1.0
        temporary = bpy.data.objects.new("ArmRL export stand-in", data)
        scene.collection.objects.link(temporary)
        layer = _view_layer(scene)
        layer.update()
        depsgraph = layer.depsgraph
        mesh = bpy.data.meshes.new_from_object(temporary.evaluated_get(depsgraph), depsgraph=depsgraph)
    finally:
        if temporary is not None:
            bpy.data.objects.remove(temporary, do_unlink=True)
        bpy.data.curves.remove(data)
    mesh.name = obj.data.name
    if len(mesh.materials) == 0:
        for material in obj.data.materials:
            mesh.materials.append(material)
    return mesh


class _Exporting:
    """Select what we export and show the finished figures; put it all back after.

    The exporters take curves as they are at the exported frame (glTF drops a
    trace whose bevel is empty there), so every curve object among the
    exported ones goes out as a static mesh stand-in of its finished shape,
    under the curve object's own name (the curve is renamed meanwhile); the
    stand-ins are removed and the names, selection and frame put back after.
    """

    def __init__(self, arm_obj, objects, frame):
        self.scene = scene_of(arm_obj)
        self.objects = [arm_obj] + [o for o in (objects if objects is not None else _rig_family(arm_obj)[1:])
                                    if o != arm_obj]
        self.frame = frame
        self.stand_ins = []  # (curve object, its name, the mesh object standing in for it)

    def __enter__(self):
        _ensure_object_mode()
        layer = _view_layer(self.scene)
        self.saved = ([o for o in layer.objects if o.select_get()], layer.objects.active,
                      {o: o.hide_select for o in self.objects}, self.scene.frame_current)
        try:
            # The exporters take geometry at the current frame: at the last one
            # the arm has finished (the stand-ins do not depend on it).
            self.scene.frame_set(int(self.frame if self.frame is not None else self.scene.frame_end))
            exported = [self._stand_in(o) if o.type == 'CURVE' else o for o in self.objects]
            _select_only(self.scene, exported)
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def _stand_in(self, obj):
        mesh = _finished_mesh(obj, self.scene)
        name = obj.name
        obj.name = "ArmRL exporting " + name[:40]  # frees the name for the stand-in
        stand_in = bpy.data.objects.new(name, mesh)
        self.stand_ins.append((obj, name, stand_in))
        stand_in.parent = obj.parent
        stand_in.parent_type = obj.parent_type
        if obj.parent_type == 'BONE':
            stand_in.parent_bone = obj.parent_bone
        stand_in.matrix_parent_inverse = obj.matrix_parent_inverse.copy()
        stand_in.matrix_basis = obj.matrix_basis.copy()
        for collection in obj.users_collection or (self.scene.collection,):
            collection.objects.link(stand_in)
        return stand_in

    def __exit__(self, *exc):
        selected, active, hide, frame = self.saved
        for obj, name, stand_in in reversed(self.stand_ins):
            mesh = stand_in.data
            bpy.data.objects.remove(stand_in, do_unlink=True)
            if mesh is not None and mesh.users == 0:
                bpy.data.meshes.remove(mesh)
            obj.name = name
        self.stand_ins = []
        layer = _view_layer(self.scene)
        layer.update()  # the layer's object list still holds the removed stand-ins until synced
        for obj in layer.objects:
            if obj is not None:
                obj.select_set(False)
        for obj, value in hide.items():
            obj.hide_select = value
        for obj in selected:
            obj.select_set(True)
        layer.objects.active = active
        self.scene.frame_set(frame)
        return False


def export_fbx(path, arm_obj, objects=None, force: bool = False, frame: int | None = None,
               all_actions: bool = True) -> Path:
    """FBX of the rig with its baked animation; curves (traces, guides) go as finished static meshes.

    ``all_actions`` writes every action of this armature as a take;
    otherwise only the current animation (the NLA or the active action).
    """
    path = _check_output(path, force, (".fbx",))
    with _Exporting(arm_obj, objects, frame):
        result = bpy.ops.export_scene.fbx(
            filepath=str(path), use_selection=True, add_leaf_bones=False, bake_anim=True,
            bake_anim_use_all_actions=all_actions, bake_anim_use_nla_strips=not all_actions,
            bake_anim_force_startend_keying=True, object_types={'ARMATURE', 'MESH', 'OTHER', 'EMPTY'},
            axis_forward='-Z', axis_up='Y')
    if 'FINISHED' not in result or not path.exists():
        raise ArmatureRLError(f"{path}: the FBX exporter did not write the file")
    return path


def export_glb(path, arm_obj, objects=None, force: bool = False, frame: int | None = None) -> Path:
    """glTF binary of the rig, its animation and the finished traces (static meshes).

    The animation is the scene's whole timeline as ONE glTF animation
    (``export_animation_mode='SCENE'``): the alphabet plays in order, as in
    Blender.  The default 'ACTIONS' mode wrote one animation per strip at its
    absolute offset and warned that a track of several strips is not supported.
    """
    path = _check_output(path, force, (".glb",))
    with _Exporting(arm_obj, objects, frame):
        result = bpy.ops.export_scene.gltf(filepath=str(path), export_format='GLB', use_selection=True,
                                           export_animations=True, export_animation_mode='SCENE',
                                           export_apply=False)
    if 'FINISHED' not in result or not path.exists():
        raise ArmatureRLError(f"{path}: the glTF exporter did not write the file")
    return path


def save_blend_copy(path, force: bool = False) -> Path:
    """A copy of the current file at ``path``; the open file keeps its own name."""
    path = _check_output(path, force, (".blend",))
    filepaths = bpy.context.preferences.filepaths
    versions = filepaths.save_version
    filepaths.save_version = 0  # no .blend1 beside an overwritten copy
    try:
        result = bpy.ops.wm.save_as_mainfile(filepath=str(path), copy=True, check_existing=False)
    finally:
        filepaths.save_version = versions
    if 'FINISHED' not in result:
        raise ArmatureRLError(f"{path}: Blender could not save the file")
    return path


# ---------------------------------------------------------------------------
# render

def _our_scene_object(scene, role: str, arm_obj, make):
    for obj in scene.objects:
        if _made(obj, role) and obj.parent == arm_obj:
            return obj
    obj = make()
    _mark(obj, role)
    _parent_local(obj, arm_obj)
    _link(obj, scene.collection)
    return obj


def frame_camera(scene, arm_obj, rig: Rig | None = None) -> bpy.types.Object:
    """Our camera facing the board from the front, framing it whole.

    Blender's front view: the camera is on the -Y side looking +Y, so
    armature +X (thesis x) is right and +Z (thesis y) is up: the drawing
    reads unmirrored.  The arm is behind the board seen from there (arm4);
    the planar arm2 is in front of its board.
    """
    rig = rig if rig is not None else rig_of_object(arm_obj)
    board = next(iter(_our_children(arm_obj, "board")), None)
    if board is not None and "armrl_bounds" in board:
        x0, x1, y0, y1 = (float(v) for v in board["armrl_bounds"])
    else:
        x0, x1, y0, y1 = -BOARD_SIZE[0] / 2, BOARD_SIZE[0] / 2, -BOARD_SIZE[1] / 2, BOARD_SIZE[1] / 2
    u = rig.unit

    def make():
        data = bpy.data.cameras.new("ArmRL camera")
        _mark(data, "camera")
        return bpy.data.objects.new("ArmRL camera", data)

    camera = _our_scene_object(scene, "camera", arm_obj, make)
    width, height = (x1 - x0) * u, (y1 - y0) * u
    aspect = scene.render.resolution_x / max(scene.render.resolution_y, 1)
    camera.data.type = 'ORTHO'
    camera.data.ortho_scale = max(width, height * aspect) * 1.02
    camera.data.clip_start = 0.01
    distance = max(width, height) * 2 + 1.0
    camera.data.clip_end = distance * 4
    camera.location = ((x0 + x1) / 2 * u, _drawing_local_y(rig) - distance, (y0 + y1) / 2 * u)
    camera.rotation_mode = 'XYZ'
    camera.rotation_euler = (math.pi / 2, 0.0, 0.0)  # looks along +Y, up is +Z
    scene.camera = camera

    def make_light():
        data = bpy.data.lights.new("ArmRL light", 'SUN')
        _mark(data, "light")
        return bpy.data.objects.new("ArmRL light", data)

    light = _our_scene_object(scene, "light", arm_obj, make_light)
    light.data.energy = 3.0
    light.rotation_mode = 'XYZ'
    light.rotation_euler = (math.radians(70), 0.0, math.radians(-20))  # from the front, above
    return camera


class _ShortRenderLog:
    """Keep a background render's log short: drop Blender 4.x's status lines.

    Blender 4.x run in background prints a ``Fra:1 Mem:... | Sample 3/16``
    line on stdout for every status update of a render (dozens per still) and
    has no setting to stop it; 5.0 sends them to its log, which is quiet by
    default.  So with 4.x in background, stdout's file descriptor goes to a
    temporary file during the render, and afterwards every other line
    (``Saved:``, ``Time:``, warnings, errors) is passed on unchanged.  Where
    any of that is not possible (no POSIX, no file descriptor 1) nothing is
    filtered.
    """

    def __init__(self, enabled: bool = True):
        self.enabled = (enabled and bpy.app.background and bpy.app.version < (5, 0) and os.name == "posix")
        self.original = None

    @staticmethod
    def _flush() -> None:
        for stream in (sys.stdout, sys.__stdout__):
            try:
                stream.flush()
            except (AttributeError, ValueError, OSError):
                pass
        try:
            import ctypes

            ctypes.CDLL(None).fflush(None)  # Blender's own printf buffer
        except (OSError, AttributeError, TypeError):
            pass

    def __enter__(self):
        if not self.enabled:
            return self
        try:
            self.log = tempfile.TemporaryFile()
            self._flush()
            self.original = os.dup(1)
            os.dup2(self.log.fileno(), 1)
        except (OSError, ValueError):
            if self.original is not None:
                os.close(self.original)
            self.original = None
        return self

    def __exit__(self, *exc):
        if self.original is None:
            return False
        self._flush()
        os.dup2(self.original, 1)
        os.close(self.original)
        self.original = None
        self.log.seek(0)
        kept = [line for line in self.log.read().splitlines(keepends=True) if not line.startswith(b"Fra:")]
        self.log.close()
        if kept:
            os.write(1, b"".join(kept))
        return False


def render_still(scene, path, width: int = 640, height: int = 480, frame: int | None = None,
                 engine: str = 'CYCLES', samples: int = 16, arm_obj=None, force: bool = False,
                 short_log: bool = True) -> Path:
    """Render one PNG of the board from the front with our camera and light.

    Cycles runs on the CPU and Workbench works headless; EEVEE is accepted
    but slow without a GPU.  The scene's render settings and frame are put
    back afterwards; the camera becomes the scene camera.  ``short_log``
    drops Blender 4.x's per-sample status lines from a background run's
    stdout (see `_ShortRenderLog`).
    """
    path = _check_output(path, force, (".png",))
    # The engine list is dynamic (add-ons register engines): ask the scene.
    engine = {"WORKBENCH": "BLENDER_WORKBENCH",
              "EEVEE": "BLENDER_EEVEE_NEXT" if bpy.app.version < (5, 0) else "BLENDER_EEVEE"}.get(engine, engine)
    previous_engine = scene.render.engine
    try:
        scene.render.engine = engine
    except TypeError:
        raise ArmatureRLError(f"render engine {engine!r} is not available here "
                              f"(try 'CYCLES' or 'BLENDER_WORKBENCH')") from None
    finally:
        scene.render.engine = previous_engine
    if width < 4 or height < 4:
        raise ArmatureRLError(f"image size {width}x{height} is too small")
    arm_obj = arm_obj if arm_obj is not None else find_rig_object(scene, several="first")
    render = scene.render
    saved = (render.engine, render.resolution_x, render.resolution_y, render.resolution_percentage,
             render.filepath, render.image_settings.file_format, scene.frame_current)
    try:
        render.engine = engine
        render.resolution_x, render.resolution_y, render.resolution_percentage = int(width), int(height), 100
        render.image_settings.file_format = 'PNG'
        render.filepath = str(path)
        if engine == 'CYCLES':
            scene.cycles.device = 'CPU'
            scene.cycles.samples = int(samples)
            scene.cycles.use_denoising = False
        if scene.world is None:
            world = bpy.data.worlds.new("ArmRL world")
            _mark(world, "world")
            world.color = (0.05, 0.05, 0.05)
            scene.world = world
        frame_camera(scene, arm_obj)
        scene.frame_set(int(frame if frame is not None else scene.frame_end))
        with _ShortRenderLog(short_log):
            bpy.ops.render.render(write_still=True, scene=scene.name)
    finally:
        (render.engine, render.resolution_x, render.resolution_y, render.resolution_percentage,
         render.filepath, render.image_settings.file_format, frame_now) = saved
        scene.frame_set(frame_now)
    if not path.exists():
        raise ArmatureRLError(f"{path}: the render did not write an image")
    return path
