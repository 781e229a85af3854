"""Run the batch command with the bpy module from PyPI, which has no Blender binary.

    python operators/launcher.py draw --alphabet --blend out/alphabet.blend

does what ``blender --background --command armature_rl draw ...`` does:
it enables this checkout as a real extension (a custom extension
repository whose folder links to the checkout as ``armature_rl``) and calls
the same handler, `operators.batch.main`.  Run as a file, not imported by
the extension.  BLENDER_USER_RESOURCES points at a temporary folder unless
set, so the user's own Blender settings are never touched.
"""

from __future__ import annotations

import importlib
import os
import shutil
import sys
import tempfile
from pathlib import Path

CHECKOUT = Path(__file__).resolve().parents[1]
REPOSITORY = "armrl_local"
PACKAGE = "armature_rl"
MODULE = f"bl_ext.{REPOSITORY}.{PACKAGE}"


def enable_checkout(checkout: Path = CHECKOUT) -> tuple[str, Path]:
    """Enable ``checkout`` as an extension; (module name, the repository folder)."""
    import bpy
    import addon_utils

    folder = Path(tempfile.mkdtemp(prefix="armrl-repo-"))
    # The module is named after the folder, and a checkout's folder name need
    # not be a valid identifier: link it under the package name.
    (folder / PACKAGE).symlink_to(checkout, target_is_directory=True)
    bpy.context.preferences.extensions.repos.new(
        name=REPOSITORY, module=REPOSITORY, custom_directory=str(folder), source='USER')

    def fail(error: BaseException) -> None:
        raise error

    if addon_utils.enable(MODULE, default_set=True, handle_error=fail) is None:
        raise RuntimeError(f"could not enable {MODULE}")
    return MODULE, folder


def main(argv: list[str]) -> int:
    own_resources = None
    if "BLENDER_USER_RESOURCES" not in os.environ:
        own_resources = tempfile.mkdtemp(prefix="armrl-user-")
        os.environ["BLENDER_USER_RESOURCES"] = own_resources
    import bpy  # noqa: F401 - only now: it reads BLENDER_USER_RESOURCES when imported
    import addon_utils

    module, folder = enable_checkout()
    try:
        return importlib.import_module(f"{module}.operators.batch").main(argv)
    finally:
        # A class still registered at exit makes the bpy module hang.
        addon_utils.disable(module, default_set=True)
        shutil.rmtree(folder, ignore_errors=True)
        if own_resources:
            shutil.rmtree(own_resources, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
