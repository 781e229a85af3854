"""One corridor search (`corridor.connected_corridor`): the first attempt that joins the start to its
regions wins; when none does, the search says which region, how near the start's component comes and
after how many attempts."""

import numpy as np
import pytest

from armature_rl.core.corridor import Attempt, Region, attempts_of, box_states, component, connected_corridor, filled
from armature_rl.core.rig_file import load_rig
from armature_rl.core.world import GridWorld


@pytest.fixture(scope="module")
def world():
    return GridWorld(load_rig("arm4"))


def _line(world, first, last):
    return filled(np.array([first, last], dtype=float), world.rig.steps)


def test_the_first_attempt_that_connects_is_kept(world):
    first, last = [0.0, 90.0, 0.0, 100.0], [40.0, 30.0, 20.0, 60.0]
    start, goal = world.rig.state_of_pose(first), world.rig.state_of_pose(last)
    path = _line(world, first, last)
    tried = []

    def make(width):
        tried.append(width)
        return Attempt(box_states(world, path, width), f"width {width}")

    search = connected_corridor(world, attempts_of([(1,), (2,), (3,)], make), start,
                                [Region(world.hand(goal), 0.5)])
    assert search.connected and search.reason is None and tried == [1] and search.attempts == 1
    assert goal in search.world.allowed and start in search.world.allowed
    assert set(component(search.world, search.states, start).tolist()) >= {goal}


def test_a_disconnected_corridor_says_where_and_how_near_it_came(world):
    first, last = [0.0, 90.0, 0.0, 100.0], [40.0, 30.0, 20.0, 60.0]
    start = world.rig.state_of_pose(first)
    path = _line(world, first, last)
    hand = np.asarray(world.hand(world.rig.state_of_pose(last)))
    # Cut the corridor in two half way along its path: every state whose first joint is past 20 degrees.
    def cut(width):
        states = box_states(world, path, width)
        poses = np.array([world.pose(s) for s in states])
        return Attempt(states[poses[:, 0] <= 20.0], f"cut, width {width}")

    search = connected_corridor(world, attempts_of([(1,), (2,)], cut), start,
                                [Region(tuple(world.hand(start)), 0.1, name="the start"),
                                 Region(tuple(hand), 0.5, name="the goal")])
    assert not search.connected and search.broken == 1 and search.attempts == 2
    reachable = component(search.world, search.states, start)
    nearest = np.linalg.norm(world.hands_of(reachable) - hand, axis=1).min()
    assert search.gap == pytest.approx(nearest) and search.gap > 0.5
    assert "the goal" in search.reason and "after 2 attempts (the last: cut, width 2)" in search.reason
    assert f"{search.gap:.2f} units away" in search.reason


def test_a_region_may_be_one_state(world):
    first, last = [0.0, 90.0, 0.0, 100.0], [10.0, 90.0, 0.0, 100.0]
    start, goal = world.rig.state_of_pose(first), world.rig.state_of_pose(last)
    only_start = connected_corridor(world, attempts_of([()], lambda: Attempt(np.array([start]), "alone", keep=(goal,))),
                                    start, [Region(world.hand(goal), 1e9, state=goal)])
    # The goal is kept in the corridor and is one step of the first joint from the start (10
    # degrees on this grid): the two states alone connect.  Two steps away they do not.
    assert only_start.connected
    far = world.rig.state_of_pose([20.0, 90.0, 0.0, 100.0])
    apart = connected_corridor(world, attempts_of([()], lambda: Attempt(np.array([start]), "alone", keep=(far,))),
                               start, [Region(world.hand(far), 1e9, state=far)])
    assert not apart.connected and "its pose" in apart.reason


def test_the_terminal_says_why_a_corridor_left_a_figure_incomplete(capsys):
    from armature_rl.cli_run import finish
    from armature_rl.cli_options import EXIT_FAILED

    records = [{"figure": {"name": "circle"}, "metrics": {"complete": False, "corridor_note": "the corridor does "
                "not join the start to vertex 9 of 40"}},
               {"figure": {"name": "hline"}, "metrics": {"complete": True, "corridor_note": None}}]
    assert finish(records) == EXIT_FAILED
    err = capsys.readouterr().err
    assert "not completed: circle" in err and "circle: the corridor does not join the start to vertex 9" in err
    assert "hline" not in err
