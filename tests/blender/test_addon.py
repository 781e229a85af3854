"""The add-on as Blender loads it: registration, the manifest, the user preset folder.

Everything goes through the installed copy (``bl_ext.<repo>.armature_rl``).
"""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import addon_utils
import bpy
from _helpers import create_rig, props, reenable

PANELS = ("ARMRL_PT_main", "ARMRL_PT_rig", "ARMRL_PT_task", "ARMRL_PT_alphabet", "ARMRL_PT_bake",
          "ARMRL_PT_export")
OPERATORS = ("ARMRL_OT_create_rig", "ARMRL_OT_train", "ARMRL_OT_cancel_train", "ARMRL_OT_bake",
             "ARMRL_OT_preview", "ARMRL_OT_remove_figure", "ARMRL_OT_import_alphabet",
             "ARMRL_OT_export_alphabet", "ARMRL_OT_export_fbx", "ARMRL_OT_export_glb", "ARMRL_OT_export_bvh",
             "ARMRL_OT_save_blend_copy", "ARMRL_OT_apply_preset")


def registered_names():
    return [name for name in dir(bpy.types) if name.startswith("ARMRL_")]


def test_disable_enable_leaves_nothing_behind(ext):
    module = ext.module
    assert hasattr(bpy.types.Scene, "armrl")
    assert "ARMRL_PT_main" in registered_names()
    assert bpy.context.preferences.addons[module].preferences.frames_per_action == 6

    addon_utils.disable(module, default_set=True)
    try:
        assert not hasattr(bpy.types.Scene, "armrl")
        assert registered_names() == []
        assert module not in bpy.context.preferences.addons
    finally:
        reenable(module)

    assert hasattr(bpy.types.Scene, "armrl")
    for name in (*PANELS, "ARMRL_UL_alphabet", "ARMRL_MT_learning_presets", *OPERATORS):
        assert hasattr(bpy.types, name), name
    create_rig()  # works again after the cycle


def test_the_class_lists_are_what_register_registers(ext):
    """`_unregister_leftovers` relies on these lists holding every class of ours."""
    classes = ext.properties.CLASSES + ext.operators.CLASSES + ext.ui.CLASSES
    names = {c.__name__ for c in classes}
    assert set(registered_names()) <= names
    assert names >= {*PANELS, *OPERATORS, "ARMRL_UL_alphabet", "ARMRL_MT_learning_presets"}
    assert all(c.is_registered for c in classes)
    addon_utils.disable(ext.module, default_set=True)
    try:
        assert not any(c.is_registered for c in classes)
    finally:
        reenable(ext.module)


def test_manifest_version_matches_the_engine(ext):
    root = Path(__file__).resolve().parents[2]
    manifest = tomllib.loads((root / "blender_manifest.toml").read_text())
    engine = __import__(f"{ext.module}.armature_rl", fromlist=["__version__"])
    assert manifest["version"] == engine.__version__
    assert manifest["id"] == "armature_rl" and manifest["blender_version_min"] == "4.2.0"


def test_user_preset_folder_is_searched_first(ext):
    folder = Path(bpy.utils.extension_path_user(ext.module, path="presets", create=True)) / "learning"
    assert ext.presets.user_preset_folder() == str(folder.parent)
    assert ext.presets.preset_folders() == [str(folder.parent)]
    folder.mkdir(exist_ok=True)
    (folder / "mine.json").write_text(json.dumps({"name": "mine", "alpha": 0.25, "gamma": 0.75}))
    try:
        assert bpy.ops.armrl.apply_preset(preset="mine") == {'FINISHED'}
        assert (props().alpha, props().gamma) == (0.25, 0.75)
    finally:
        (folder / "mine.json").unlink()
