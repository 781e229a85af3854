"""The sidebar panels (View3D > Sidebar > Armature RL), the alphabet list and the presets menu."""

import bpy

from . import lists, menus, panels

CLASSES = lists.CLASSES + menus.CLASSES + panels.CLASSES

register, unregister = bpy.utils.register_classes_factory(CLASSES)
