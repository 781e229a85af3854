"""Files: FBX, glTF and BVH of the rig with its animation, and a copy of the .blend."""

from __future__ import annotations

from pathlib import Path

import bpy

from ..armature_rl.common.errors import ArmatureRLError
from .convention import check_output, ensure_object_mode, is_ours, scene_of, view_layer_of

FBX_TAKES = ("SCENE", "FIGURES")


def _rig_family(arm_obj) -> list:
    """The armature, every object we made under it (body, board, guides, traces, ...) and, on a
    user's armature, the meshes it deforms (the character goes with its animation)."""
    def deformed(obj) -> bool:
        return obj.type == 'MESH' and any(m.type == 'ARMATURE' and m.object == arm_obj for m in obj.modifiers)

    return [arm_obj] + [o for o in bpy.data.objects if o is not arm_obj and (
        (o.parent == arm_obj and is_ours(o) and o.get("armrl_role") not in ("camera", "light"))
        or (not is_ours(o) and deformed(o)))]


def _select_only(scene, objects) -> None:
    view_layer = view_layer_of(scene)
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
        if is_ours(obj, "trace"):
            data.bevel_factor_start, data.bevel_factor_end = 0.0, 1.0
        temporary = bpy.data.objects.new("ArmRL export stand-in", data)
        scene.collection.objects.link(temporary)
        layer = view_layer_of(scene)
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
        ensure_object_mode()
        layer = view_layer_of(self.scene)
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
        layer = view_layer_of(self.scene)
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
               takes: str = "SCENE") -> Path:
    """FBX of the rig with its baked animation; curves (traces, guides) go as finished static meshes.

    ``takes`` "SCENE" writes ONE take of the whole timeline as Blender plays
    it (the NLA track, figure after figure, as the .blend and the glTF play);
    "FIGURES" writes every action of this armature as a take of its own.
    Curves are written unsimplified, key for key.  (Blender's FBX importer
    shifts an animation by its Animation Offset, 1 frame by default.)
    """
    if takes not in FBX_TAKES:
        raise ArmatureRLError(f"FBX takes must be one of {', '.join(FBX_TAKES)}, got {takes!r}")
    path = check_output(path, force, (".fbx",))
    with _Exporting(arm_obj, objects, frame):
        result = bpy.ops.export_scene.fbx(
            filepath=str(path), use_selection=True, add_leaf_bones=False, bake_anim=True,
            bake_anim_use_all_actions=takes == "FIGURES", bake_anim_use_nla_strips=False,
            bake_anim_force_startend_keying=True, bake_anim_simplify_factor=0.0,
            object_types={'ARMATURE', 'MESH', 'OTHER', 'EMPTY'}, axis_forward='-Z', axis_up='Y')
    if 'FINISHED' not in result or not path.exists():
        raise ArmatureRLError(f"{path}: the FBX exporter did not write the file")
    return path


def export_glb(path, arm_obj, objects=None, force: bool = False, frame: int | None = None) -> Path:
    """glTF binary of the rig, its animation and the finished traces (static meshes).

    The animation is the scene's whole timeline as ONE glTF animation
    (``export_animation_mode='SCENE'``): the alphabet plays in order, as in
    Blender.  The default 'ACTIONS' mode wrote one animation per strip at its
    absolute offset and warned that a track of several strips is not supported; SCENE mode splits
    by object unless told not to (the look's head and free arm are objects of their own).
    """
    path = check_output(path, force, (".glb",))
    # The exporter logs every primitive at INFO unless Blender's debug value says
    # otherwise (1: warnings and errors only); its own log level option is unusable.
    debug_value = bpy.app.debug_value
    bpy.app.debug_value = 1 if debug_value == 0 else debug_value
    try:
        with _Exporting(arm_obj, objects, frame):
            result = bpy.ops.export_scene.gltf(filepath=str(path), export_format='GLB', use_selection=True,
                                               export_animations=True, export_animation_mode='SCENE',
                                               export_anim_scene_split_object=False, export_apply=False)
    finally:
        bpy.app.debug_value = debug_value
    if 'FINISHED' not in result or not path.exists():
        raise ArmatureRLError(f"{path}: the glTF exporter did not write the file")
    return path


def export_bvh(path, arm_obj, force: bool = False) -> Path:
    """BVH (motion capture) of the armature's baked animation over the scene's frame range, by Blender's
    own exporter (``io_anim_bvh``, a core add-on: enabled here if it is not), each bone in its own
    rotation order; the hierarchy is the armature's whole (BVH holds bones only, no meshes or chalk).
    Offsets are in metres: the exporter writes the armature's own units, so an object scaled 0.01 (FBX
    and Mixamo imports, bones in centimetres) is exported at its scale."""
    import addon_utils

    path = check_output(path, force, (".bvh",))
    if not hasattr(bpy.ops.export_anim, "bvh") or not addon_utils.check("io_anim_bvh")[1]:
        addon_utils.enable("io_anim_bvh", default_set=False)
    scene = scene_of(arm_obj)
    with _Exporting(arm_obj, [], None):
        metres = abs(arm_obj.matrix_world.to_3x3().determinant()) ** (1.0 / 3.0)  # per armature unit
        result = bpy.ops.export_anim.bvh(filepath=str(path), check_existing=False, global_scale=metres,
                                         frame_start=scene.frame_start, frame_end=scene.frame_end,
                                         rotate_mode='NATIVE', root_transform_only=False)
    if 'FINISHED' not in result or not path.exists():
        raise ArmatureRLError(f"{path}: the BVH exporter did not write the file")
    return path


def save_blend_copy(path, force: bool = False) -> Path:
    """A copy of the current file at ``path``; the open file keeps its own name."""
    path = check_output(path, force, (".blend",))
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

