"""The extension's own name and its user folder for presets.

Preset files of the user (``rigs/``, ``figures/``, ``learning/`` with JSON
files) live under ``bpy.utils.extension_path_user``; the engine's loaders
search them before the shipped presets, so a user's file shadows a shipped one.
"""

from __future__ import annotations

import bpy

# The extension's module name (``bl_ext.<repo>.armature_rl`` once installed).
ADDON_PACKAGE = __package__.rpartition(".")[0]


def user_preset_folder(create: bool = False) -> str | None:
    """The user preset folder; None when the add-on runs outside an extension repository."""
    try:
        return bpy.utils.extension_path_user(ADDON_PACKAGE, path="presets", create=create)
    except (ValueError, RuntimeError, TypeError):
        return None


def preset_folders() -> list[str]:
    """Extra preset folders for the engine's loaders, searched before the shipped ones."""
    folder = user_preset_folder(create=False)
    return [folder] if folder else []


def addon_preferences(context: bpy.types.Context | None = None) -> bpy.types.AddonPreferences | None:
    """This add-on's preferences, or None when it is registered without being enabled."""
    context = context or bpy.context
    addon = context.preferences.addons.get(ADDON_PACKAGE)
    return addon.preferences if addon is not None else None
