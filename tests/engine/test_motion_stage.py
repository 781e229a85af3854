"""armature_rl/motion (the motion stage): trajectory, pacing, strokes, bezier_keys, played, stage.

The played motion of a learned text: the tip on the ideal strokes and the board pen down, clear of it
pen up, timed smoothly, reproduced by sparse Bezier keys evaluated as Blender plays them."""

from __future__ import annotations

import numpy as np
import pytest

from armature_rl.common.errors import ArmatureRLError
from armature_rl.motion import bezier_keys as B
from armature_rl.motion import pacing as P
from armature_rl.motion.played import played_metrics, stutter, zigzag
from armature_rl.motion.stage import play_motion
from armature_rl.motion.trajectory import pen_runs, smooth_trajectory
from armature_rl.writing.text_record import writing_record

FPS = 24.0


@pytest.fixture(scope="module")
def hi_record(hi_written):
    return writing_record(hi_written[0])


def _strokes(record: dict) -> list:
    return [np.asarray(s, dtype=float) for letter in record["letters"] for s in letter["strokes"]]


@pytest.fixture(scope="module")
def hi_played(fine_rig, hi_record):
    return play_motion(fine_rig, np.asarray(hi_record["poses"]), hi_record["pen"], _strokes(hi_record), 80.0, FPS)


def test_bezier_evaluation_is_the_hermite_curve_of_aligned_thirds_and_corrects_long_handles():
    frames, values, slopes = np.array([0.0, 4.0, 10.0]), np.array([1.0, 3.0, -2.0]), np.array([0.5, 0.0, -1.0])
    keys = B.aligned_keys(frames, values, slopes)
    at = np.linspace(0.0, 10.0, 41)
    angles, slope_rows = np.zeros((11, 1)), np.zeros((11, 1))
    angles[[0, 4, 10], 0], slope_rows[[0, 4, 10], 0] = values, slopes
    hermite = np.concatenate([B._hermite(angles, slope_rows, 0, 4)[:-1], B._hermite(angles, slope_rows, 4, 10)])
    assert np.allclose(B.evaluate(keys, np.arange(11.0)), hermite[:, 0], atol=1e-9)
    assert B.evaluate(keys, np.array([-5.0]))[0] == 1.0 and B.evaluate(keys, np.array([50.0]))[0] == -2.0
    # An animator's handles reaching past each other: Blender shortens both, the curve stays a function.
    edited = B.BezierKeys(frames[:2], values[:2], np.array([[-1.0, 1.0], [-4.0, 9.0]]),
                          np.array([[8.0, 9.0], [5.0, 3.0]]))
    played = B.evaluate(edited, at[at <= 4.0])
    assert np.all(np.isfinite(played)) and played[0] == 1.0 and played[-1] == pytest.approx(3.0)
    assert played.max() > 3.0  # the handles pull the curve above both keys


def test_a_corner_rests_on_a_frame_and_the_speed_ramps_evenly():
    leg = np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 100.0]])
    points = np.concatenate([np.linspace(leg[0], leg[1], 401), np.linspace(leg[1], leg[2], 401)[1:]])
    which, frames, breaks = P.stroke_frames(points, 80.0, FPS)
    assert list(P.law_curvature(points)[0]) == [0, 400, 800]
    at_corner = frames[which == 400]
    assert len(at_corner) == 2 and np.allclose(at_corner, np.round(at_corner))  # reached on a frame, rests one
    assert np.isin(np.round(at_corner), breaks).all() and np.allclose(breaks, np.round(breaks))  # keys belong there
    whole = np.arange(int(frames[-1]) + 1)
    tip = np.column_stack([np.interp(whole, frames, points[which, k]) for k in range(2)] + [np.zeros(len(whole))])
    assert stutter(tip, np.ones(len(whole), dtype=bool)) <= 0.05
    speed = np.linalg.norm(np.diff(tip, axis=0), axis=1)
    assert speed.max() <= P.SPEED_CAP * 80.0 / FPS + 1e-9 and speed[0] == speed[-1] == 0.0  # from rest, to rest
    assert np.sum(speed == 0) >= 3  # and rests at the corner


def test_the_law_is_slower_in_a_tight_curve_than_on_a_wide_one():
    angle = np.linspace(0, np.pi, 200)
    circle = np.column_stack([np.cos(angle), np.sin(angle)])
    tight, wide = 5 * circle, 40 * circle
    gain = P.law_gain([P.law_curvature(tight)[1], P.law_curvature(wide)[1]], 80.0)
    seconds = [P.stroke_frames(curve, 80.0, FPS, gain)[1][-1] / FPS for curve in (tight, wide)]
    speeds = [np.pi * r / s for r, s in zip((5, 40), seconds)]
    assert speeds[1] / speeds[0] > 1.5  # the law's 8 ** (1/3) = 2 on the curves, the same rests at the ends


def test_a_pen_up_move_leaves_and_meets_the_board_along_its_normal():
    start, end = np.array([0.0, 0.0, 63.0]), np.array([25.0, -10.0, 63.0])
    points, seconds = P.pen_up_path(start, end, 63.0, 8.0, 80.0, 0.5)
    assert np.allclose(points[0], start) and np.allclose(points[-1], end) and np.all(np.diff(seconds) > 0)
    near = 63.0 - points[:, 2] <= 1.0  # within the contact distance: straight above an end
    planar = np.minimum(*(np.linalg.norm(points[:, :2] - point[:2], axis=1) for point in (start, end)))
    assert near.any() and planar[near].max() < 1e-9 and (63.0 - points[:, 2]).max() == pytest.approx(8.0)


def test_pen_runs_split_strokes_taps_and_moves():
    assert pen_runs(None, 4) == [(0, 3, True)]
    assert pen_runs([1, 1, 0, 0, 1, 0, 1, 1], 8) == [(0, 1, True), (1, 4, False), (4, 4, True), (4, 6, False),
                                                     (6, 7, True)]
    assert pen_runs([1, 0, 0, 1, 1], 5) == [(0, 3, False), (3, 4, True)]  # where the hand starts is no tap
    with pytest.raises(ArmatureRLError, match="flags for"):
        pen_runs([True], 3)


def test_hi_as_played_is_smooth_in_contact_and_on_its_strokes(fine_rig, hi_record, hi_played):
    played = hi_played
    m = played.metrics
    assert played.contact.kept and not played.contact.lost
    assert m.zigzag <= 1.04 and m.stutter <= 0.05 and m.within_1mm >= 0.95  # issue 34's targets
    assert m.chalk_to_strokes <= 0.6 and m.strokes_to_chalk <= 0.6
    # No chalk between strokes: the tip touches with the pen up only straight above a stroke's end
    # as it lifts or lands (the pen is up there, so no chalk is drawn).
    assert m.pen_up_touch_from_strokes <= 0.1
    # Sparse: a few keys a second, far fewer than the frames (the learned path keys about 34).
    assert m.keys_per_second <= 8 and len(played.key_frames) < 0.4 * len(played.frames)
    # The keys reproduce the trajectory: the tip as played within a quarter unit of it.
    gap = fine_rig.forward_kinematics(played.angles) - fine_rig.forward_kinematics(played.smooth)
    assert np.abs(gap[played.pen]).max() <= 0.26
    # The learned run's own measures, for scale: the staircase zigzags and is off the strokes by a unit.
    learned = fine_rig.forward_kinematics(np.asarray(hi_record["poses"]))
    assert zigzag(learned, np.abs(learned[:, 2] - 63.0) <= 1.0) > m.zigzag


def test_the_stage_reports_contact_it_cannot_keep(fine_rig, hi_record):
    far = [np.asarray(s, dtype=float)[:, :2] + [0.0, -200.0] for s in _strokes(hi_record)]
    path = smooth_trajectory(fine_rig, np.asarray(hi_record["poses"]), hi_record["pen"], far, 80.0, FPS)
    assert not path.contact.kept and path.contact.lost and path.contact.worst > 50
    first = path.contact.lost[0]
    assert 0 <= first.first_frame <= first.last_frame <= path.frames[-1] and first.worst > 50


def test_the_stage_refuses_a_rig_without_a_board_and_bad_timing(fine_rig, hi_record):
    from dataclasses import replace
    poses, pen, strokes = np.asarray(hi_record["poses"]), hi_record["pen"], _strokes(hi_record)
    with pytest.raises(ArmatureRLError, match="no board"):
        smooth_trajectory(replace(fine_rig, board_z=None), poses, pen, strokes, 80.0, FPS)
    with pytest.raises(ArmatureRLError, match="must be positive"):
        smooth_trajectory(fine_rig, poses, pen, strokes, 0.0, FPS)


def test_played_metrics_of_a_zigzag_are_worse():
    line = np.column_stack([np.linspace(0, 40, 60), np.zeros(60), np.full(60, 63.0)])
    jagged = line + np.column_stack([np.zeros(60), 0.6 * (-1) ** np.arange(60), np.zeros(60)])
    down = np.ones(60, dtype=bool)
    smooth, rough = (played_metrics(t, down, [line[[0, -1], :2]], 63.0, 0.005, 1.0, FPS) for t in (line, jagged))
    assert smooth.zigzag == pytest.approx(1.0, abs=1e-3) and rough.zigzag > 1.04
    assert smooth.stutter == pytest.approx(0.0, abs=1e-9) and smooth.within_1mm == 1.0
    assert rough.chalk_to_strokes == pytest.approx(0.6, abs=1e-6)


def test_a_reach_is_one_move_clear_of_the_board(fine_rig, hi_record):
    poses = np.asarray(hi_record["poses"])[:40]
    played = play_motion(fine_rig, poses, [False] * len(poses), [], 80.0, FPS)
    tip = fine_rig.forward_kinematics(played.angles)
    ends = fine_rig.forward_kinematics(poses[[0, -1]])
    assert not played.pen.any() and np.allclose(tip[[0, -1]], ends, atol=0.3)
    assert played.metrics.within_1mm is None and played.metrics.chalk_to_strokes is None
    with pytest.raises(ArmatureRLError, match="needs the ideal strokes"):
        play_motion(fine_rig, poses, None, [], 80.0, FPS)


def test_a_chain_rig_plays_the_same_motion_through_its_own_kinematics(fine_rig, hi_record, hi_played):
    from armature_rl.core.rig_file import rig_from_dict

    from .test_chain import dh_as_chain
    chain = rig_from_dict(dh_as_chain(fine_rig))
    played = play_motion(chain, np.asarray(hi_record["poses"]), hi_record["pen"], _strokes(hi_record), 80.0, FPS)
    assert played.contact.kept and played.metrics.zigzag <= 1.04
    assert np.allclose(played.smooth, hi_played.smooth, atol=1e-3)  # the same arm, bones instead of DH rows
    # This chain's unit is a metre (arm4's is 5 mm): its keys hold the tip within a millimetre's share of it.
    tip = chain.forward_kinematics(played.angles)
    assert chain.unit == 1.0 and np.mean(np.abs(tip[played.pen, 2] - 63.0) <= 0.2) >= 0.95
