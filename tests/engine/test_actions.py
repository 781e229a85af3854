import numpy as np
import pytest

from armature_rl.core.actions import (DIGITS, action_move, allowed_digits, default_action_map, encode_actions,
                                 parse_action_map, replay, validate_actions)
from armature_rl.common.errors import ActionStringError


def test_the_digit_rule(arm4):
    assert [action_move(k) for k in range(6)] == [(0, 1), (0, -1), (1, 1), (1, -1), (2, 1), (2, -1)]
    assert action_move(35) == (17, -1)
    assert encode_actions([0, 7, 10, 35]) == "07az"
    assert allowed_digits(2) == "0123" and allowed_digits(18) == DIGITS
    assert default_action_map(arm4) == {"0": (0, 1), "1": (0, -1), "2": (1, 1), "3": (1, -1),
                                        "4": (2, 1), "5": (2, -1), "6": (3, 1), "7": (3, -1)}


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


def test_bad_action_strings_name_position_and_character(arm2, arm4):
    with pytest.raises(ActionStringError, match=r"position 3: '9'"):
        replay(arm4, [0, 0, 0, 0], "019")
    with pytest.raises(ActionStringError, match=r"position 2: 'x'"):
        replay(arm4, [0, 0, 0, 0], "0x")
    # arm2 has 4 actions: the digit 4 is one past them.
    with pytest.raises(ActionStringError, match=r"position 4: '4' is not an action \(allowed: 0123\)"):
        replay(arm2, [0, 0], "0124")
    with pytest.raises(ActionStringError, match=r"position 2: U\+0000"):
        validate_actions("0\x00", arm4)
    with pytest.raises(ActionStringError, match=r"position 1: ' '"):
        validate_actions(" 0", arm4)
    with pytest.raises(ActionStringError, match="must be text"):
        validate_actions(12, arm4)
    assert validate_actions("01234567", arm4) == "01234567"
