"""The conventions every part of the scene library shares.

* Thesis point ``p`` is armature-local ``unit * C @ p`` (the thesis's y is up).
* Everything this extension creates carries the custom property
  ``armrl_made = True`` plus an ``armrl_role``; builders replace only such
  data-blocks, found by these tags, never by a name a user can also use.
* Objects that belong to a rig (body, board, guides, traces, camera) are
  parented to the armature object with an identity parent inverse, so their
  geometry is written in armature-local coordinates and follows the rig.
"""

from __future__ import annotations

import uuid
from pathlib import Path
from typing import Sequence

import bpy
import numpy as np
from mathutils import Matrix

from ..armature_rl.common.errors import ArmatureRLError
from ..armature_rl.common.safe_io import check_output_path

# Thesis frame -> armature-local axes (x, -z, y).
C = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


NAME_BYTES = 63  # Blender's limit on a data-block's, a bone's or a track's name, in UTF-8 bytes


def fit_name(text: str, limit: int = NAME_BYTES) -> str:
    """``text`` cut to Blender's name limit in UTF-8 bytes (not characters: a non-ASCII name would
    overflow and Blender would cut it elsewhere), at a character boundary."""
    return text.encode("utf-8")[:limit].decode("utf-8", "ignore")


def to_local(points, unit: float) -> np.ndarray:
    """Thesis points (n,3) -> armature-local (n,3)."""
    return unit * (np.atleast_2d(np.asarray(points, dtype=float)) @ C.T)


def to_thesis(points, unit: float) -> np.ndarray:
    """Armature-local points (n,3) -> thesis frame (n,3); C is orthogonal."""
    return (np.atleast_2d(np.asarray(points, dtype=float)) @ C) / unit


def mark(block, role: str, **props) -> None:
    """Tag ``block`` as made by this extension, in ``role``, with extra properties."""
    block["armrl_made"] = True
    block["armrl_role"] = role
    for key, value in props.items():
        block[key] = value


def is_ours(block, role: str | None = None) -> bool:
    return bool(block.get("armrl_made")) and (role is None or block.get("armrl_role") == role)


def owner_key(arm_obj) -> str:
    """A key of the armature that survives renaming it, given on first use: what this
    extension makes for a rig (actions, traces) is tagged with it, never found by name."""
    key = arm_obj.get("armrl_uid")
    if not isinstance(key, str) or not key:
        key = uuid.uuid4().hex
        arm_obj["armrl_uid"] = key
    return key


def belongs_to(block, arm_obj) -> bool:
    """Whether ``block`` was made by this extension for ``arm_obj``."""
    return is_ours(block) and block.get("armrl_owner") == owner_key(arm_obj)


def view_layer_of(scene) -> bpy.types.ViewLayer:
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


def scene_fps(scene) -> float:
    """The frames a second the scene plays at (what the engine times a bake by)."""
    return scene.render.fps / scene.render.fps_base


def update(obj) -> None:
    view_layer_of(scene_of(obj)).update()


def is_rig_object(obj) -> bool:
    """An Armature RL rig: an armature carrying the engine rig as ``armrl_rig``."""
    return obj is not None and obj.type == 'ARMATURE' and "armrl_rig" in obj


def find_rig_object(scene=None, name: str | None = None, several: str = "error",
                    hint: str = "") -> bpy.types.Object:
    """The lookup of a rig object for every caller.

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


def object_in_scene(obj, scene) -> bool:
    """True when ``obj`` still exists and is linked into ``scene``."""
    if obj is None:
        return False
    try:
        return scene.objects.get(obj.name) == obj
    except ReferenceError:  # the object was removed from bpy.data
        return False


def remove_object(obj) -> None:
    """Delete one of our objects, with its data and its action when only we used them."""
    data = obj.data
    actions = []
    for block in (obj, data):
        animation = getattr(block, "animation_data", None) if block is not None else None
        if animation is not None and animation.action is not None and is_ours(animation.action):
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


def our_children(arm_obj, role: str) -> list:
    return [o for o in bpy.data.objects if o.parent == arm_obj and is_ours(o, role)]


def link(obj, collection) -> None:
    if obj.name not in collection.objects:
        collection.objects.link(obj)


def parent_local(obj, arm_obj) -> None:
    """Parent to the armature object so local coordinates are armature-local."""
    obj.parent = arm_obj
    obj.parent_type = 'OBJECT'
    obj.matrix_parent_inverse = Matrix.Identity(4)


def ensure_object_mode() -> None:
    if bpy.context.mode != 'OBJECT' and bpy.context.view_layer.objects.active is not None:
        bpy.ops.object.mode_set(mode='OBJECT')


def material(key: str, color, roughness: float = 0.6, emission: float = 0.0, alpha: float = 1.0):
    """Our material named ``key``, created once; a user's material of that name is left alone."""
    for existing in bpy.data.materials:
        if is_ours(existing, "material") and existing.get("armrl_key") == key:
            return existing
    made = bpy.data.materials.new(key)
    mark(made, "material", armrl_key=key)
    # 5.0 always uses nodes and deprecates the switch; 4.x needs it on.
    if made.node_tree is None:
        made.use_nodes = True
    rgba = (*color, 1.0)
    made.diffuse_color = (*color, alpha)  # Workbench and the solid viewport
    bsdf = next((n for n in made.node_tree.nodes if n.type == 'BSDF_PRINCIPLED'), None)
    if bsdf is None:
        bsdf = made.node_tree.nodes.new("ShaderNodeBsdfPrincipled")
        output = next(n for n in made.node_tree.nodes if n.type == 'OUTPUT_MATERIAL')
        made.node_tree.links.new(bsdf.outputs[0], output.inputs[0])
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
    return made


def chalk_material():
    return material("ArmRL chalk", (1.0, 1.0, 1.0), roughness=0.9, emission=1.5)


def check_output(path, force: bool = False, suffixes: Sequence[str] = (".blend",)) -> Path:
    """A path we may write, by the engine's one check, made absolute."""
    return check_output_path(path, force=force, suffixes=tuple(suffixes)).resolve()


def poly_curve(name: str, points: np.ndarray, radius: float):
    """A 3D POLY curve through ``points`` (armature-local), beveled to ``radius``."""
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
