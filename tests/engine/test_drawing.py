"""The chalk's metrics on hand-made paths whose answers are known."""

import numpy as np
import pytest

from armature_rl.drawing.chalk import contact_runs, distances_to_segments, drawing_metrics, interpolated_poses, pen_mask

BOARD = 63.0


def line_path(offsets_z, y=0.0):
    """A hand path along x from 0 to 10 on the line y, at board_z + offset per point."""
    xs = np.linspace(0.0, 10.0, len(offsets_z))
    return np.column_stack([xs, np.full(len(xs), y), BOARD + np.asarray(offsets_z, dtype=float)])


def test_a_path_on_the_figure_in_contact_scores_zero():
    ideal = np.array([[0.0, 0.0], [10.0, 0.0]])
    m = drawing_metrics(line_path(np.zeros(21)), ideal, BOARD)
    assert m["path_to_figure_max"] == pytest.approx(0.0, abs=1e-9)
    assert m["figure_to_path_max"] == pytest.approx(0.0, abs=1e-9)
    assert m["contact_share"] == 1.0 and m["deepest"] == 0.0


def test_an_offset_path_is_measured_in_the_board_plane():
    ideal = np.array([[0.0, 0.0], [10.0, 0.0]])
    m = drawing_metrics(line_path(np.zeros(11), y=1.5), ideal, BOARD)
    assert m["path_to_figure_max"] == pytest.approx(1.5)
    assert m["path_to_figure_mean"] == pytest.approx(1.5)
    assert m["figure_to_path_max"] == pytest.approx(1.5)


def test_a_path_that_stops_short_is_caught_by_figure_to_path():
    ideal = np.array([[0.0, 0.0], [20.0, 0.0]])
    m = drawing_metrics(line_path(np.zeros(11)), ideal, BOARD)  # draws 0..10 of 0..20
    assert m["path_to_figure_max"] == pytest.approx(0.0, abs=1e-9)
    assert m["figure_to_path_max"] == pytest.approx(10.0)


def test_contact_share_penetration_and_air():
    # 10 points: 4 in contact (|dz| <= 1), 3 pressed 2.5 into the board, 3 in the air 4 in front.
    offsets = [0, 0.5, -0.9, 1.0, 2.5, 2.5, 2.5, -4, -4, -4]
    m = drawing_metrics(line_path(offsets), np.array([[0.0, 0.0], [10.0, 0.0]]), BOARD)
    assert m["contact_share"] == pytest.approx(0.4)
    assert m["deepest"] == pytest.approx(2.5)
    assert m["farthest_off_board"] == pytest.approx(4.0)
    assert pen_mask(line_path(offsets), BOARD).tolist() == [True] * 4 + [False] * 6


def test_no_contact_gives_no_path_metrics():
    m = drawing_metrics(line_path([-5.0] * 5), np.array([[0.0, 0.0], [10.0, 0.0]]), BOARD)
    assert m["path_to_figure_max"] is None and m["figure_to_path_max"] is None and m["contact_share"] == 0.0


def test_pen_up_gaps_do_not_count_as_chalk_for_figure_to_path():
    # In contact at both ends, in the air in the middle: the middle of the figure is not drawn.
    offsets = [0] * 4 + [-5] * 3 + [0] * 4
    m = drawing_metrics(line_path(offsets), np.array([[0.0, 0.0], [10.0, 0.0]]), BOARD)
    assert m["figure_to_path_max"] == pytest.approx(2.0, abs=0.2)


def test_helpers():
    poses = np.array([[0.0, 0.0], [10.0, 20.0]])
    inner = interpolated_poses(poses, 4)
    assert inner.tolist() == [[0, 0], [2.5, 5], [5, 10], [7.5, 15], [10, 20]]
    d = distances_to_segments(np.array([[5.0, 3.0], [-4.0, 0.0]]), np.array([[0.0, 0.0]]), np.array([[10.0, 0.0]]))
    assert d.tolist() == pytest.approx([3.0, 4.0])
    assert contact_runs([False, True, True, False, True]) == [(1, 2), (4, 4)]
    assert contact_runs([False, False]) == []


def test_distances_near_a_dense_path_are_brute_forces_in_any_runs(monkeypatch):
    # A path filled at a fraction of a unit (a reference path's hands): hundreds of segments per
    # cell, measured in runs of pairs; the runs are made tiny here so a point's pairs straddle them.
    from armature_rl.drawing import chalk as drawing
    rng = np.random.default_rng(4)
    path = np.cumsum(rng.normal(scale=0.05, size=(2000, 3)), axis=0)
    points = path[rng.integers(0, len(path), 500)] + rng.normal(scale=1.0, size=(500, 3))
    brute = drawing._brute_distances(points, path[:-1], path[1:], 1 << 16)
    whole = distances_to_segments(points, path[:-1], path[1:])
    np.testing.assert_allclose(whole, brute, rtol=0, atol=1e-12)  # brute force rounds otherwise
    monkeypatch.setattr(drawing, "PAIRS_PER_RUN", 7)
    assert np.array_equal(distances_to_segments(points, path[:-1], path[1:]), whole)
