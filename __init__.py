"""Armature RL: a human arm learns by Q-learning to draw figures on a blackboard.

The extension's entry point.  Importing this module does nothing else: the
submodules (and bpy) are imported by `register()`, so tools that import the
checkout as a package (pytest does, during collection) pay nothing and
touch no Blender state.
"""


def _stages():
    """(register, unregister) pairs in registration order."""
    from . import batch, operators, properties, ui

    return [(properties.register, properties.unregister),
            (operators.register, operators.unregister),
            (ui.register, ui.unregister),
            (batch.register_cli, batch.unregister_cli)]


def register():
    done = []
    try:
        for do, undo in _stages():
            do()
            done.append(undo)
    except BaseException:
        # Leave nothing half registered (a class left behind also makes Blender
        # hang at exit), then let Blender report the error.
        for undo in reversed(done):
            try:
                undo()
            except Exception:
                pass
        _unregister_leftovers()
        raise


def unregister():
    for _do, undo in reversed(_stages()):
        undo()


def _unregister_leftovers():
    """Unregister any class of ours a failed stage registered before failing."""
    import bpy

    from . import operators, properties, ui

    for cls in reversed(properties.CLASSES + operators.CLASSES + ui.CLASSES):
        if getattr(cls, "is_registered", False):
            bpy.utils.unregister_class(cls)
    if hasattr(bpy.types.Scene, "armrl"):
        del bpy.types.Scene.armrl
