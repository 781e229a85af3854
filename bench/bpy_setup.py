"""What the benchmark's bpy scripts (run as files in a child process) share: this checkout enabled as
an extension through the launcher the tests use."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def enable_extension(repository: str = "armrl_bench") -> tuple[object, str, Path] | None:
    """(the launcher module, to disable the checkout and leave; the extension's module name; its
    repository folder), or None, with the skip printed as the script's JSON result, where bpy does
    not import."""
    try:
        import bpy  # noqa: F401
    except Exception as error:
        print(json.dumps({"skipped": f"bpy does not import: {type(error).__name__}: {error}"}))
        return None
    spec = importlib.util.spec_from_file_location("armrl_launcher", ROOT / "tools" / "launcher.py")
    launcher = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(launcher)
    return (launcher, *launcher.enable_checkout(ROOT, repository))
