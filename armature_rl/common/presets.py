"""Where the JSON presets live and how they are read.

The shipped presets sit in ``presets/`` beside this package (the extension's
root); callers may add folders of their own (the extension adds its user
directory), searched first so a user's file can shadow a shipped one.
"""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path
from typing import Iterable

from .errors import ArmatureRLError

SHIPPED_PRESETS = Path(__file__).resolve().parents[2] / "presets"  # armature_rl/common/ -> the root
KINDS = ("rigs", "figures", "learning")
# The most a JSON file may hold: an alphabet of the fine preset is about 0.6 MB per figure,
# and a stream with no end (/dev/zero, a FIFO) must not fill memory.
MAX_JSON_BYTES = 64 * 2**20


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
    """Read a JSON file, turning every way it can fail into one clear message.

    At most `MAX_JSON_BYTES` are read (a regular file larger is refused by its
    size, a stream once it gives more), and every text in it must be UTF-8
    that can be written back (no lone surrogate escape such as \\ud800)."""
    path = Path(path)
    try:
        with open(path, "rb") as stream:
            info = os.fstat(stream.fileno())
            if stat.S_ISREG(info.st_mode) and info.st_size > MAX_JSON_BYTES:
                raise ArmatureRLError(f"{path}: {info.st_size:,} bytes is more than a JSON file here may hold "
                                      f"({MAX_JSON_BYTES:,} bytes)")
            data = stream.read(MAX_JSON_BYTES + 1)
        if len(data) > MAX_JSON_BYTES:
            raise ArmatureRLError(f"{path}: gives more than a JSON file here may hold ({MAX_JSON_BYTES:,} bytes); "
                                  f"name a regular file")
        text = data.decode("utf-8")
    except ArmatureRLError:
        raise
    except FileNotFoundError:
        raise ArmatureRLError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise ArmatureRLError(f"{path}: is a folder, not a file") from None
    except UnicodeDecodeError as error:
        raise ArmatureRLError(f"{path}: cannot be read: not UTF-8 text (byte {error.start + 1})") from None
    except (OSError, ValueError) as error:  # ValueError: a NUL in the path
        raise ArmatureRLError(f"{path}: cannot be read ({error})") from None
    try:
        value = json.loads(text)
    except json.JSONDecodeError as error:
        raise ArmatureRLError(
            f"{path}: not valid JSON at line {error.lineno}, column {error.colno}: {error.msg}"
        ) from None
    except RecursionError:
        raise ArmatureRLError(f"{path}: cannot be read: nested too deeply for a JSON reader") from None
    except ValueError as error:  # a number of more than 4300 digits
        raise ArmatureRLError(f"{path}: cannot be read: {error}") from None
    check_texts(value, str(path))
    return value


def check_text(text: str, where: str) -> str:
    """``text`` if it can be written as UTF-8; a lone surrogate (JSON's "\\ud800",
    which no file, Blender name or terminal can hold) raises `ArmatureRLError`."""
    try:
        text.encode("utf-8")
    except UnicodeEncodeError as error:
        raise ArmatureRLError(f"{where}: text {text[:20]!a} holds {text[error.start]!a}, a lone surrogate "
                              f"escape, which is not a character") from None
    return text


def check_texts(value: object, where: str) -> None:
    """`check_text` on every key and text of a JSON value; the message names the
    first bad one's place after ``where`` (e.g. ``a.json: figures[2].figure.name``)."""
    pending = [(value, "")]
    while pending:
        item, at = pending.pop()
        if isinstance(item, str):
            check_text(item, f"{where}: {at or 'the document'}")
        elif isinstance(item, dict):
            for key, member in item.items():
                place = f"{at}.{key}" if at else str(key)
                check_text(str(key), f"{where}: a key in {at or 'the document'}")
                pending.append((member, place))
        elif isinstance(item, list):
            pending.extend((member, f"{at}[{i}]") for i, member in enumerate(item))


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
