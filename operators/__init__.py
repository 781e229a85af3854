"""The add-on's operators (``armrl.*``); the state they use is in `properties`.

`properties` registers on its own (before the operators, see the root
``__init__.py``); `scene` holds the plain bpy functions that build the rig,
bake and export, which the operators call.
"""

import bpy

from . import alphabet_ops, bake_ops, export_ops, rig_ops, train

CLASSES = (
    rig_ops.CLASSES
    + train.CLASSES
    + bake_ops.CLASSES
    + alphabet_ops.CLASSES
    + export_ops.CLASSES
)

_register_classes, _unregister_classes = bpy.utils.register_classes_factory(CLASSES)


def register() -> None:
    _register_classes()


def unregister() -> None:
    # A training still running would call into unregistered classes: stop it first.
    train.cancel_all()
    _unregister_classes()
