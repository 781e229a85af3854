"""Run the batch command with the bpy module from PyPI, which has no Blender binary.

    python tools/launcher.py draw --alphabet --blend out/alphabet.blend

does what ``blender --background --command armature_rl draw ...`` does:
it enables this checkout as a real extension (a custom extension
repository whose folder links to the checkout as ``armature_rl``) and calls
the same handler, `batch.main`.  Run as a file, not imported by
the extension.  BLENDER_USER_RESOURCES points at a temporary folder unless
set, so the user's own Blender settings are never touched.

The work runs in a child process whose output this one passes on line by
line (`run_quietly`), each line headed by ARMRL_LOG_PREFIX and the seconds
since the start when that is set (`make demo` runs two commands at once and
names them), without the lines that mean nothing to a user: the bpy module's
``EGL Error (0x3009): EGL_BAD_MATCH`` (its OpenGL setup in background tries
contexts the CPU's Mesa cannot make before one it can: harmless, Workbench
renders), blank lines, Blender's ``Saved:`` and export chatter (the command
tells each file it wrote itself) and glTF's Draco notice.  ARMRL_RAW_LOG=1
passes everything on unchanged, in this process.
"""

from __future__ import annotations

import atexit
import ctypes
import importlib
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

CHECKOUT = Path(__file__).resolve().parents[1]
REPOSITORY = "armrl_local"
PACKAGE = "armature_rl"


def enable_checkout(checkout: Path = CHECKOUT, repository: str = REPOSITORY) -> tuple[str, Path]:
    """Enable ``checkout`` as an extension; (module name, the repository folder).

    The tests install the extension through this same function.
    """
    import bpy
    import addon_utils

    folder = Path(tempfile.mkdtemp(prefix="armrl-repo-"))
    # The module is named after the folder, and a checkout's folder name need
    # not be a valid identifier: link it under the package name.
    (folder / PACKAGE).symlink_to(Path(checkout).resolve(), target_is_directory=True)
    repos = bpy.context.preferences.extensions.repos
    existing = next((r for r in repos if r.module == repository), None)
    if existing is None:
        repos.new(name=repository, module=repository, custom_directory=str(folder), source='USER')
    else:
        existing.custom_directory = str(folder)
    module = f"bl_ext.{repository}.{PACKAGE}"

    def fail(error: BaseException) -> None:
        raise error

    try:
        enabled = addon_utils.enable(module, default_set=True, handle_error=fail)
    except BaseException:
        # A register() that fails half way leaves classes registered, and
        # those make bpy hang at exit: take them out before re-raising.
        unregister_leftovers(module)
        raise
    if enabled is None:
        unregister_leftovers(module)
        raise RuntimeError(f"could not enable {module}")
    return module, folder


def disable_checkout(module: str, folder: Path) -> None:
    import addon_utils

    try:
        addon_utils.disable(module, default_set=True)
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def unregister_leftovers(module: str) -> None:
    """Unregister every class of ``module`` still registered."""
    import bpy

    def walk(base):
        for cls in base.__subclasses__():
            yield cls
            yield from walk(cls)

    names = ("Operator", "Panel", "Menu", "UIList", "PropertyGroup", "AddonPreferences",
             "Header", "Macro", "Gizmo", "GizmoGroup")
    for base in (getattr(bpy.types, n) for n in names if hasattr(bpy.types, n)):
        for cls in list(walk(base)):
            if cls.__module__.startswith(module) and getattr(cls, "is_registered", False):
                try:
                    bpy.utils.unregister_class(cls)
                except RuntimeError:
                    pass


def leave_if_exit_crashes(status: int) -> None:
    """On a bpy that crashes at interpreter exit, end the process now with ``status``.

    The bpy 4.2 module (4.2.23 LTS from PyPI) crashes with SIGSEGV after the
    interpreter has finalised whenever a class with a Python callback property
    (``update=``, ``items=``, ``poll=``) was ever registered, even if it was
    unregistered since: its C++ static destructors (SpaceType) call into the
    finalised interpreter.  Blender's own Rigify does the same.  4.5 and 5.0
    exit cleanly, and there this returns; 4.3 and 4.4 were not tried.  Where it
    crashes, the atexit handlers (which close Blender down) run now, the
    buffers are flushed, and the process ends without the static destructors.
    A Blender binary is not affected.
    """
    import bpy

    if bpy.app.version >= (4, 5):
        return
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        stream.flush()
    ctypes.CDLL(None).fflush(None)  # Blender's own printf output, which os._exit would drop
    os._exit(status)


def main(argv: list[str]) -> int:
    own_resources = None
    if "BLENDER_USER_RESOURCES" not in os.environ:
        own_resources = tempfile.mkdtemp(prefix="armrl-user-")
        os.environ["BLENDER_USER_RESOURCES"] = own_resources
    import bpy  # noqa: F401 - only now: it reads BLENDER_USER_RESOURCES when imported

    module, folder = enable_checkout()
    try:
        return importlib.import_module(f"{module}.batch").main(argv)
    finally:
        # A class still registered at exit makes the bpy module hang.
        disable_checkout(module, folder)
        if own_resources:
            shutil.rmtree(own_resources, ignore_errors=True)


# Lines a user need not see (see the module's docstring), by how they begin.
QUIET = (b"EGL Error (0x3009)", b"Saved: '", b"Info: Saved copy as", b"FBX export starting",
         b"export finished in", b"INFO Draco mesh compression is available")
CHILD = "ARMRL_LAUNCHER_CHILD"


def shown(line: bytes) -> bool:
    text = line.strip()
    return bool(text) and not text.startswith(QUIET)


def run_quietly(argv: list[str]) -> int:
    """Run this launcher in a child process on ``argv``, its output passed on as `shown` keeps it."""
    prefix = os.environ.get("ARMRL_LOG_PREFIX", "")
    began = time.perf_counter()
    child = subprocess.Popen([sys.executable, str(Path(__file__).resolve()), *argv],
                             env={**os.environ, CHILD: "1"}, stdout=subprocess.PIPE, stderr=subprocess.PIPE)

    def relay(source, target) -> None:
        for line in iter(source.readline, b""):
            if shown(line):
                head = f"{prefix:<9}{time.perf_counter() - began:6.1f} s  " if prefix else ""
                target.write(head.encode() + line.rstrip(b"\r\n") + b"\n")
                target.flush()
        source.close()

    relays = [threading.Thread(target=relay, args=(child.stdout, sys.stdout.buffer), daemon=True),
              threading.Thread(target=relay, args=(child.stderr, sys.stderr.buffer), daemon=True)]
    for thread in relays:
        thread.start()
    while True:
        try:
            status = child.wait()
            break
        except KeyboardInterrupt:  # the child has the terminal's Ctrl-C too: let it end its own way
            continue
    for thread in relays:
        thread.join()
    return status if status >= 0 else 128 - status  # ended by a signal: as a shell tells it


if __name__ == "__main__":
    if os.environ.get(CHILD) is None and os.environ.get("ARMRL_RAW_LOG", "") in ("", "0"):
        sys.exit(run_quietly(sys.argv[1:]))
    status = main(sys.argv[1:])
    leave_if_exit_crashes(status)
    sys.exit(status)
