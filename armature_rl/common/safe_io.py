"""The one output check and the one safe writer every layer uses.

A target is checked before any work: a file name (with a given suffix if
asked) in an existing, writable folder, and not an existing file unless
overwriting is allowed.  An existing target that is not a regular file (a
symbolic link, a FIFO, a device node, a socket, a folder) is refused even
when overwriting is allowed: writing replaces the target by renaming a new
file over it, which would replace a link or a node such as /dev/null with a
regular file.
"""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path
from typing import Sequence

from .errors import ArmatureRLError, OutputError


def check_output_path(path: Path | str, force: bool = False, suffixes: Sequence[str] = ()) -> Path:
    """The checked target, ``~`` expanded; any problem raises `ArmatureRLError`.

    ``force`` allows replacing an existing regular file, nothing else;
    ``suffixes`` (lower case, with the dot) are the endings allowed.
    """
    if "\x00" in str(path):
        raise ArmatureRLError(f"{str(path)!r}: a file name cannot hold a NUL character")
    path = Path(os.fspath(path)).expanduser()
    if suffixes and path.suffix.lower() not in suffixes:
        raise ArmatureRLError(f"{path}: the file name must end with {' or '.join(suffixes)}")
    try:
        mode = os.lstat(path).st_mode
    except (FileNotFoundError, NotADirectoryError):
        mode = None
    except OSError as error:
        raise ArmatureRLError(f"{path}: cannot be checked ({error.strerror})") from None
    if mode is not None:
        if stat.S_ISLNK(mode):
            raise ArmatureRLError(f"{path} is a symbolic link and is kept; name the file itself")
        if stat.S_ISDIR(mode):
            raise ArmatureRLError(f"{path} is a folder; name a file to write")
        if not stat.S_ISREG(mode):
            raise ArmatureRLError(f"{path} is not a regular file (a FIFO, device or socket) and is never "
                                  f"replaced; name a file")
        if not force:
            raise ArmatureRLError(f"{path} exists and is kept; allow overwriting (--force, or Overwrite "
                                  f"in Blender) to replace it")
    folder = path.parent if str(path.parent) else Path(".")
    if folder.exists() and not folder.is_dir():
        raise ArmatureRLError(f"{path}: {folder} is a file, not a folder")
    if not folder.is_dir():
        raise ArmatureRLError(f"{path}: folder {folder} does not exist")
    _check_writable(folder, f"{path}: folder {folder}")
    return path


def _check_writable(folder: Path, named: str) -> None:
    """Refuse a folder no file can be made in.  Permissions are not enough: root passes
    `os.access` on any folder, and a read-only mount or a network share's rights say no only when a
    file is made, so one is made and removed (a name no output uses)."""
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ArmatureRLError(f"{named} is not writable")
    try:
        handle, probe = tempfile.mkstemp(prefix=".armrl-probe-", dir=folder)
    except OSError as error:
        raise ArmatureRLError(f"{named} is not writable ({error.strerror})") from None
    os.close(handle)
    os.unlink(probe)


def check_output_folder(path: Path | str, what: str = "the output folder") -> Path:
    """A folder outputs go into (made, with its parents, when it does not exist), checked before any
    work: named, not a file, and writable (or, not there yet, in a writable folder)."""
    if not str(path).strip():
        raise ArmatureRLError(f"{what} is an empty name: name a folder")
    if "\x00" in str(path):
        raise ArmatureRLError(f"{str(path)!r}: a folder name cannot hold a NUL character")
    path = Path(os.fspath(path)).expanduser()
    existing = path
    while not existing.exists() and existing != existing.parent:
        if existing.is_symlink():
            raise ArmatureRLError(f"{path}: {existing} is a broken symbolic link; name a folder")
        existing = existing.parent
    if not existing.is_dir():
        raise ArmatureRLError(f"{path}: {what} names a file, not a folder" if existing == path else
                              f"{path}: {what} cannot be made: {existing} is a file, not a folder")
    _check_writable(existing, f"{path}: the folder" if existing == path else f"{path}: folder {existing}")
    return path


def write_text_safely(path: Path | str, text: str, force: bool = False) -> Path:
    """Write ``text`` (UTF-8) whole or not at all, after `check_output_path`.

    The text goes to a temporary file in the same folder, renamed over the
    target: a failure leaves the old file as it was and no temporary behind.
    """
    path = check_output_path(path, force)
    folder = path.parent if str(path.parent) else Path(".")
    try:
        handle, temporary = tempfile.mkstemp(prefix=".armrl-", suffix=".tmp", dir=folder)
    except OSError as error:
        raise OutputError(f"{path}: cannot write in {folder} ({error.strerror})") from None
    try:
        with os.fdopen(handle, "w", encoding="utf-8") as stream:
            stream.write(text)
        # mkstemp makes the file private (0600); give it the usual mode.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(temporary, 0o666 & ~umask)
        os.replace(temporary, path)
    except BaseException:
        try:
            os.unlink(temporary)
        except OSError:
            pass
        raise
    return path
