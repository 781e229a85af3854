"""The learning presets menu (shipped presets and those in the user preset folder)."""

from __future__ import annotations

import bpy

from ..armature_rl.common.errors import ArmatureRLError
from ..armature_rl.core.params import params_names
from ..scene.presets import preset_folders


class ARMRL_MT_learning_presets(bpy.types.Menu):
    """Learning presets: shipped ones and those in the user preset folder"""

    bl_idname = "ARMRL_MT_learning_presets"
    bl_label = "Learning Presets"

    def draw(self, context):
        layout = self.layout
        try:
            names = params_names(preset_folders())
        except ArmatureRLError as error:
            layout.label(text=str(error), icon='ERROR')
            return
        for name in names:
            layout.operator("armrl.apply_preset", text=name.title()).preset = name


CLASSES = (
    ARMRL_MT_learning_presets,
)
