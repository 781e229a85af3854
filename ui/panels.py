"""View3D > Sidebar > Armature RL: Rig, Task & Learning, Alphabet, Bake, Export."""

from __future__ import annotations

import bpy

from ..operators.train import session_of


class ARMRL_PanelMixin:
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = 'Armature RL'


def _has_progress_widget(layout) -> bool:
    # UILayout.progress exists since Blender 4.0 (RNA functions are not
    # attributes of the type, so ask the RNA description).
    return bpy.types.UILayout.bl_rna.functions.get("progress") is not None


def draw_progress(layout, props, running: bool) -> None:
    if running:
        if _has_progress_widget(layout):
            layout.progress(factor=props.progress, type='BAR', text=f"{props.progress * 100:.0f}%")
        else:
            row = layout.row()
            row.enabled = False
            row.prop(props, "progress", slider=True)
    if props.status:
        box = layout.box()
        box.scale_y = 0.8
        box.label(text=props.status, icon='TIME' if running else 'INFO')


class ARMRL_PT_main(ARMRL_PanelMixin, bpy.types.Panel):
    bl_idname = "ARMRL_PT_main"
    bl_label = "Armature RL"

    @classmethod
    def poll(cls, context):
        return context.scene is not None and hasattr(context.scene, "armrl")

    def draw(self, context):
        props = context.scene.armrl
        running = session_of(context.scene) is not None
        layout = self.layout
        row = layout.row(align=True)
        row.scale_y = 1.3
        if running:
            row.operator("armrl.cancel_train", text="Cancel", icon='CANCEL')
        else:
            row.operator("armrl.train", text="Train", icon='PLAY')
        draw_progress(layout, props, running)


class _SubPanel(ARMRL_PanelMixin):
    bl_parent_id = "ARMRL_PT_main"

    @classmethod
    def poll(cls, context):
        return context.scene is not None and hasattr(context.scene, "armrl")


class ARMRL_PT_rig(_SubPanel, bpy.types.Panel):
    bl_idname = "ARMRL_PT_rig"
    bl_label = "Rig"

    def draw(self, context):
        props = context.scene.armrl
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        layout.prop(props, "rig_preset", text="Preset")
        layout.operator("armrl.create_rig", icon='ARMATURE_DATA')
        layout.prop(props, "armature")
        obj = props.armature
        if obj is not None and context.scene.objects.get(obj.name) != obj:
            layout.label(text=f"{obj.name} is not in this scene", icon='ERROR')


class ARMRL_PT_task(_SubPanel, bpy.types.Panel):
    bl_idname = "ARMRL_PT_task"
    bl_label = "Task & Learning"

    def draw_header_preset(self, context):
        self.layout.menu("ARMRL_MT_learning_presets", text="", icon='PRESET')

    def draw(self, context):
        props = context.scene.armrl
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        layout.enabled = session_of(context.scene) is None
        layout.prop(props, "task")
        if props.task == 'FIGURE':
            layout.prop(props, "figure")
        elif props.task == 'EMPTY':
            layout.prop(props, "target")
        layout.menu("ARMRL_MT_learning_presets", text="Learning Preset", icon='PRESET')
        layout.prop(props, "solver")
        col = layout.column(align=True)
        col.active = props.solver == 'qlearning'
        col.prop(props, "alpha")
        col.prop(props, "gamma")
        col.prop(props, "episodes")
        col.prop(props, "goal_reward")
        col.prop(props, "restarts")
        col.prop(props, "backtracks")
        col.prop(props, "q_init")
        row = col.row(align=True)
        row.prop(props, "use_slack", text="")
        sub = row.row(align=True)
        sub.active = props.use_slack
        sub.prop(props, "slack")
        col = layout.column(align=True)
        col.prop(props, "tolerance")
        col.prop(props, "step_cap")
        col.prop(props, "seed")


class ARMRL_PT_alphabet(_SubPanel, bpy.types.Panel):
    bl_idname = "ARMRL_PT_alphabet"
    bl_label = "Alphabet"

    def draw(self, context):
        props = context.scene.armrl
        layout = self.layout
        header = layout.row()
        header.label(text="Figure")
        header.label(text="Actions")
        header.label(text="Error")
        header.label(text="Steps/Opt")
        row = layout.row()
        row.template_list("ARMRL_UL_alphabet", "", props, "alphabet", props, "alphabet_index", rows=4)
        col = row.column(align=True)
        col.operator("armrl.remove_figure", text="", icon='REMOVE')
        col.separator()
        col.operator("armrl.import_alphabet", text="", icon='IMPORT')
        col.operator("armrl.export_alphabet", text="", icon='EXPORT')
        item = props.active_item()
        if item is not None:
            box = layout.box()
            box.label(text=f"{item.name} on {item.rig_id or '?'}: {item.steps} actions", icon='ACTION')
            box.label(text=item.actions[:60] + ("\u2026" if len(item.actions) > 60 else ""))
            row = box.row(align=True)
            row.operator("armrl.preview", text="Start", icon='REW').at = 'START'
            row.operator("armrl.preview", text="End", icon='FF').at = 'END'


class ARMRL_PT_bake(_SubPanel, bpy.types.Panel):
    bl_idname = "ARMRL_PT_bake"
    bl_label = "Bake"

    def draw(self, context):
        props = context.scene.armrl
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        layout.prop(props, "frames_per_action")
        layout.prop(props, "interpolation")
        layout.prop(props, "start_frame")
        layout.prop(props, "bake_all")
        sub = layout.row()
        sub.active = props.bake_all
        sub.prop(props, "gap_frames")
        layout.prop(props, "build_traces")
        op = layout.operator("armrl.bake", icon='KEYTYPE_KEYFRAME_VEC',
                             text="Bake Alphabet" if props.bake_all else "Bake Figure")
        op.all_figures = props.bake_all


class ARMRL_PT_export(_SubPanel, bpy.types.Panel):
    bl_idname = "ARMRL_PT_export"
    bl_label = "Export"
    bl_options = {'DEFAULT_CLOSED'}

    def draw(self, context):
        col = self.layout.column(align=True)
        col.operator("armrl.export_fbx", icon='EXPORT')
        col.operator("armrl.export_glb", icon='EXPORT')
        col.operator("armrl.save_blend_copy", icon='FILE_BLEND')
        col.operator("armrl.export_alphabet", icon='FILE_TEXT')


CLASSES = (
    ARMRL_PT_main,
    ARMRL_PT_rig,
    ARMRL_PT_task,
    ARMRL_PT_alphabet,
    ARMRL_PT_bake,
    ARMRL_PT_export,
)
