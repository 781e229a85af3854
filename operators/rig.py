"""Create the rig and its board; preview a learned figure."""

from __future__ import annotations

import bpy

from ..armature_rl.common.errors import ArmatureRLError
from ..armature_rl.drawing.figures import figure_names, load_figure
from ..armature_rl.files.records import FigureRecord, check_record_fits
from ..armature_rl.core.rig_file import load_rig
from ..scene.board import build_board
from ..scene.presets import addon_preferences, preset_folders
from ..scene.rig import build_rig, require_rig, set_pose
from ..scene.store import active_item, item_record
from ..armature_rl.motion.timeline import replay_record
from ..scene.user_chain import STEP, text_centre, use_chain
from .common import poll_object_mode, poll_rig_chosen, user_errors


class ARMRL_OT_create_rig(bpy.types.Operator):
    """Build the arm of the chosen rig preset, and its blackboard with the figure guides"""

    bl_idname = "armrl.create_rig"
    bl_label = "Create Rig"
    bl_options = {'REGISTER', 'UNDO'}

    with_board: bpy.props.BoolProperty(
        name="Board",
        description="Also build the blackboard (rigs with a board only) with faint guides of the figures",
        default=True,
    )

    @classmethod
    def poll(cls, context):
        return poll_object_mode(cls, context)

    @user_errors
    def execute(self, context):
        scene = context.scene
        props = scene.armrl
        if props.rig_preset == 'NONE':
            raise ArmatureRLError("no rig preset found (presets/rigs is empty)")
        first_rig = props.armature is None
        extra = preset_folders()
        rig = load_rig(props.rig_preset, extra=extra)
        obj = build_rig(scene, rig)
        if self.with_board and rig.board_z is not None:
            guides = [(name, load_figure(name, extra).outline()) for name in figure_names(extra)]
            build_board(scene, rig, obj, guides=guides)
        props.armature = obj
        if first_rig:
            prefs = addon_preferences(context)
            if prefs is not None:
                props.frames_per_action = prefs.frames_per_action
        if rig.board_z is None and props.task in {'FIGURE', 'ALPHABET'}:
            props.task = 'CURSOR'
            self.report({'INFO'}, f"{rig.id} has no board: it learns reach tasks (task set to Reach 3D Cursor)")
        else:
            self.report({'INFO'}, f"Created {obj.name} ({rig.id})")
        return {'FINISHED'}


class ARMRL_OT_use_chain(bpy.types.Operator):
    """Learn and bake on your own armature: its bone chain from First Bone to Last Bone becomes the rig"""

    bl_idname = "armrl.use_chain"
    bl_label = "Use Bone Chain"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        if not poll_object_mode(cls, context):
            return False
        props = context.scene.armrl
        if props.chain_armature is None:
            cls.poll_message_set("Choose your armature first")
            return False
        if not (props.chain_first and props.chain_last):
            cls.poll_message_set("Choose the chain's first and last bone")
            return False
        return True

    @user_errors
    def execute(self, context):
        props = context.scene.armrl
        step = props.learning_params().grid_step or STEP
        rig, fighting = use_chain(props.chain_armature, props.chain_first, props.chain_last,
                                  props.chain_end_effector, props.chain_board, step)
        props.armature = props.chain_armature
        # A text is written where figures are drawn: centred on the chain's board.
        props.centre_u, props.centre_v = text_centre(props.chain_armature["armrl_chain_centre"])
        if props.task in {'CURSOR', 'EMPTY'}:
            props.task = 'FIGURE'
        joints = ", ".join(f"{j.name} {j.minimum:g}..{j.maximum:g}" for j in rig.joints)
        self.report({'INFO'}, f"{rig.id}: {len(rig.joints)} degrees of freedom ({joints})")
        if fighting:
            self.report({'WARNING'}, f"these constraints would override the keys: {'; '.join(map(str, fighting))} "
                                     f"({'muted for the bake' if props.mute_constraints else 'Bake refuses'})")
        return {'FINISHED'}


class ARMRL_OT_preview(bpy.types.Operator):
    """Show where the active figure ends (or starts): its baked frame if baked, else set the pose"""

    bl_idname = "armrl.preview"
    bl_label = "Preview Figure"
    # Undo on: it may change the rig's pose.
    bl_options = {'REGISTER', 'UNDO'}

    at: bpy.props.EnumProperty(
        name="At",
        description="Which end of the figure to show",
        items=(('END', "End", "The pose after the last action"),
               ('START', "Start", "The start pose, at the first vertex")),
        default='END',
    )

    @classmethod
    def poll(cls, context):
        if not poll_rig_chosen(cls, context):
            return False
        if active_item(context.scene.armrl) is None:
            cls.poll_message_set("The alphabet is empty: train a figure first")
            return False
        return True

    @user_errors
    def execute(self, context):
        scene = context.scene
        obj, rig = require_rig(scene)
        item = active_item(scene.armrl)
        record = item_record(item)
        check_record_fits(record, rig)
        animated = obj.animation_data is not None and (
            obj.animation_data.action is not None or len(obj.animation_data.nla_tracks) > 0)
        if item.frame_end > 0 and animated:
            scene.frame_set(item.frame_end if self.at == 'END' else item.frame_start)
        else:
            poses = replay_record(rig, FigureRecord(record))
            set_pose(obj, rig, poses[-1] if self.at == 'END' else poses[0])
            context.view_layer.update()
        return {'FINISHED'}


CLASSES = (
    ARMRL_OT_create_rig,
    ARMRL_OT_use_chain,
    ARMRL_OT_preview,
)
