import numpy as np
import pytest

from armature_rl.params import LearningParams
from armature_rl.world import Goal


def test_action_digits_move_their_joint(arm4, world4):
    start = arm4.state_of_pose([40, 90, 120, 70])
    for action in range(8):
        coordinates = world4.coordinates(start)
        state = world4.step(start, coordinates, action)
        pose = np.array(arm4.pose_of_state(state)) - [40, 90, 120, 70]
        expected = np.zeros(4)
        expected[action // 2] = 10 if action % 2 == 0 else -10
        np.testing.assert_array_equal(pose, expected)


def test_moves_past_a_limit_leave_the_arm_in_place(arm4, world4):
    corner = arm4.state_of_pose([0, 180, 0, 150])
    for action, stays in ((1, True), (0, False), (2, True), (5, True), (6, True), (7, False)):
        state = world4.step(corner, world4.coordinates(corner), action)
        assert (state == corner) == stays, action
    neighbours = world4.neighbours(np.array([corner]))[0]
    assert list(neighbours == corner) == [False, True, True, False, False, True, True, False]
    table = world4.next_state_table
    assert list(table[corner * 8:(corner + 1) * 8]) == neighbours.tolist()


def test_distances_and_nearest_state(arm4, world4):
    state = arm4.state_of_pose([30, 60, 100, 40])
    point = world4.hands[state] + [0.0, 0.0, 0.5]
    np.testing.assert_allclose(world4.distances(point), np.linalg.norm(world4.hands - point, axis=1))
    nearest, distance = world4.nearest_state(point)
    assert distance == pytest.approx(0.5) and np.allclose(world4.hands[nearest], world4.hands[state])


def test_goal_region_reward_and_terminal(arm4, world4):
    point = world4.hands[arm4.state_of_pose([30, 60, 100, 40])] + [0.0, 3.0, 0.0]
    plain = Goal(world4, point, LearningParams(tolerance=5.0, goal_reward=100.0))
    assert plain.radius == 5.0 and plain.grid_limit <= 3.0
    assert plain.is_terminal(5.0) and not plain.is_terminal(5.01)
    assert plain.reward(4.0) == 96.0 and plain.reward(6.0) == -6.0
    d = plain.distance
    assert plain.region.tolist() == (d <= 5.0).tolist()
    assert list(plain.terminal) == (d <= 5.0).astype(int).tolist()
    assert plain.rewards == [100.0 - x if x <= 5.0 else -x for x in d.tolist()]
    # With a slack the region shrinks to the grid limit plus the slack, never beyond the tolerance.
    tight = Goal(world4, point, LearningParams(tolerance=5.0, slack=0.5))
    assert tight.radius == pytest.approx(tight.grid_limit + 0.5) and tight.region.sum() < plain.region.sum()
    assert Goal(world4, point, LearningParams(tolerance=5.0, slack=100.0)).radius == 5.0
