"""The add-on's operators (``armrl.*``): each gathers its arguments and calls the scene library."""

import bpy

from ..scene.training import cancel_all
from . import alphabet, bake, export, rig, train

CLASSES = rig.CLASSES + train.CLASSES + bake.CLASSES + alphabet.CLASSES + export.CLASSES

_register_classes, _unregister_classes = bpy.utils.register_classes_factory(CLASSES)


def register() -> None:
    _register_classes()


def unregister() -> None:
    # A training still running would call into unregistered classes: stop it first.
    cancel_all()
    _unregister_classes()
