import numpy as np

from armature_rl.actions import parse_action_map, replay
from armature_rl.errors import ActionStringError

import pytest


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


def test_replay_matches_stepping(arm4, world4):
    start_pose = [0, 90, 10, 100]
    poses, hand = replay(arm4, start_pose, "0246135701")
    state = arm4.state_of_pose(start_pose)
    coordinates = world4.coordinates(state)
    for k, action in enumerate("0246135701", start=1):
        state = world4.step(state, coordinates, int(action))
        assert tuple(poses[k]) == arm4.pose_of_state(state)
    np.testing.assert_allclose(hand, arm4.forward_kinematics(poses))


def test_replay_with_another_convention_and_links(arm4):
    mapping = parse_action_map("0=elPitch+,1=elPitch-,2=shPitch+", arm4)
    poses, _ = replay(arm4, [0, 0, 0, 0], "0002", mapping)
    assert poses[-1].tolist() == [0, 0, 10, 30]
    _, hand = replay(arm4.with_links([70, 55]), [0, 0, 0, 0], "")
    np.testing.assert_allclose(hand, [[0, -125, 0]], atol=1e-9)


def test_bad_action_strings_name_position_and_character(arm4):
    with pytest.raises(ActionStringError, match=r"position 3: '9'"):
        replay(arm4, [0, 0, 0, 0], "019")
    with pytest.raises(ActionStringError, match=r"position 2: 'x'"):
        replay(arm4, [0, 0, 0, 0], "0x")
