"""Export the animated rig (FBX, glTF, BVH) and save a copy of the .blend file.

Each opens a file browser; an existing file is kept unless Overwrite is
ticked.  The writing itself is `scene.export`'s.
"""

from __future__ import annotations

import bpy

from ..armature_rl.files.records import check_record_fits
from ..armature_rl.common.safe_io import write_text_safely
from ..armature_rl.files.svg import drawing_svg
from ..scene.convention import check_output
from ..scene.export import export_bvh, export_fbx, export_glb, save_blend_copy
from ..scene.rig import require_rig
from ..scene.store import scene_records
from .common import ExportBase, poll_alphabet, poll_rig_chosen, poll_scene, user_errors


class _RigExport(ExportBase):
    """An export of the scene's rig; subclasses name the format and its writer."""

    # Undo off (bl_options without UNDO): writes a file; the scene is left as it was.
    bl_options = {'REGISTER'}

    @classmethod
    def poll(cls, context):
        return poll_rig_chosen(cls, context)

    def writer_options(self) -> dict:
        """The format's own options, passed to its writer."""
        return {}

    @user_errors
    def execute(self, context):
        obj, _rig = require_rig(context.scene)
        path = self.writer(bpy.path.abspath(self.filepath), obj, force=self.force, **self.writer_options())
        self.report({'INFO'}, f"Wrote {path}")
        return {'FINISHED'}


class ARMRL_OT_export_fbx(_RigExport, bpy.types.Operator):
    """Export the rig with its baked animation as FBX"""

    bl_idname = "armrl.export_fbx"
    bl_label = "Export FBX"
    filename_ext = ".fbx"
    filter_glob: bpy.props.StringProperty(default="*.fbx", options={'HIDDEN'})
    takes: bpy.props.EnumProperty(
        name="Takes",
        description="How the animation goes into the file",
        items=(('SCENE', "Whole Timeline", "One take of the whole timeline as Blender plays it, figure after figure"),
               ('FIGURES', "One per Figure", "A take for each figure's action")),
        default='SCENE',
    )
    writer = staticmethod(export_fbx)

    def writer_options(self) -> dict:
        return {"takes": self.takes}


class ARMRL_OT_export_glb(_RigExport, bpy.types.Operator):
    """Export the scene (rig, board, traces) with its animation as binary glTF"""

    bl_idname = "armrl.export_glb"
    bl_label = "Export glTF"
    filename_ext = ".glb"
    filter_glob: bpy.props.StringProperty(default="*.glb", options={'HIDDEN'})
    writer = staticmethod(export_glb)


class ARMRL_OT_export_bvh(_RigExport, bpy.types.Operator):
    """Export the armature's baked animation as BVH (motion capture), by Blender's own BVH exporter"""

    bl_idname = "armrl.export_bvh"
    bl_label = "Export BVH"
    filename_ext = ".bvh"
    filter_glob: bpy.props.StringProperty(default="*.bvh", options={'HIDDEN'})
    writer = staticmethod(export_bvh)


class ARMRL_OT_save_blend_copy(ExportBase, bpy.types.Operator):
    """Save a copy of the .blend file (the alphabet is stored in it); the open file stays as it is"""

    bl_idname = "armrl.save_blend_copy"
    bl_label = "Save .blend Copy"
    # Undo off: writes a file; the scene is left as it was.
    bl_options = {'REGISTER'}

    filename_ext = ".blend"
    filter_glob: bpy.props.StringProperty(default="*.blend", options={'HIDDEN'})

    @classmethod
    def poll(cls, context):
        return poll_scene(cls, context)

    @user_errors
    def execute(self, context):
        path = save_blend_copy(bpy.path.abspath(self.filepath), force=self.force)
        self.report({'INFO'}, f"Saved a copy as {path}")
        return {'FINISHED'}


class ARMRL_OT_export_svg(ExportBase, bpy.types.Operator):
    """Write what the chalk drew (the pen-down path of every figure of the alphabet) as SVG"""

    bl_idname = "armrl.export_svg"
    bl_label = "Export Drawing (SVG)"
    # Undo off: writes a file; the scene is left as it was.
    bl_options = {'REGISTER'}

    filename_ext = ".svg"
    filter_glob: bpy.props.StringProperty(default="*.svg", options={'HIDDEN'})

    @classmethod
    def poll(cls, context):
        return poll_rig_chosen(cls, context) and poll_alphabet(cls, context)

    @user_errors
    def execute(self, context):
        _obj, rig = require_rig(context.scene)
        records = scene_records(context.scene.armrl)
        for record in records:
            check_record_fits(record, rig)
        path = check_output(bpy.path.abspath(self.filepath), self.force, (".svg",))
        write_text_safely(path, drawing_svg(records, rig), force=self.force)
        self.report({'INFO'}, f"Wrote {path}")
        return {'FINISHED'}


CLASSES = (
    ARMRL_OT_export_fbx,
    ARMRL_OT_export_glb,
    ARMRL_OT_export_bvh,
    ARMRL_OT_save_blend_copy,
    ARMRL_OT_export_svg,
)
