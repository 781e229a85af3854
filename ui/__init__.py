"""The sidebar panels (View3D > Sidebar > Armature RL) and the alphabet list."""

import bpy

from . import lists, panels

CLASSES = lists.CLASSES + panels.CLASSES

register, unregister = bpy.utils.register_classes_factory(CLASSES)
