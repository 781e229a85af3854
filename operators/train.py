"""Train: run the panel's learning task, modally in time slices from the interface,
to the end from scripts and in background (where modal operators never run)."""

from __future__ import annotations

import bpy

from ..scene.store import summary_text
from ..scene.training import (TIMER_SECONDS, end_session, finish_session, modal_cancelled, modal_outcome,
                              request_cancel, session_of, start_session)
from .common import poll_rig_chosen, redraw_ui, user_errors, user_errors_invoke


class ARMRL_OT_train(bpy.types.Operator):
    """Learn the task with the settings above; the records go into the scene's alphabet"""

    bl_idname = "armrl.train"
    bl_label = "Train"
    # Undo on: a finished training changes the alphabet (one undo step).
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return poll_rig_chosen(cls, context, idle=True)

    @user_errors
    def execute(self, context):
        session = start_session(context)
        _report_placement(self, session)
        try:
            session.job.run()
        except BaseException:
            end_session(session, "Training failed", 0.0)
            raise
        names = finish_session(session)
        self.report({'INFO'}, summary_text(context.scene.armrl, names))
        return {'FINISHED'}

    @user_errors_invoke
    def invoke(self, context, event):
        if context.window is None:
            return self.execute(context)
        session = start_session(context)
        _report_placement(self, session)
        window_manager = context.window_manager
        session.window_manager = window_manager
        session.timer = window_manager.event_timer_add(TIMER_SECONDS, window=context.window)
        self._session = session
        window_manager.modal_handler_add(self)
        redraw_ui(context)
        return {'RUNNING_MODAL'}

    def modal(self, context, event):
        result, reports = modal_outcome(self._session, event.type)
        if 'PASS_THROUGH' not in result:
            redraw_ui(context)
        for level, text in reports:
            self.report({level}, text)
        return result

    def cancel(self, context):
        modal_cancelled(getattr(self, "_session", None))


def _report_placement(operator, session) -> None:
    """What a sketch's placement did unasked (fitted to the reach), told as the training starts."""
    note = getattr(getattr(session.job, "layout", None), "note", "")
    if note:
        operator.report({'WARNING'}, note)


class ARMRL_OT_cancel_train(bpy.types.Operator):
    """Stop the running training; the alphabet stays as it was"""

    bl_idname = "armrl.cancel_train"
    bl_label = "Cancel Training"
    # Undo off: it only sets a flag the running training checks; no data changes.
    bl_options = {'REGISTER'}

    @classmethod
    def poll(cls, context):
        if session_of(context.scene) is None:
            cls.poll_message_set("No training is running")
            return False
        return True

    def execute(self, context):
        request_cancel(context.scene)
        return {'FINISHED'}


CLASSES = (
    ARMRL_OT_train,
    ARMRL_OT_cancel_train,
)
