"""View3D > Sidebar > Armature RL: Rig, Task & Learning, Alphabet, Bake, Export.

The learning and bake fields are drawn from their specs, in spec order, so
a new parameter appears here without an edit.
"""

from __future__ import annotations

import bpy

from ..armature_rl.core.params import PARAM_SPECS, SEED_SPEC
from ..armature_rl.writing.sketch import SKETCH_SPECS
from ..armature_rl.writing.text_job import TEXT_SPECS
from ..scene.store import active_item
from ..armature_rl.motion.timeline import BAKE_SPECS, LEARNED_ONLY
from ..scene.training import session_of

# Shown under the Q-learning settings, greyed out for the planner: they do not apply to it.
PLANNER_FIELDS = ("tolerance", "step_cap", "solver")


class ARMRL_PanelMixin:
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = 'Armature RL'

    @classmethod
    def poll(cls, context):
        return context.scene is not None and hasattr(context.scene, "armrl")


def draw_spec(layout, props, spec) -> None:
    if spec.kind == "optional_float":
        row = layout.row(align=True)
        row.prop(props, "use_" + spec.name, text="")
        sub = row.row(align=True)
        sub.active = getattr(props, "use_" + spec.name)
        sub.prop(props, spec.name)
    else:
        layout.prop(props, spec.name)


class ARMRL_PT_main(ARMRL_PanelMixin, bpy.types.Panel):
    bl_idname = "ARMRL_PT_main"
    bl_label = "Armature RL"

    def draw(self, context):
        props = context.scene.armrl
        running = session_of(context.scene) is not None
        layout = self.layout
        row = layout.row(align=True)
        row.scale_y = 1.3
        if running:
            row.operator("armrl.cancel_train", text="Cancel", icon='CANCEL')
            layout.progress(factor=props.progress, type='BAR', text=f"{props.progress * 100:.0f}%")
        else:
            writing = props.task == 'TEXT'
            row.operator("armrl.train", text="Write" if writing else "Train", icon='FONT_DATA' if writing else 'PLAY')
        if props.status:
            box = layout.box()
            box.scale_y = 0.8
            box.label(text=props.status, icon='TIME' if running else 'INFO')


class _SubPanel(ARMRL_PanelMixin):
    bl_parent_id = "ARMRL_PT_main"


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
        box = layout.box()
        box.label(text="Your Own Armature", icon='OUTLINER_OB_ARMATURE')
        box.prop(props, "chain_armature")
        own = props.chain_armature
        if own is not None and own.type == 'ARMATURE':
            box.prop_search(props, "chain_first", own.data, "bones")
            box.prop_search(props, "chain_last", own.data, "bones")
            box.prop(props, "chain_end_effector")
            box.prop(props, "chain_board")
            box.prop(props, "mute_constraints")
        box.operator("armrl.use_chain", icon='BONE_DATA')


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
        elif props.task == 'TEXT':
            layout.prop(props, "text")
            text = layout.column(align=True)
            for spec in TEXT_SPECS:
                draw_spec(text, props, spec)
        elif props.task == 'SKETCH':
            layout.prop(props, "sketch_object")
            sketch = layout.column(align=True)
            for spec in SKETCH_SPECS:
                draw_spec(sketch, props, spec)
        layout.menu("ARMRL_MT_learning_presets", text="Learning Preset", icon='PRESET')
        layout.prop(props, "solver")
        learning = layout.column(align=True)
        learning.active = props.solver == 'qlearning'
        general = layout.column(align=True)
        for spec in PARAM_SPECS:
            if spec.name == "solver":
                continue
            draw_spec(general if spec.name in PLANNER_FIELDS else learning, props, spec)
        draw_spec(general, props, SEED_SPEC)


class ARMRL_PT_alphabet(_SubPanel, bpy.types.Panel):
    bl_idname = "ARMRL_PT_alphabet"
    bl_label = "Alphabet"

    def draw(self, context):
        props = context.scene.armrl
        layout = self.layout
        header = layout.row()
        header.label(text="Figure")
        header.label(text="Chalk")
        header.label(text="Vertex")
        header.label(text="Steps/Opt")
        row = layout.row()
        row.template_list("ARMRL_UL_alphabet", "", props, "alphabet", props, "alphabet_index", rows=4)
        col = row.column(align=True)
        col.operator("armrl.remove_figure", text="", icon='REMOVE')
        col.separator()
        col.operator("armrl.import_alphabet", text="", icon='IMPORT')
        col.operator("armrl.export_alphabet", text="", icon='EXPORT')
        item = active_item(props)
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
        # Fields a setting above turns off are greyed out, not hidden, so the panel keeps its shape.
        inactive = {"speed" if props.timing == 'FRAMES' else "frames_per_action"}
        if not props.bake_all:
            inactive.add("gap_frames")
        if props.interpolation == 'CONSTANT':  # the grid's own staircase: thinned in degrees
            inactive.add("key_tolerance")
        elif props.key_tolerance > 0 or props.interpolation == 'BEZIER':
            inactive.add("thinning")
        if props.look == 'OFF':
            inactive.add("look_bone")
        if props.motion == 'SMOOTH':  # the smooth motion times and keys itself, at the hand speed
            inactive |= set(LEARNED_ONLY)
        for spec in BAKE_SPECS:
            if spec.name == "gap_frames":
                layout.prop(props, "bake_all")
            row = layout.row()
            row.active = spec.name not in inactive
            draw_spec(row, props, spec)
        layout.prop(props, "build_traces")
        row = layout.row()
        row.active = props.build_traces and props.bake_all
        row.prop(props, "wipe")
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
        col.operator("armrl.export_bvh", icon='EXPORT')
        col.operator("armrl.export_svg", icon='GREASEPENCIL')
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
