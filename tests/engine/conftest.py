import pytest

from armature_rl.job import LearningJob
from armature_rl.rig import load_rig
from armature_rl.world import GridWorld


@pytest.fixture(scope="session")
def arm4():
    return load_rig("arm4")


@pytest.fixture(scope="session")
def arm2():
    return load_rig("arm2")


@pytest.fixture(scope="session")
def world4(arm4):
    return GridWorld(arm4)


def _refuse(*args, **kwargs):
    raise AssertionError("learning started")


@pytest.fixture
def no_learning(monkeypatch):
    """Fail the test if the command line starts any learning."""
    monkeypatch.setattr(LearningJob, "advance", _refuse)
