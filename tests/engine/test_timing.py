"""armature_rl/motion/timing.py: the human timing of a path (power law pen down, minimum jerk pen up,
dwells at corners and landings) and the measures the benchmark applies to what Blender plays."""

from __future__ import annotations

import numpy as np
import pytest

from armature_rl.motion import timing as T
from armature_rl.common.errors import ArmatureRLError

FPS = 24.0


def zigzag(points: np.ndarray, amplitude: float = 0.4, seed: int = 0) -> np.ndarray:
    """A path as the grid draws it: the points with a sideways jitter at the grid's scale."""
    rng = np.random.default_rng(seed)
    return points + rng.uniform(-amplitude, amplitude, points.shape) * [1, 1, 0]


def ellipse(a: float = 40.0, b: float = 25.0, count: int = 700) -> np.ndarray:
    angle = np.linspace(0, 2 * np.pi, count)
    return np.column_stack([a * np.cos(angle), b * np.sin(angle), np.full(count, 63.0)])


def played(timed: T.Timed, hands: np.ndarray, per_frame: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """The tip sampled in time as a linear bake plays it: keys at each pose and at each hold's end."""
    times, index = [], []
    for pose, (frame, hold) in enumerate(zip(timed.frames, timed.holds)):
        times.append(frame), index.append(pose)
        if hold > 0:
            times.append(frame + hold), index.append(pose)
    times, index = np.array(times), np.array(index)
    samples = np.linspace(0, times[-1], int(times[-1] * per_frame) + 1)
    tip = np.column_stack([np.interp(samples, times, hands[index, k]) for k in range(3)])
    return samples, tip


def test_pen_down_speed_follows_the_two_thirds_power_law():
    hands = zigzag(ellipse())
    timed = T.human_frames(hands, None, speed=80.0, fps=FPS)
    speed, curvature, steady = T.sampled_motion(*played(timed, hands))
    fit = T.power_law_fit(speed, curvature, steady)
    assert -0.36 <= fit.exponent <= -0.30 and fit.r2 >= 0.7, fit
    # The same path at constant raw speed: far from the law.
    constant = T.Timed(T.arc_length(hands) / 80.0 * FPS, np.zeros(len(hands)), (), ())
    flat = T.power_law_fit(*T.sampled_motion(*played(constant, hands)))
    assert flat.exponent > -0.2 and flat.r2 < 0.5, flat


def test_a_pen_down_run_takes_its_raw_length_over_the_speed():
    hands = zigzag(ellipse())
    timed = T.human_frames(hands, None, speed=80.0, fps=FPS)
    assert timed.frames[0] == 0 and np.all(np.diff(timed.frames) > 0)
    assert timed.frames[-1] == pytest.approx(T.arc_length(hands)[-1] / 80.0 * FPS, rel=1e-3)
    assert not timed.corners and not timed.landings and not timed.holds.any()
    speed, _curvature, _steady = T.sampled_motion(*played(timed, hands))
    assert speed.max() <= 3 * speed.mean()


def test_a_reach_is_a_minimum_jerk_move():
    line = np.column_stack([np.linspace(0, 60, 80), np.linspace(0, 20, 80), np.full(80, 50.0)])
    hands = zigzag(line, 0.2)
    timed = T.human_frames(hands, None, speed=80.0, fps=FPS, reach=True)
    times, tip = played(timed, hands)
    speed, _curvature, _steady = T.sampled_motion(times, tip)
    assert T.minimum_jerk_r2(times, speed) >= 0.95
    assert speed[0] < 0.3 * speed.max() and speed[-1] < 0.3 * speed.max()  # from rest, to rest
    assert T.minimum_jerk_r2(times, np.full(len(times), speed.mean())) < 0.1  # a constant speed is not one


def test_the_pen_lands_and_rests_and_a_corner_rests():
    stroke1 = np.column_stack([np.linspace(0, 20, 40), np.zeros(40), np.full(40, 63.0)])
    corner = np.array([20.0, 0, 63.0]) + np.column_stack([np.zeros(40), np.linspace(0, 20, 40), np.full(40, 0.0)])
    lift = np.array([20.0, 20.0, 63.0]) + np.column_stack([np.linspace(0, -30, 30), np.zeros(30),
                                                            -8 * np.sin(np.linspace(0, np.pi, 30))])
    stroke2 = np.column_stack([np.linspace(-10, -10, 30), np.linspace(20, 0, 30), np.full(30, 63.0)])
    hands = np.vstack([stroke1, corner[1:], lift[1:], stroke2[1:]])
    pen = np.ones(len(hands), dtype=bool)
    up_first = len(stroke1) + len(corner) - 1  # the first pose after the last of stroke one's
    pen[up_first:up_first + len(lift) - 2] = False
    timed = T.human_frames(hands, pen, speed=80.0, fps=FPS)
    landing = up_first + len(lift) - 2
    assert timed.landings == (landing,) and timed.holds[landing] == pytest.approx(T.LANDING_DWELL * FPS)
    (corner_pose,) = timed.corners
    assert abs(corner_pose - (len(stroke1) - 1)) <= 2
    assert timed.holds[corner_pose] == pytest.approx(T.CORNER_DWELL * FPS)
    assert np.all(np.diff(timed.frames) > 0)
    rests = T.CORNER_DWELL * FPS + T.LANDING_DWELL * FPS
    constant = T.arc_length(hands)[-1] / 80.0 * FPS
    assert timed.frames[-1] >= constant + rests - 1e-6  # the pen-up move may be slower, never faster


def test_corners_are_sharp_turns_only():
    angle = np.linspace(0, 2 * np.pi, 600)
    circle = zigzag(np.column_stack([65 * np.cos(angle), 65 * np.sin(angle), np.full(600, 63.0)]))
    assert T.corners(circle) == []
    obtuse = np.vstack([np.column_stack([np.linspace(0, 20, 30), np.zeros(30)]),
                        np.column_stack([20 + np.linspace(0, 14, 30)[1:], np.linspace(0, 14, 30)[1:] * 0.5])])
    assert T.corners(np.column_stack([obtuse, np.zeros(len(obtuse))])) == []  # a 27 degree turn


def test_bad_input_is_refused_with_a_message():
    with pytest.raises(ArmatureRLError, match="positive"):
        T.human_frames(np.zeros((3, 3)), None, speed=0.0, fps=FPS)
    with pytest.raises(ArmatureRLError, match="flags"):
        T.human_frames(np.zeros((3, 3)), [True], speed=80.0, fps=FPS)
    still = T.human_frames(np.zeros((4, 3)), None, speed=80.0, fps=FPS)  # a path that never moves
    assert np.all(np.diff(still.frames) > 0)


@pytest.mark.parametrize("length", [0.3, 2.0, 8.5, 12.0])
def test_a_path_shorter_than_the_smoothing_kernel_is_timed(length):
    """A stroke or pen-up move under 9 units (the kernel's 3 sigma each side) is smoothed and timed:
    "i", "hi", a figure at 2 cm (issue 36, 1); the neighbours past its ends were sliced with a negative bound."""
    hands = np.column_stack([np.linspace(0, length, 5), np.zeros(5), np.full(5, 63.0)])
    path = T.smoothed_path(hands)
    assert path.raw[-1] == pytest.approx(length) and np.all(np.isfinite(path.points))
    assert path.points[:, 0].min() >= 0 and path.points[:, 0].max() <= length
    pen = [True, True, False, True, True]  # a short stroke, a short pen-up move, another stroke
    timed = T.human_frames(hands, pen, speed=80.0, fps=FPS)
    assert np.all(np.diff(timed.frames) > 0) and timed.landings == (3,)
    assert T.human_frames(hands, None, speed=80.0, fps=FPS).frames[-1] == pytest.approx(length / 80.0 * FPS)


def test_a_fast_hand_keeps_its_keys_apart_for_blender():
    """Blender merges keys under 0.01 frames apart (FCurve.update): at --speed 100000 every move took
    the least, 0.01 frames, keys merged and a stroke's played tip left the board (issue 36, 7)."""
    hands = zigzag(ellipse(count=300))
    timed = T.human_frames(hands, None, speed=100_000.0, fps=FPS)
    assert np.diff(timed.frames).min() > 0.01 * 1.5


def straight(length: float = 40.0, count: int = 161) -> np.ndarray:
    return np.column_stack([np.linspace(0, length, count), np.zeros(count), np.full(count, 63.0)])


def smoothed_speeds(hands: np.ndarray, frames: np.ndarray) -> np.ndarray:
    """Each move's progress along the smoothed path over its time in frames."""
    progress, _curvature = T.smoothed_path(hands).at(T.arc_length(hands))
    return np.diff(progress) / np.diff(frames)


def test_straight_runs_are_capped_at_the_speed_cap_times_the_mean():
    """Curvature 0 gives the law an unbounded speed: it is capped at SPEED_CAP times the time-mean speed
    of the run (equal steps of length), and the curved samples keep the law's ratios."""
    curvature = np.concatenate([np.zeros(50), np.full(50, 0.05), np.full(50, 0.4)])
    speed = T.power_law_speed(curvature)
    mean = len(speed) / np.sum(1.0 / speed)
    assert np.isfinite(speed).all()
    assert speed[:50] == pytest.approx(T.SPEED_CAP * mean, rel=1e-3)
    assert speed[60] / speed[120] == pytest.approx((0.05 / 0.4) ** T.EXPONENT)


def test_a_stroke_starts_and_ends_slow_and_runs_at_full_speed_between():
    """A straight stroke: its progress along the smoothed path (what the eye follows) from EASE_FLOOR of
    its speed at the first pose to full speed within EASE units, and back down at its end."""
    hands = straight()
    speeds = smoothed_speeds(hands, T.human_frames(hands, None, speed=80.0, fps=FPS).frames)
    middle = np.median(speeds[60:100])
    assert speeds[0] < 0.6 * middle and speeds[-1] < 0.6 * middle
    assert speeds[0] > 0.45 * middle and speeds[-1] > 0.45 * middle
    assert np.allclose(speeds[30:130], middle, rtol=0.02)


def test_a_corner_is_the_pose_where_the_turn_is_sharpest():
    """An L of poses 0.1 units apart: the corner found is the bend's own pose, not the first pose of
    the turn (the turn exceeds CORNER_DEGREES over several units before the bend)."""
    leg = np.linspace(0, 20, 201)
    hands = np.vstack([np.column_stack([leg, np.zeros(201), np.full(201, 63.0)]),
                       np.column_stack([np.full(200, 20.0), leg[1:], np.full(200, 63.0)])])
    (found,) = T.corners(hands)
    assert abs(found - 200) <= 3


def writing_with_a_lift(settings: T.HumanTiming) -> tuple[np.ndarray, np.ndarray, T.Timed, slice]:
    """Two zigzag strokes (the grid's jitter: the smoothed path is shorter than the raw one) and a
    straight pen-up move between them; the pen-up move's poses."""
    first = zigzag(straight(30.0, 120), 0.6, seed=1)
    lift = np.column_stack([np.linspace(30, 90, 60), np.zeros(60), np.full(60, 63.0)])
    second = zigzag(straight(30.0, 120) + [90.0, 0, 0], 0.6, seed=2)
    hands = np.vstack([first, lift[1:-1], second])
    pen = np.ones(len(hands), dtype=bool)
    pen[len(first):len(first) + len(lift) - 2] = False
    timed = T.human_frames(hands, pen, speed=80.0, fps=FPS, settings=settings)
    return hands, pen, timed, slice(len(first) - 1, len(first) + len(lift) - 2)


def test_a_pen_up_move_peaks_at_pen_up_peak_times_the_writings_mean_speed():
    """A long straight lift at the raw hand speed would peak at 1.875 times it, far above the zigzag
    writing's mean speed along its smoothed path: it is slowed to peak at PEN_UP_PEAK times that mean."""
    hands, pen, timed, up = writing_with_a_lift(T.HumanTiming(corner_dwell=0.0, landing_dwell=0.0))
    down = pen[:-1] & pen[1:]
    frames = timed.frames
    written, elapsed = 0.0, 0.0
    for stroke in (slice(0, up.start + 1), slice(up.stop, len(hands))):
        progress, _curvature = T.smoothed_path(hands[stroke]).at(T.arc_length(hands[stroke]))
        written += progress[-1]
        elapsed += frames[stroke][-1] - frames[stroke][0]
    assert down[:up.start].all() and not down[up.start:up.stop].any()
    writing_mean = written / elapsed
    peak = smoothed_speeds(hands[up.start:up.stop + 1], frames[up.start:up.stop + 1]).max()
    assert 0.9 * T.PEN_UP_PEAK * writing_mean <= peak <= 1.02 * T.PEN_UP_PEAK * writing_mean
    raw = T.arc_length(hands[up.start:up.stop + 1])[-1]
    assert frames[up.stop] - frames[up.start] > 1.05 * raw / 80.0 * FPS  # slower than the raw speed's time


def test_a_rest_comes_after_the_pose_it_rests_at():
    """The landing's dwell is spent at the landing pose: the next pose comes a move plus the dwell later,
    and the pose before the landing is reached without waiting."""
    hands, _pen, timed, up = writing_with_a_lift(T.HumanTiming(corner_dwell=0.0))
    landing = up.stop
    assert timed.landings == (landing,)
    hold = T.LANDING_DWELL * FPS
    assert timed.frames[landing + 1] - timed.frames[landing] > hold
    plain = T.human_frames(hands, _pen, speed=80.0, fps=FPS, settings=T.HumanTiming(corner_dwell=0.0, landing_dwell=0.0))
    np.testing.assert_allclose(timed.frames[:landing + 1], plain.frames[:landing + 1])
    np.testing.assert_allclose(timed.frames[landing + 1:], plain.frames[landing + 1:] + hold)


def test_a_rest_is_not_steady_motion():
    """Samples within half a window of a dwell average moving and resting: not steady; far from it they are."""
    hands, _pen, timed, up = writing_with_a_lift(T.HumanTiming(corner_dwell=0.0))
    times, tip = played(timed, hands)
    _speed, _curvature, steady = T.sampled_motion(times, tip)
    rest = timed.frames[up.stop]
    assert not steady[np.abs(times - (rest + 0.5 * timed.holds[up.stop])) < 0.5].any()
    assert steady[np.abs(times - rest) > 3].mean() > 0.9


def test_the_power_law_fit_leaves_out_curvatures_below_the_least():
    curvature = np.geomspace(1e-4, 1.0, 200)
    speed = np.where(curvature >= 0.01, curvature ** (-1 / 3), 30.0)  # a straight run's capped speed below
    fit = T.power_law_fit(speed, curvature, least_curvature=0.01)
    assert fit.exponent == pytest.approx(-1 / 3) and fit.r2 == pytest.approx(1.0)
    assert fit.samples == int((curvature >= 0.01).sum()) and fit.left_out == int((curvature < 0.01).sum())
    every = T.power_law_fit(speed, curvature)  # the straight run's samples too: not the law
    assert every.samples == 200 and abs(every.exponent + 1 / 3) > 0.05


def test_the_minimum_jerk_model_has_the_moves_own_length():
    """The model is the minimum-jerk profile of the same length (the area under the speed) and duration:
    one noisy sample among 401 barely changes it, and a profile of another shape fits it badly."""
    times = np.linspace(0.0, 20.0, 401)
    profile = 3.0 * T.minimum_jerk_speed(times / 20.0)
    assert T.minimum_jerk_r2(times, profile) == pytest.approx(1.0)
    spiked = profile.copy()
    spiked[100] += 4 * profile.max()
    assert T.minimum_jerk_r2(times, spiked) > 0.5
    assert T.minimum_jerk_r2(times, np.sqrt(profile)) < T.minimum_jerk_r2(times, profile) - 0.1
