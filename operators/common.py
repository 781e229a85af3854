"""What every operator shares: user mistakes as reports, the polls, and the file exports' base.

Blender checks the argument count of operator methods, hence one wrapper
per signature (`user_errors` for ``execute``, `user_errors_invoke` for ``invoke``).
"""

from __future__ import annotations

import functools
from typing import Callable

import bpy
from bpy_extras.io_utils import ExportHelper

from ..armature_rl.common.errors import ArmatureRLError
from ..scene.training import session_of


def user_errors(method: Callable) -> Callable:
    """Wrap `execute(self, context)`: an ArmatureRLError is reported, the operator cancelled."""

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


def poll_scene(cls, context, idle: bool = False) -> bool:
    """A scene holding Armature RL's state and, with ``idle``, no training running in it."""
    scene = context.scene
    if scene is None or not hasattr(scene, "armrl"):
        cls.poll_message_set("No scene")
        return False
    if idle and session_of(scene) is not None:
        cls.poll_message_set("A training is running: wait or cancel it")
        return False
    return True


def poll_object_mode(cls, context) -> bool:
    """`poll_scene`, in Object Mode (building or reading an armature's bones needs it)."""
    if not poll_scene(cls, context):
        return False
    if context.mode != 'OBJECT':
        cls.poll_message_set("Switch to Object Mode first")
        return False
    return True


def poll_rig_chosen(cls, context, idle: bool = False) -> bool:
    """A rig is chosen (deep checks happen in execute, with a report)."""
    if not poll_scene(cls, context, idle):
        return False
    if context.scene.armrl.armature is None:
        cls.poll_message_set("This scene has no Armature RL rig: press Create Rig first")
        return False
    return True


def poll_alphabet(cls, context, idle: bool = False) -> bool:
    """A scene whose alphabet has figures (and, with ``idle``, no training running)."""
    if not poll_scene(cls, context, idle):
        return False
    if len(context.scene.armrl.alphabet) == 0:
        cls.poll_message_set("The alphabet is empty: train a figure or import an alphabet first")
        return False
    return True


def redraw_ui(context) -> None:
    """Redraw every 3D view (where the panel lives)."""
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


_FORCE_DESCRIPTION = "Replace the file if it exists (otherwise an existing file is kept and nothing is written)"


class ExportBase(ExportHelper):
    """An operator that writes a file from a file browser: an existing file is kept unless Overwrite
    is ticked; the browser first offers ``default_name``, or the .blend file's name."""

    default_name = ""
    force: bpy.props.BoolProperty(name="Overwrite", description=_FORCE_DESCRIPTION, default=False)

    def invoke(self, context, event):
        if not self.filepath:
            stem = bpy.path.display_name_to_filepath(bpy.path.basename(bpy.data.filepath)[:-6] or "armature_rl")
            self.filepath = self.default_name or stem + self.filename_ext
        return ExportHelper.invoke(self, context, event)
