"""Bake: turn learned action strings into keyframes (and chalk traces).

One figure (the active item) becomes one action on the rig; the whole
alphabet becomes one action per figure, played one after the other with a
gap.  The keyframing is `operators/scene.py`'s (`bake_action`,
`bake_alphabet`, `build_traces`).
"""

from __future__ import annotations

import bpy

from ..armature_rl.errors import ArmatureRLError
from ..armature_rl.knowledge import check_record_fits
from . import scene as scene_ops
from .alphabet_ops import poll_alphabet, scene_records
from .rig_ops import require_armature, user_errors
from .train import session_of


def figure_frames(records: list, start_frame: int, frames_per_action: int, gap_frames: int) -> list:
    """(first, last) frame of each figure baked one after the other (scene.py's layout)."""
    starts = scene_ops.alphabet_starts(records, start_frame, frames_per_action, gap_frames)
    return [scene_ops.figure_frames(r, s, frames_per_action) for r, s in zip(records, starts)]


class ARMRL_OT_bake(bpy.types.Operator):
    """Key the rig's bones along the learned action string(s), one pose every few frames"""

    bl_idname = "armrl.bake"
    bl_label = "Bake"
    bl_options = {'REGISTER', 'UNDO'}

    all_figures: bpy.props.BoolProperty(
        name="All Figures",
        description="Bake every figure of the alphabet one after the other, not only the active one",
        default=False,
    )

    @classmethod
    def poll(cls, context):
        if not poll_alphabet(cls, context):
            return False
        if session_of(context.scene) is not None:
            cls.poll_message_set("A training is running: wait or cancel it")
            return False
        return True

    @user_errors
    def execute(self, context):
        scene = context.scene
        props = scene.armrl
        obj, rig = require_armature(context)
        if self.all_figures:
            items = list(props.alphabet)
        else:
            item = props.active_item()
            if item is None:
                raise ArmatureRLError("no figure is selected in the alphabet list")
            items = [item]
        records_by_name = {r["figure"]["name"]: r for r in scene_records(props)}
        records = [records_by_name[item.name] for item in items]
        for item, record in zip(items, records):
            check_record_fits(record, rig)
        start = int(props.start_frame)
        fpa = int(props.frames_per_action)
        gap = int(props.gap_frames)
        interpolation = props.interpolation
        if self.all_figures:
            actions = scene_ops.bake_alphabet(obj, rig, records, start_frame=start, frames_per_action=fpa,
                                              gap_frames=gap, interpolation=interpolation)
        else:
            actions = [scene_ops.bake_action(obj, rig, records[0], start_frame=start,
                                             frames_per_action=fpa, interpolation=interpolation)]
        frames = figure_frames(records, start, fpa, gap)
        for item, (first, last) in zip(items, frames):
            item.frame_start, item.frame_end = first, last
        if props.build_traces and rig.board_z is not None:
            scene_ops.build_traces(scene, obj, rig, records, start_frame=start, frames_per_action=fpa,
                                   gap_frames=gap)
        scene.frame_set(frames[0][0])  # bake_* set the scene's frame range
        self.report({'INFO'}, f"Baked {len(records)} figure(s) into {len(actions)} action(s), "
                              f"frames {frames[0][0]}-{frames[-1][1]}")
        return {'FINISHED'}


CLASSES = (
    ARMRL_OT_bake,
)
