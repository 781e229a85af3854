"""Install the checkout as a real Blender extension for the bpy tests.

Shared by the test modules and the conftest: `install_extension()` makes a
custom extension repository whose folder holds a link named `armature_rl`
to the checkout, enables `bl_ext.<repo>.armature_rl` the way Blender does,
and returns that module name; `uninstall()` disables it again (an operator
class still registered at interpreter exit makes bpy hang).

Importing this module sets BLENDER_USER_RESOURCES to a temporary folder when
bpy has not been imported yet, so no test ever touches a home directory.
"""

from __future__ import annotations

import atexit
import os
import shutil
import sys
import tempfile
from pathlib import Path

# ARMRL_TEST_SOURCE may name another folder to install (a stripped copy while debugging).
ROOT = Path(os.environ.get("ARMRL_TEST_SOURCE") or Path(__file__).resolve().parents[2]).resolve()
REPO = "armrl_dev"
PACKAGE = "armature_rl"
MODULE = f"bl_ext.{REPO}.{PACKAGE}"

_state: dict = {}

if "bpy" not in sys.modules and "BLENDER_USER_RESOURCES" not in os.environ:
    _resources = tempfile.mkdtemp(prefix="armrl_user_")
    os.environ["BLENDER_USER_RESOURCES"] = _resources
    _state["resources"] = _resources


def install_extension() -> str:
    """Enable the checkout as an extension (once per process); its module name."""
    if _state.get("enabled"):
        return MODULE
    import bpy  # first: it puts Blender's scripts/modules on sys.path
    import addon_utils

    parent = Path(tempfile.mkdtemp(prefix="armrl_repo_"))
    # The module is named after the folder, and the checkout's folder may not
    # be a valid identifier: link it under the package name.
    (parent / PACKAGE).symlink_to(ROOT, target_is_directory=True)
    repos = bpy.context.preferences.extensions.repos
    repo = repos.get(REPO) if hasattr(repos, "get") else None
    if repo is None:
        repo = repos.new(name=REPO, module=REPO, custom_directory=str(parent), source='USER')
    else:
        repo.custom_directory = str(parent)
    _state["parent"] = parent
    try:
        module = addon_utils.enable(MODULE, default_set=True, handle_error=_raise)
    except BaseException:
        # A register() that fails half way leaves classes registered, and
        # those make bpy hang at exit: take them out before re-raising.
        _unregister_leftovers()
        raise
    if module is None:
        _unregister_leftovers()
        raise RuntimeError(f"could not enable {MODULE}")
    _state["enabled"] = True
    atexit.register(uninstall)
    return MODULE


def _unregister_leftovers() -> None:
    import bpy

    def walk(base):
        for cls in base.__subclasses__():
            yield cls
            yield from walk(cls)

    bases = [getattr(bpy.types, n) for n in ("Operator", "Panel", "Menu", "UIList", "PropertyGroup",
                                               "AddonPreferences", "Header", "Macro", "Gizmo", "GizmoGroup")
             if hasattr(bpy.types, n)]
    for base in bases:
        for cls in list(walk(base)):
            if cls.__module__.startswith(MODULE) and getattr(cls, "is_registered", False):
                try:
                    bpy.utils.unregister_class(cls)
                except RuntimeError:
                    pass


def _raise(error: BaseException) -> None:
    raise error


def uninstall() -> None:
    """Disable the extension and remove the temporary repository folder."""
    if not _state.pop("enabled", False):
        return
    import bpy  # noqa: F401
    import addon_utils

    try:
        addon_utils.disable(MODULE, default_set=True)
    finally:
        parent = _state.pop("parent", None)
        if parent is not None:
            shutil.rmtree(parent, ignore_errors=True)
