"""One corridor search (`corridor.connected_corridor`): the first attempt that joins the start to its
regions wins; when none does, the search says which region, how near the start's component comes and
after how many attempts."""

import numpy as np
import pytest

from armature_rl.core.corridor import (Attempt, Region, attempts_of, box_states, component, connected_corridor, filled,
                                      nearest_pose_in_region)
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


def test_a_filled_path_moves_at_most_half_a_grid_step_per_joint(world):
    steps = world.rig.steps
    path = filled(np.array([[0.0, 90.0, 0.0, 100.0], [40.0, 30.0, 20.0, 60.0], [41.0, 30.0, 20.0, 60.0]]), steps)
    assert np.abs(np.diff(path, axis=0) / steps).max() <= 0.5 + 1e-9
    assert (path[[0, -1]] == [[0.0, 90.0, 0.0, 100.0], [41.0, 30.0, 20.0, 60.0]]).all()


def test_no_move_or_box_wraps_past_a_joints_limit(world):
    """The state one stride past a joint's last cell is that joint's first cell with the joint above it
    one step on: in the flat numbering it is a neighbour, on the grid it is far. The one-joint moves
    never join the two, and a box around a path at the limit holds no state beyond it."""
    rig = world.rig
    for joint in range(len(world.shape)):
        cells = [0] * len(world.shape)
        cells[joint] = world.shape[joint] - 1
        cells[joint - 1] = 1 if joint else 0
        edge = int(np.dot(cells, world.strides))
        past = edge + world.strides[joint]
        if past >= rig.state_count:
            continue
        assert component(world, np.array([edge, past]), edge).tolist() == [edge]
    top = rig.lows + rig.steps * (np.array(world.shape) - 1)  # every joint at its highest grid angle
    path = filled(np.array([top - 3 * rig.steps, top]), rig.steps)
    for width in (1, 2):
        poses = world.poses_of(box_states(world, path, width))
        assert (poses <= top + 1e-9).all()
        assert (np.abs(poses[:, None, :] - path[None]) <= (width + 1) * rig.steps).all(axis=2).any(axis=1).all()


def test_a_region_near_a_state_the_start_does_not_reach_is_not_joined(world):
    """Two states two steps apart (not joined): the region around the far one's hand is not reached, the
    gap is from the start's own hand, and no pose is found there."""
    start = world.rig.state_of_pose([0.0, 90.0, 0.0, 100.0])
    far = world.rig.state_of_pose([20.0, 90.0, 0.0, 100.0])
    point = world.hand(far)
    search = connected_corridor(world, attempts_of([()], lambda: Attempt(np.array([start]), "alone", keep=(far,))),
                                start, [Region(point, 0.5)])
    assert not search.connected and far in search.states
    assert search.gap == pytest.approx(float(np.linalg.norm(np.subtract(world.hand(start), point))))
    assert nearest_pose_in_region(search, point, 0.5, np.asarray(world.pose(far), dtype=float)) is None


def test_the_nearest_pose_in_a_region_is_the_joined_one_nearest_in_degrees(world):
    first = [0.0, 90.0, 0.0, 100.0]
    start = world.rig.state_of_pose(first)
    path = _line(world, first, [30.0, 60.0, 20.0, 80.0])
    search = connected_corridor(world, attempts_of([(2,)], lambda width: Attempt(box_states(world, path, width), "box")),
                                start, [Region(world.hand(start), 0.1)])
    assert search.connected
    point, radius = np.asarray(world.hand(start)), 30.0
    wanted = np.array([14.0, 77.0, 9.0, 91.0])
    got = nearest_pose_in_region(search, point, radius, wanted)
    poses = world.poses_of(search.states)
    inside = search.joined & (np.linalg.norm(search.hands - point, axis=1) <= radius)
    assert inside.sum() > 10
    assert np.abs(got - wanted).sum() == pytest.approx(np.abs(poses[inside] - wanted).sum(axis=1).min())
