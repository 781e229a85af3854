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
import importlib.util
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
    atexit.register(shutil.rmtree, _resources, True)  # before bpy is imported: runs after its handlers


def load_launcher():
    """tools/launcher.py, which enables a checkout the same way for `make demo`."""
    spec = importlib.util.spec_from_file_location("armrl_launcher", ROOT / "tools" / "launcher.py")
    launcher = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(launcher)
    return launcher


def install_extension() -> str:
    """Enable the checkout as an extension (once per process); its module name."""
    if _state.get("enabled"):
        return MODULE
    import bpy  # noqa: F401 - first: it puts Blender's scripts/modules on sys.path

    launcher = load_launcher()
    module, folder = launcher.enable_checkout(ROOT, REPO)
    assert module == MODULE
    _state.update(enabled=True, folder=folder, launcher=launcher)
    atexit.register(uninstall)
    return MODULE


def uninstall() -> None:
    """Disable the extension and remove the temporary repository folder."""
    if not _state.pop("enabled", False):
        return
    _state.pop("launcher").disable_checkout(MODULE, _state.pop("folder"))
