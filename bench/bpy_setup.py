"""What the benchmark's bpy scripts (run as files in a child process) share: this checkout enabled as
an extension through the launcher the tests use, and its modules by name."""

from __future__ import annotations

import importlib
import importlib.util
import json
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Callable

ROOT = Path(__file__).resolve().parents[1]


@dataclass
class Extension:
    """The enabled checkout: its modules by name, and `close` to disable it and leave."""

    launcher: ModuleType
    module: str
    folder: Path

    def engine(self, name: str) -> ModuleType:
        """The engine's module ``name`` ("rig", "core.rig"): a bare name is looked up in the rooms."""
        package = f"{self.module}.armature_rl"
        if "." not in name:
            rooms = Path(importlib.import_module(package).__file__).parent
            found = [room.name for room in rooms.iterdir() if (room / f"{name}.py").exists()]
            if len(found) == 1:
                name = f"{found[0]}.{name}"
        return importlib.import_module(f"{package}.{name}")

    def scene(self, name: str) -> ModuleType:
        return importlib.import_module(f"{self.module}.scene.{name}")

    def disable(self) -> None:
        self.launcher.disable_checkout(self.module, self.folder)

    def leave(self, code: int = 0) -> None:
        self.launcher.leave_if_exit_crashes(code)


def enable_extension(repository: str = "armrl_bench") -> Extension | None:
    """The checkout enabled as an extension; None, with the skip printed as the script's JSON
    result, where bpy does not import."""
    try:
        import bpy  # noqa: F401  (only whether it imports)
    except Exception as error:
        print(json.dumps({"skipped": f"bpy does not import: {type(error).__name__}: {error}"}))
        return None
    spec = importlib.util.spec_from_file_location("armrl_launcher", ROOT / "tools" / "launcher.py")
    launcher = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(launcher)
    return Extension(launcher, *launcher.enable_checkout(ROOT, repository))


def run_measured(measure: Callable[[Extension], dict]) -> int:
    """A bpy script's frame: the checkout enabled, ``measure(ext)``'s result printed as the JSON of the
    last line, the extension disabled and Blender left; 0 where bpy does not import (the skip printed)."""
    ext = enable_extension()
    if ext is None:
        return 0
    try:
        print(json.dumps(measure(ext)))
    finally:
        ext.disable()
    ext.leave(0)
    return 0
