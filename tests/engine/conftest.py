import pytest

from armature_rl.drawing.job import LearningJob
from armature_rl.core.params import load_params
from armature_rl.core.rig_file import load_rig
from armature_rl.core.world import GridWorld
from armature_rl.writing.text_job import TextOptions, plan_text, write_text


@pytest.fixture(scope="session")
def arm4():
    return load_rig("arm4")


@pytest.fixture(scope="session")
def arm2():
    return load_rig("arm2")


@pytest.fixture(scope="session")
def world4(arm4):
    return GridWorld(arm4)


# "HI" written with `fine` (seed 0, the default options) is what test_writing and test_text_record
# both check: written once for the session (about 1.5 s), on the 1 degree arm4 and the layout those
# modules use. Its result and cache are shared: a test that changes them works on a copy.
HI_TEXT, HI_SEED = "HI", 0


@pytest.fixture(scope="session")
def fine_params():
    return load_params("fine")


@pytest.fixture(scope="session")
def fine_rig(fine_params):
    return load_rig("arm4").with_step(fine_params.grid_step)


@pytest.fixture(scope="session")
def fine_world(fine_rig):
    return GridWorld(fine_rig)


@pytest.fixture(scope="session")
def hi_layout(fine_rig):
    return plan_text(fine_rig, HI_TEXT)


@pytest.fixture(scope="session")
def hi_written(fine_world, hi_layout, fine_params):
    """"HI" written on `fine_world` with the default options: (the result, the cache it filled)."""
    cache = {}
    result = write_text(fine_world, hi_layout, fine_params, HI_SEED, TextOptions(), cache)
    return result, cache


def _refuse(*args, **kwargs):
    raise AssertionError("learning started")


@pytest.fixture
def no_learning(monkeypatch):
    """Fail the test if the command line starts any learning."""
    monkeypatch.setattr(LearningJob, "advance", _refuse)


@pytest.fixture
def unwritable_folder(tmp_path):
    """A folder no file can be made in: read-only by its mode, or, for root (whom a mode does not
    stop), sysfs, where nobody creates files."""
    import os
    import tempfile
    from pathlib import Path

    folder = tmp_path / "read-only"
    folder.mkdir()
    folder.chmod(0o555)
    try:
        os.close(tempfile.mkstemp(dir=folder)[0])
    except OSError:
        yield folder
    else:
        yield Path("/sys/kernel")
    folder.chmod(0o755)
