"""Fixtures of the bpy tests: the checkout installed as a real extension.

BLENDER_USER_RESOURCES must point at a temporary folder before bpy is first
imported, so no test reads or writes a home directory: set it first thing.
Learning is the slow part, so the records the scene tests bake are learned
once per session; every test gets its own deep copy.
"""

import atexit
import os
import shutil
import sys
import tempfile

if "bpy" not in sys.modules:
    os.environ["BLENDER_USER_RESOURCES"] = tempfile.mkdtemp(prefix="armrl_user_")
    # Registered before bpy is imported, so it runs after bpy's own exit handlers (atexit runs last
    # in, first out); without it every session left a folder in the temporary directory.
    atexit.register(shutil.rmtree, os.environ["BLENDER_USER_RESOURCES"], True)

import copy  # noqa: E402
import importlib  # noqa: E402
from pathlib import Path  # noqa: E402

import pytest  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _install  # noqa: E402

import bpy  # noqa: E402


_STATUS = pytest.StashKey[int]()


def pytest_sessionfinish(session, exitstatus):
    session.config.stash[_STATUS] = int(exitstatus)


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config):
    """bpy 4.2 crashes at interpreter exit once an export ran (see tools/launcher.py's
    `leave_if_exit_crashes`): there the run ends now, after pytest's summary, with its status."""
    if _STATUS in config.stash:
        _install.load_launcher().leave_if_exit_crashes(config.stash[_STATUS])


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


class Modules:
    """``modules.name``: the package's own attribute (``CLASSES``), else its submodule ``name``, else
    (the engine's rooms) the submodule ``name`` of the one subpackage that has it (``engine.rig`` is
    ``armature_rl.core.rig``)."""

    def __init__(self, package: str):
        self._package = package

    def __getattr__(self, name: str):
        if name.startswith("_"):
            raise AttributeError(name)
        package = importlib.import_module(self._package)
        if hasattr(package, name):
            return getattr(package, name)
        folder = Path(package.__file__).parent
        if (folder / f"{name}.py").exists() or (folder / name / "__init__.py").exists():
            return importlib.import_module(f"{self._package}.{name}")
        rooms = [room.name for room in folder.iterdir() if (room / f"{name}.py").exists()]
        if len(rooms) != 1:
            raise AttributeError(f"{self._package} has {len(rooms)} modules named {name!r}: {rooms}")
        return importlib.import_module(f"{self._package}.{rooms[0]}.{name}")


class Installed:
    """The modules of the installed copy (not the one pytest imported).

    ``ext.rig``, ``ext.bake``, ... are the scene library's modules
    (``scene/<name>.py``); ``ext.properties`` and ``ext.batch`` the top-level
    ones; ``ext.engine.<name>``, ``ext.operators.<name>`` and ``ext.ui.<name>``
    the packages' modules; ``ext.errors`` the engine's errors.
    """

    SCENE = ("convention", "rig", "board", "keys", "bake", "traces", "export", "render", "store",
             "training", "presets", "look")
    TOP = ("properties", "batch")

    def __init__(self, module: str):
        self.module = module
        self.engine = Modules(f"{module}.armature_rl")
        self.operators = Modules(f"{module}.operators")
        self.ui = Modules(f"{module}.ui")

    def lay_out(self, rig, records, options=None, fps: float = 24.0) -> list:
        """The engine's `motion.timeline.lay_out` of record dicts (as a file holds them)."""
        timeline = self.engine.timeline
        return timeline.lay_out(rig, [self.engine.records.FigureRecord(r) for r in records],
                                options if options is not None else timeline.BakeOptions(), fps=fps)

    def bake_records(self, scene, obj, rig, records, options=None):
        """The records laid out by the engine at the scene's frame rate, then baked: what the batch
        command and the panel's Bake do."""
        options = options if options is not None else self.engine.timeline.BakeOptions()
        laid = self.lay_out(rig, records, options, fps=scene.render.fps / scene.render.fps_base)
        return self.bake.bake(scene, obj, laid, options)

    def __getattr__(self, name: str):
        if name in self.SCENE:
            return importlib.import_module(f"{self.module}.scene.{name}")
        if name in self.TOP:
            return importlib.import_module(f"{self.module}.{name}")
        if name == "errors":
            return importlib.import_module(f"{self.module}.armature_rl.common.errors")
        raise AttributeError(name)


def _learn(ext: Installed, names, params, seed: int) -> list:
    engine = ext.engine
    rig = engine.rig_file.load_rig("arm4")
    job = engine.job.LearningJob(engine.world.GridWorld(rig),
                                 [engine.tasks.Task(engine.figures.load_figure(n)) for n in names], params, seed=seed)
    job.run()
    return [engine.records.figure_record(result, rig) for result in job.results]


@pytest.fixture(scope="session")
def _learned(addon):
    """Two arm4 figures learned with the tuned preset (quarter circle, vertical line)."""
    ext = Installed(addon)
    return _learn(ext, ("quartercircle", "vline"), ext.engine.params.load_params("tuned"), seed=3)


@pytest.fixture
def records(_learned):
    """Copies of the session's two learned records (quartercircle, vline), free to change."""
    return copy.deepcopy(_learned)


@pytest.fixture(scope="session")
def _planned(addon):
    ext = Installed(addon)
    return _learn(ext, ("hline",), ext.engine.params.LearningParams(solver="planner"), seed=0)


@pytest.fixture
def hline(_planned):
    """The horizontal line on arm4, planned (exact and quick): the hand's speed along it varies."""
    return copy.deepcopy(_planned[0])
