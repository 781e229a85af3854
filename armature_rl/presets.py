"""Where the JSON presets live and how they are read.

The shipped presets sit in ``presets/`` beside this package (the extension's
root); callers may add folders of their own (the extension adds its user
directory), searched first so a user's file can shadow a shipped one.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Iterable

from .errors import ArmatureRLError

SHIPPED_PRESETS = Path(__file__).resolve().parent.parent / "presets"
KINDS = ("rigs", "figures", "learning")


def preset_folders(kind: str, extra: Iterable[Path | str] = ()) -> list[Path]:
    """The folders holding presets of one kind, user folders first."""
    if kind not in KINDS:
        raise ValueError(f"unknown preset kind {kind!r}")
    folders = [Path(p) / kind for p in extra]
    folders.append(SHIPPED_PRESETS / kind)
    return [f for f in folders if f.is_dir()]


def preset_names(kind: str, extra: Iterable[Path | str] = ()) -> list[str]:
    names: set[str] = set()
    for folder in preset_folders(kind, extra):
        names.update(p.stem for p in folder.glob("*.json"))
    return sorted(names)


def read_json_file(path: Path | str) -> object:
    """Read a JSON file, turning every way it can fail into one clear message."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ArmatureRLError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise ArmatureRLError(f"{path}: is a folder, not a file") from None
    except (OSError, ValueError) as error:  # ValueError: undecodable bytes, a NUL in the path
        raise ArmatureRLError(f"{path}: cannot be read ({error})") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as error:
        raise ArmatureRLError(
            f"{path}: not valid JSON at line {error.lineno}, column {error.colno}: {error.msg}"
        ) from None
    except RecursionError:
        raise ArmatureRLError(f"{path}: cannot be read: nested too deeply for a JSON reader") from None
    except ValueError as error:  # a number of more than 4300 digits
        raise ArmatureRLError(f"{path}: cannot be read: {error}") from None


def load_preset(kind: str, name: str, extra: Iterable[Path | str] = ()) -> dict:
    """The JSON object of a named preset; unknown names list the known ones."""
    for folder in preset_folders(kind, extra):
        path = folder / f"{name}.json"
        if path.is_file():
            data = read_json_file(path)
            if not isinstance(data, dict):
                raise ArmatureRLError(f"{path}: a preset must be a JSON object")
            return data
    known = ", ".join(preset_names(kind, extra)) or "none"
    singular = kind[:-1] if kind != "learning" else "learning preset"
    raise ArmatureRLError(f"unknown {singular} {name!r}; known: {known}")
