"""Create the rig and the board; preview a learned figure; shared checks.

The helpers here (`require_armature`, `user_errors`, ...) are used by the
other operator modules: every user mistake becomes a report, never a
traceback.
"""

from __future__ import annotations

import functools
import math
from typing import Callable

import bpy

from ..armature_rl.errors import ArmatureRLError
from ..armature_rl.figures import figure_names, load_figure
from ..armature_rl.knowledge import check_record_fits
from ..armature_rl.rig import Rig, load_rig
from . import scene as scene_ops
from .properties import addon_preferences, preset_folders


# -- shared helpers ---------------------------------------------------------------
def user_errors(method: Callable) -> Callable:
    """Wrap `execute(self, context)`: an ArmatureRLError is reported, the operator cancelled.

    Blender checks the argument count of operator methods, hence one wrapper
    per signature (`user_errors_invoke` for `invoke`).
    """

    @functools.wraps(method)
    def execute(self, context):
        try:
            return method(self, context)
        except ArmatureRLError as error:
            self.report({'ERROR'}, str(error))
            return {'CANCELLED'}

    return execute


def user_errors_invoke(method: Callable) -> Callable:
    """Wrap `invoke(self, context, event)` like `user_errors`."""

    @functools.wraps(method)
    def invoke(self, context, event):
        try:
            return method(self, context, event)
        except ArmatureRLError as error:
            self.report({'ERROR'}, str(error))
            return {'CANCELLED'}

    return invoke


def object_in_scene(obj, scene) -> bool:
    """True when ``obj`` still exists and is linked into ``scene``."""
    if obj is None:
        return False
    try:
        return scene.objects.get(obj.name) == obj
    except ReferenceError:  # the object was removed from bpy.data
        return False


def require_armature(context) -> tuple[bpy.types.Object, Rig]:
    """The scene's Armature RL rig and its engine rig, or a user error saying why not."""
    scene = context.scene
    obj = scene.armrl.armature
    if obj is None:
        raise ArmatureRLError("this scene has no Armature RL rig: press Create Rig in the Rig panel")
    if not object_in_scene(obj, scene):
        raise ArmatureRLError(
            f"the rig {obj.name!r} is no longer in scene {scene.name!r} (was it deleted?): "
            f"press Create Rig, or pick a rig in the Rig panel"
        )
    if not scene_ops.is_rig_object(obj):
        raise ArmatureRLError(f"{obj.name!r} is not an Armature RL rig (it has no 'armrl_rig' property)")
    return obj, scene_ops.rig_of_object(obj)


def poll_scene(cls, context, idle: bool = False) -> bool:
    """What every poll starts with: a scene holding Armature RL's state and,
    with ``idle``, no training running in it."""
    scene = context.scene
    if scene is None or not hasattr(scene, "armrl"):
        cls.poll_message_set("No scene")
        return False
    if idle:
        from .train import session_of  # here, not at the top: train imports this module

        if session_of(scene) is not None:
            cls.poll_message_set("A training is running: wait or cancel it")
            return False
    return True


def poll_armature_set(cls, context) -> bool:
    """Cheap poll: a rig is chosen (deep checks happen in execute, with a report)."""
    if not poll_scene(cls, context):
        return False
    if context.scene.armrl.armature is None:
        cls.poll_message_set("This scene has no Armature RL rig: press Create Rig first")
        return False
    return True


def redraw_ui(context) -> None:
    """Redraw every 3D view sidebar (where the panel lives)."""
    window_manager = context.window_manager
    if window_manager is None:
        return
    for window in window_manager.windows:
        screen = window.screen
        if screen is None:
            continue
        for area in screen.areas:
            if area.type == 'VIEW_3D':
                area.tag_redraw()


def current_pose(obj, rig: Rig) -> list[float]:
    """The rig's current pose in degrees, snapped to the learning grid."""
    pose = []
    for joint in rig.joints:
        bone = obj.pose.bones.get(joint.bone)
        if bone is None:
            raise ArmatureRLError(f"the rig {obj.name!r} has no bone {joint.bone!r} (joint {joint.name})")
        angle = math.degrees(bone.rotation_euler[2])
        k = round((angle - joint.minimum) / joint.step)
        k = min(max(k, 0), joint.count - 1)
        pose.append(joint.minimum + k * joint.step)
    return pose


def thesis_point(obj, rig: Rig, world_point) -> tuple[float, float, float]:
    """A world-space point in the rig's thesis frame (inverse of local = unit * (x, -z, y))."""
    local = obj.matrix_world.inverted_safe() @ world_point
    x, y, z = scene_ops.to_thesis([tuple(local)], float(obj.get("armrl_unit", rig.unit)))[0]
    return (float(x), float(y), float(z))


# -- operators ----------------------------------------------------------------------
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
        if not poll_scene(cls, context):
            return False
        if context.mode != 'OBJECT':
            cls.poll_message_set("Switch to Object Mode first")
            return False
        return True

    @user_errors
    def execute(self, context):
        scene = context.scene
        props = scene.armrl
        if props.rig_preset == 'NONE':
            raise ArmatureRLError("no rig preset found (presets/rigs is empty)")
        first_rig = props.armature is None
        rig = load_rig(props.rig_preset, extra=preset_folders())
        obj = scene_ops.build_rig(scene, rig)
        if self.with_board and rig.board_z is not None:
            extra = preset_folders()
            guides = [(name, load_figure(name, extra).vertices(rig.board_z)) for name in _guide_names()]
            scene_ops.build_board(scene, rig, obj, guides=guides)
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


def _guide_names() -> list[str]:
    return figure_names(preset_folders())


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
        if not poll_armature_set(cls, context):
            return False
        if context.scene.armrl.active_item() is None:
            cls.poll_message_set("The alphabet is empty: train a figure first")
            return False
        return True

    @user_errors
    def execute(self, context):
        scene = context.scene
        obj, rig = require_armature(context)
        from .alphabet_ops import item_record  # alphabet_ops imports this module

        item = scene.armrl.active_item()
        record = item_record(item)
        check_record_fits(record, rig)
        animated = obj.animation_data is not None and (
            obj.animation_data.action is not None or len(obj.animation_data.nla_tracks) > 0)
        if item.frame_end > 0 and animated:
            scene.frame_set(item.frame_end if self.at == 'END' else item.frame_start)
        else:
            poses = scene_ops.replay_record(rig, record)  # never the record's own "poses"
            scene_ops.set_pose(obj, rig, poses[-1] if self.at == 'END' else poses[0])
            context.view_layer.update()
        return {'FINISHED'}


CLASSES = (
    ARMRL_OT_create_rig,
    ARMRL_OT_preview,
)
