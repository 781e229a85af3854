"""Armature RL: a human arm learns by Q-learning to draw figures on a blackboard.

The extension's entry point.  Importing this module does nothing else: the
submodules (and bpy) are imported by `register()`, so tools that import the
checkout as a package (pytest does, during collection) pay nothing and
touch no Blender state.
"""


def _cli_module():
    """`operators/batch.py` (command-line commands), or None while it does not exist."""
    try:
        from .operators import batch
    except ModuleNotFoundError as error:
        if error.name != f"{__package__}.operators.batch":
            raise
        return None
    return batch


def _stages():
    """(register, unregister) pairs in registration order."""
    from . import operators, ui
    from .operators import properties

    return [(properties.register, properties.unregister),
            (operators.register, operators.unregister),
            (ui.register, ui.unregister)]


def register():
    done = []
    try:
        for do, undo in _stages():
            do()
            done.append(undo)
        # --- CLI hook: command-line commands live in operators/batch.py
        # (register_cli / unregister_cli); skipped while that module does not exist. ---
        batch = _cli_module()
        if batch is not None:
            batch.register_cli()
        # --- end of CLI hook ---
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
    # --- CLI hook (see register) ---
    batch = _cli_module()
    if batch is not None:
        batch.unregister_cli()
    # --- end of CLI hook ---
    for _do, undo in reversed(_stages()):
        undo()


def _unregister_leftovers():
    """Unregister any class of ours a failed stage registered before failing."""
    import bpy

    from . import operators, ui
    from .operators import properties

    for cls in reversed(properties.CLASSES + operators.CLASSES + ui.CLASSES):
        if getattr(cls, "is_registered", False):
            bpy.utils.unregister_class(cls)
    if hasattr(bpy.types.Scene, "armrl"):
        del bpy.types.Scene.armrl
