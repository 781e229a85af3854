"""The scene's alphabet: remove a figure, import and export alphabet JSON, apply a learning preset.

Import reads the whole file through the engine's strict loader before it
touches the scene: a bad file is reported and the alphabet keeps every item.
"""

from __future__ import annotations

import bpy
from bpy_extras.io_utils import ImportHelper

from ..armature_rl.common.errors import ArmatureRLError
from ..armature_rl.core.params import load_params
from ..armature_rl.files.records import load_alphabet, save_alphabet
from ..scene.presets import preset_folders
from ..scene.store import active_item, scene_records, store_records
from .common import ExportBase, poll_alphabet, poll_scene, user_errors


class ARMRL_OT_remove_figure(bpy.types.Operator):
    """Remove the active figure from the alphabet (its baked action, if any, is kept)"""

    bl_idname = "armrl.remove_figure"
    bl_label = "Remove Figure"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        if not poll_alphabet(cls, context):
            return False
        if active_item(context.scene.armrl) is None:
            cls.poll_message_set("No figure is selected in the list")
            return False
        return True

    def execute(self, context):
        props = context.scene.armrl
        index = props.alphabet_index
        name = props.alphabet[index].name
        props.alphabet.remove(index)
        props.alphabet_index = max(0, min(index, len(props.alphabet) - 1))
        self.report({'INFO'}, f"Removed {name}")
        return {'FINISHED'}


class ARMRL_OT_import_alphabet(ImportHelper, bpy.types.Operator):
    """Read an alphabet JSON file into the scene (same-named figures are replaced)"""

    bl_idname = "armrl.import_alphabet"
    bl_label = "Import Alphabet"
    bl_options = {'REGISTER', 'UNDO'}

    filename_ext = ".json"
    filter_glob: bpy.props.StringProperty(default="*.json", options={'HIDDEN'})
    replace_all: bpy.props.BoolProperty(
        name="Replace Alphabet",
        description="Remove the scene's figures first instead of merging the file into them",
        default=False,
    )

    @classmethod
    def poll(cls, context):
        return poll_scene(cls, context, idle=True)

    @user_errors
    def execute(self, context):
        if not self.filepath:
            raise ArmatureRLError("choose an alphabet file to import")
        records = load_alphabet(bpy.path.abspath(self.filepath))  # everything checked before any change
        names = store_records(context.scene.armrl, records, replace_all=self.replace_all)
        self.report({'INFO'}, f"Imported {len(names)} figure(s): {', '.join(names)}")
        return {'FINISHED'}


class ARMRL_OT_export_alphabet(ExportBase, bpy.types.Operator):
    """Write the scene's alphabet to a JSON file (the engine's format, readable by the command line)"""

    bl_idname = "armrl.export_alphabet"
    bl_label = "Export Alphabet"
    # Undo off: writes a file, the scene does not change.
    bl_options = {'REGISTER'}

    filename_ext = ".json"
    default_name = "alphabet.json"
    filter_glob: bpy.props.StringProperty(default="*.json", options={'HIDDEN'})

    @classmethod
    def poll(cls, context):
        return poll_alphabet(cls, context)

    @user_errors
    def execute(self, context):
        records = scene_records(context.scene.armrl)
        path = save_alphabet(bpy.path.abspath(self.filepath), records, force=self.force)
        self.report({'INFO'}, f"Wrote {len(records)} figure(s) to {path}")
        return {'FINISHED'}


class ARMRL_OT_apply_preset(bpy.types.Operator):
    """Set the learning settings from a learning preset (presets/learning/<name>.json)"""

    bl_idname = "armrl.apply_preset"
    bl_label = "Apply Learning Preset"
    bl_options = {'REGISTER', 'UNDO'}

    preset: bpy.props.StringProperty(
        name="Preset",
        description="Name of the learning preset, e.g. thesis or tuned",
        default="thesis",
    )

    @classmethod
    def poll(cls, context):
        return poll_scene(cls, context)

    @user_errors
    def execute(self, context):
        params = load_params(self.preset, preset_folders())
        context.scene.armrl.apply_params(params)
        self.report({'INFO'}, f"Learning preset {self.preset!r} applied")
        return {'FINISHED'}


CLASSES = (
    ARMRL_OT_remove_figure,
    ARMRL_OT_import_alphabet,
    ARMRL_OT_export_alphabet,
    ARMRL_OT_apply_preset,
)
