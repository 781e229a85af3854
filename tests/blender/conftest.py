"""Fixtures of the bpy tests: the checkout installed as a real extension.

BLENDER_USER_RESOURCES must point at a temporary folder before bpy is first
imported, so no test reads or writes a home directory: set it first thing.
"""

import os
import sys
import tempfile

if "bpy" not in sys.modules:
    os.environ["BLENDER_USER_RESOURCES"] = tempfile.mkdtemp(prefix="armrl_user_")

import importlib  # noqa: E402
from pathlib import Path  # noqa: E402

import pytest  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _install  # noqa: E402

import bpy  # noqa: E402


@pytest.fixture(scope="session")
def addon():
    """The installed extension's module name (``bl_ext.<repo>.armature_rl``).

    Disabled at the end of the session: a class still registered when the
    interpreter exits makes bpy hang.
    """
    bpy.context.preferences.filepaths.save_version = 0
    module = _install.install_extension()
    yield module
    _install.uninstall()


@pytest.fixture
def ext(addon):
    """A fresh empty file; returns a namespace of the installed copy's modules."""
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.context.preferences.filepaths.save_version = 0
    return Installed(addon)


class Installed:
    """The modules of the installed copy (not the one pytest imported)."""

    def __init__(self, module: str):
        self.module = module

    def __getattr__(self, name: str):
        dotted = {
            "train": "operators.train",
            "scene_ops": "operators.scene",
            "properties": "operators.properties",
            "bake_ops": "operators.bake_ops",
            "actions": "armature_rl.actions",
            "knowledge": "armature_rl.knowledge",
            "errors": "armature_rl.errors",
        }[name]
        return importlib.import_module(f"{self.module}.{dotted}")

