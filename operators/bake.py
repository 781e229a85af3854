"""Bake: the active figure as the rig's action, or the whole alphabet on the NLA track."""

from __future__ import annotations

import bpy

from ..armature_rl.common.errors import ArmatureRLError
from ..armature_rl.files.records import FigureRecord, check_record_fits
from ..scene.bake import bake
from ..scene.rig import require_rig
from ..scene.store import active_item, item_record, scene_records
from ..armature_rl.motion.timeline import BAKE_SPECS, BakeOptions, lay_out
from ..scene.convention import scene_fps
from ..scene.user_chain import prepare_chain_bake
from .common import poll_alphabet, user_errors


class ARMRL_OT_bake(bpy.types.Operator):
    """Key the rig's bones along the learned action string(s), one pose every few frames"""

    bl_idname = "armrl.bake"
    bl_label = "Bake"
    bl_options = {'REGISTER', 'UNDO'}

    all_figures: bpy.props.BoolProperty(name="All Figures", default=False, description=(
        "Bake every figure of the alphabet one after the other, not only the active one"))

    @classmethod
    def poll(cls, context):
        return poll_alphabet(cls, context, idle=True)

    @user_errors
    def execute(self, context):
        scene = context.scene
        props = scene.armrl
        obj, rig = require_rig(scene)
        if self.all_figures:
            items = list(props.alphabet)
            records = scene_records(props)
        else:
            item = active_item(props)
            if item is None:
                raise ArmatureRLError("no figure is selected in the alphabet list")
            items, records = [item], [item_record(item)]
        for record in records:
            check_record_fits(record, rig)
        prepared = prepare_chain_bake(obj, [rig], props.mute_constraints) if rig.chain is not None else None
        options = BakeOptions(**{spec.name: getattr(props, spec.name) for spec in BAKE_SPECS},
                              traces=props.build_traces and rig.board_z is not None, wipe=props.wipe,
                              active_action=not self.all_figures)
        laid = lay_out(rig, [FigureRecord(record) for record in records], options, fps=scene_fps(scene))
        baked = bake(scene, obj, laid, options)
        # On the items baked, not by name: a user's renaming may give two items one name (a bake of
        # the active one then marked the other's frames, and Preview showed the wrong ones).
        for item, (first, last) in zip(items, baked.frames):
            item.frame_start, item.frame_end = int(first), int(last)
        first_frame, last_frame = baked.frames[0][0], baked.frames[-1][1]
        scene.frame_set(first_frame)
        self.report({'INFO'}, f"Baked {len(records)} figure(s) into {len(baked.actions)} action(s), "
                              f"frames {first_frame}-{last_frame}"
                              + "".join(f"; {line}" for line in (prepared.lines() if prepared else [])))
        return {'FINISHED'}


CLASSES = (
    ARMRL_OT_bake,
)
