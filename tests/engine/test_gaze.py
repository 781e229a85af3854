"""The head that looks at the chalk and the free arm that hangs relaxed (`motion.gaze`)."""

import numpy as np

from armature_rl.motion import gaze as G

FPS = 24.0
EYE = np.array([40.0, 34.0, -5.0])


def _circle(seconds: float, degrees_per_second: float) -> np.ndarray:
    """A tip going round the eye on the board at a steady angular speed, one point a frame."""
    t = np.arange(int(seconds * FPS)) / FPS
    yaw = np.radians(-30 + degrees_per_second * t)
    return EYE + 200.0 * np.column_stack([np.sin(yaw), -0.3 + 0 * t, np.cos(yaw)])


def _error(aim: np.ndarray, tips: np.ndarray) -> np.ndarray:
    """Degrees between the head's aim and the direction of the tip, per frame."""
    seen = tips - EYE
    seen /= np.linalg.norm(seen, axis=1, keepdims=True)
    cosine = np.clip(np.sum(G.aim_direction(aim) * seen, axis=1), -1, 1)
    return np.degrees(np.arccos(cosine))


def test_aim_angles_round_trip():
    tips = _circle(1.0, 40.0)
    d = G.aim_direction(G.aim_angles(tips, EYE))
    seen = (tips - EYE) / np.linalg.norm(tips - EYE, axis=1, keepdims=True)
    assert np.allclose(d, seen)


def test_head_follows_a_moving_chalk_with_a_lag():
    tips = _circle(3.0, 30.0)
    aim = G.head_aim(tips, EYE, FPS)
    error = _error(aim, tips)
    assert error[0] < 1e-9
    # After half a second the head follows within the dead zone plus what the chalk moves in its lag.
    assert error[12:].max() < G.DEAD_ZONE + 30.0 * 0.35
    # It lags: it looks where the chalk was a moment ago better than where it is.
    late = _error(aim[24:], tips[24 - 6:-6])
    assert late.mean() < error[24:].mean()


def test_head_settles_on_a_resting_chalk_and_holds():
    tips = np.vstack([_circle(1.0, 60.0), np.repeat(_circle(1.0, 60.0)[-1:], 48, axis=0)])
    aim = G.head_aim(tips, EYE, FPS)
    assert _error(aim[-12:], tips[-12:]).max() < G.DEAD_ZONE
    assert np.abs(np.diff(aim[-6:], axis=0)).max() < 0.2


def test_head_speed_is_bounded_and_does_not_jitter():
    rng = np.random.default_rng(1)
    tips = np.vstack([_circle(0.5, 0.0), _circle(0.5, 0.0) + [150.0, 0, 0], _circle(1.0, 20.0)])
    tips = tips + rng.normal(0.0, 1.0, tips.shape)  # a staircase's wobble of a unit either way
    aim = G.head_aim(tips, EYE, FPS)
    speed = np.linalg.norm(np.diff(aim, axis=0), axis=1) * FPS
    assert speed.max() <= G.MAX_HEAD_SPEED + 1e-6
    assert speed.max() > 0.5 * G.MAX_HEAD_SPEED  # the jump of 150 units does turn it fast
    assert np.abs(np.diff(aim[:10], axis=0)).max() < 1e-9  # the wobble alone never moves it


def test_free_arm_sways_a_little_and_never_freezes():
    tips = _circle(6.0, 30.0)
    sway = G.arm_sway(tips, 0.005, FPS)
    assert np.abs(sway).max() <= G.SWAY_LIMIT
    assert np.abs(sway).max() < 3.0
    assert np.ptp(sway[:, 0]) > 1.0  # breathing alone moves it by degrees
    still = G.arm_sway(np.zeros((144, 3)), 0.005, FPS)
    assert np.ptp(still[:, 0]) > 1.0  # a hand at rest: the arm still breathes
    assert np.abs(np.diff(sway, axis=0)).max() < 1.0  # no jerk from frame to frame


def test_free_arm_answers_the_hand():
    """A hand that jerks toward the board pushes the arm: the swing differs from breathing alone."""
    tips = np.zeros((96, 3))
    tips[24:, 2] = 100.0 * np.clip((np.arange(72) / 6.0), 0, 1)
    pushed = G.arm_sway(tips, 0.005, FPS)
    calm = G.arm_sway(np.zeros((96, 3)), 0.005, FPS)
    assert 0.05 < np.abs(pushed - calm).max() < 3.0


def test_key_frames_are_sparse():
    keys = G.key_frames(100, FPS)
    assert keys[0] == 0 and keys[-1] == 99 and np.all(np.diff(keys) <= FPS / G.KEYS_PER_SECOND)
    assert len(keys) <= 100 / FPS * G.KEYS_PER_SECOND + 2
    assert len(G.key_frames(300, 60.0)) == len(G.key_frames(120, 24.0))  # a few a second at any rate
    assert len(G.key_frames(0, FPS)) == 0


def test_per_frame_holds_outside_its_times():
    points = G.per_frame(np.array([2.0, 4.0]), np.array([[0.0, 0, 0], [2.0, 0, 0]]), 0, 6)
    assert np.allclose(points[:, 0], [0, 0, 0, 1, 2, 2, 2])
