"""Bake: turn learned action strings into keyframes (and chalk traces).

One figure (the active item) becomes the rig's active action; the whole
alphabet becomes one action per figure, played one after the other with a
gap on the "Armature RL" NLA track.  The baking itself is
`operators/scene.py`'s `bake_figures`, the same function the command line's
``bake`` and ``draw`` use.
"""

from __future__ import annotations

import bpy

from ..armature_rl.errors import ArmatureRLError
from ..armature_rl.knowledge import check_record_fits
from . import scene as scene_ops
from .alphabet_ops import item_record, poll_alphabet, scene_records
from .rig_ops import require_armature, user_errors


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
        if not poll_alphabet(cls, context, idle=True):
            return False
        return True

    @user_errors
    def execute(self, context):
        scene = context.scene
        props = scene.armrl
        obj, rig = require_armature(context)
        if self.all_figures:
            items = list(props.alphabet)
            records = scene_records(props)  # each item's own record, checked; names unique
        else:
            item = props.active_item()
            if item is None:
                raise ArmatureRLError("no figure is selected in the alphabet list")
            items = [item]
            records = [item_record(item)]
        for record in records:
            check_record_fits(record, rig)
        baked = scene_ops.bake_figures(
            scene, obj, rig, records, start_frame=int(props.start_frame),
            frames_per_action=int(props.frames_per_action), gap_frames=int(props.gap_frames),
            interpolation=props.interpolation, traces=props.build_traces and rig.board_z is not None,
            active_action=not self.all_figures)
        for item, (first, last) in zip(items, baked.frames):
            item.frame_start, item.frame_end = first, last
        first_frame, last_frame = baked.frames[0][0], baked.frames[-1][1]
        scene.frame_set(first_frame)  # the bake set the scene's frame range
        self.report({'INFO'}, f"Baked {len(records)} figure(s) into {len(baked.actions)} action(s), "
                              f"frames {first_frame}-{last_frame}")
        return {'FINISHED'}


CLASSES = (
    ARMRL_OT_bake,
)
