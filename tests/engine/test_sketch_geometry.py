"""A sketch's geometry (`sketch_geometry`): projection along the board's normal, the edge-on refusal,
Ramer-Douglas-Peucker, cuts at sharp turns (a closed stroke still ends where it starts) and the
stroke order that shortens the pen-up travel."""

import math

import numpy as np
import pytest

from armature_rl.common.errors import ArmatureRLError
from armature_rl.writing.sketch_geometry import (Stroke, check_facing, closed_stroke, ordered, project, resampled,
                                                 simplify, split_sharp, travel, turns)


def circle(count=200, radius=10.0):
    t = np.linspace(0, 2 * math.pi, count, endpoint=False)
    return np.column_stack([radius * np.cos(t), radius * np.sin(t)])


def test_projection_drops_the_normal_and_reads_u_as_minus_x():
    points = np.array([[3.0, 4.0, 63.0], [-1.0, 2.0, 10.0]])
    np.testing.assert_allclose(project(points), [[-3.0, 4.0], [1.0, 2.0]])


def test_a_drawing_facing_the_board_or_tilted_is_accepted():
    flat = np.column_stack([circle(), np.full(200, 63.0)])
    check_facing([flat])
    tilt = math.radians(60)
    tilted = flat.copy()
    tilted[:, 2] = 63.0 + flat[:, 1] * math.sin(tilt)
    tilted[:, 1] = flat[:, 1] * math.cos(tilt)
    check_facing([tilted])


def test_an_edge_on_drawing_is_refused():
    ring = circle()
    edge_on = np.column_stack([ring[:, 0], np.zeros(len(ring)), 63.0 + ring[:, 1]])  # in the x-z plane
    with pytest.raises(ArmatureRLError, match="edge-on to the board.*turn it to face the board"):
        check_facing([edge_on])
    line_along_normal = np.column_stack([np.zeros(10), np.zeros(10), np.linspace(50, 70, 10)])
    with pytest.raises(ArmatureRLError, match="edge-on"):
        check_facing([line_along_normal])


def test_simplify_keeps_every_point_within_the_tolerance_and_the_ends():
    ring = circle(2000)
    for tolerance in (0.05, 0.5):
        kept = simplify(ring, tolerance)
        assert 3 < len(kept) < len(ring)
        np.testing.assert_array_equal(kept[[0, -1]], ring[[0, -1]])
        chords = [(a, b) for a, b in zip(kept[:-1], kept[1:])]
        worst = max(min(_to_segment(p, a, b) for a, b in chords) for p in ring[::7])
        assert worst <= tolerance + 1e-9
    assert len(simplify(ring, 0.5)) < len(simplify(ring, 0.05))


def _to_segment(p, a, b):
    t = np.clip((p - a) @ (b - a) / ((b - a) @ (b - a)), 0, 1)
    return float(np.linalg.norm(p - (a + t * (b - a))))


def test_a_straight_line_simplifies_to_its_ends():
    line = np.column_stack([np.linspace(0, 10, 50), np.linspace(0, 5, 50)])
    np.testing.assert_allclose(simplify(line, 0.01), line[[0, -1]])


def test_a_closed_stroke_ends_where_it_starts_through_simplify():
    stroke = closed_stroke(circle(), True)
    assert stroke.closed and np.allclose(stroke.points[0], stroke.points[-1])
    kept = simplify(stroke.points, 0.2)
    assert np.allclose(kept[0], kept[-1]) and len(kept) > 4


def test_turns_and_a_cut_at_a_reversal_only():
    vee = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]])  # a 90 degree turn
    assert turns(vee, False)[1] == pytest.approx(90.0)
    assert len(split_sharp(Stroke(vee, False), 150.0)) == 1
    back = np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 0.5], [0.0, 5.0]])  # turns back at (10, 0)
    pieces = split_sharp(Stroke(back, False), 150.0)
    assert len(pieces) == 2
    np.testing.assert_allclose(pieces[0].points[-1], pieces[1].points[0])
    np.testing.assert_allclose(np.vstack([pieces[0].points, pieces[1].points[1:]]), back)


def test_a_closed_stroke_cut_at_its_cusp_starts_and_ends_there():
    # A narrow drop: a closed loop whose only sharp turn (169 degrees) is at (0, 10), mid-list.
    drop = np.array([[0.0, -3.0], [-1.0, 0.0], [0.0, 10.0], [1.0, 0.0]])
    stroke = closed_stroke(drop, True)
    pieces = split_sharp(stroke, 150.0)
    assert len(pieces) == 1
    np.testing.assert_allclose(pieces[0].points[0], [0.0, 10.0], atol=1e-9)
    np.testing.assert_allclose(pieces[0].points[-1], [0.0, 10.0], atol=1e-9)


def test_order_shortens_the_travel_and_reverses_strokes_to_do_it():
    # Ten short strokes along a line, shuffled and half reversed: drawn in order, end to start.
    rng = np.random.default_rng(3)
    pieces = [np.array([[3.0 * k, 0.0], [3.0 * k + 2.0, 0.0]]) for k in range(10)]
    shuffled = [Stroke(p[::-1] if rng.random() < 0.5 else p, False) for p in rng.permutation(pieces)]
    order = ordered(shuffled, (0.0, 0.0))
    assert travel(order) == pytest.approx(9.0)
    assert travel(order) < travel(shuffled)
    assert sorted(map(lambda s: s.points.tolist(), order)) == sorted(p.tolist() for p in pieces)


def test_two_opt_improves_on_nearest_neighbour():
    # Nearest neighbour from the left takes the near stroke up top first, then must come back.
    strokes = [Stroke(np.array([[0.0, 0.0], [1.0, 0.0]]), False), Stroke(np.array([[2.0, 1.0], [2.0, 1.1]]), False),
               Stroke(np.array([[3.0, 0.0], [10.0, 0.0]]), False), Stroke(np.array([[2.5, 5.0], [2.6, 5.0]]), False)]
    order = ordered(strokes, (0.0, 0.0))
    nearest_only = [strokes[0], strokes[1], strokes[2], Stroke(strokes[3].points, False)]
    assert travel(order) <= travel(nearest_only) + 1e-9


def test_a_closed_stroke_is_entered_at_its_point_nearest_the_pen():
    ring = closed_stroke(circle(8), True)
    first = Stroke(np.array([[-30.0, 0.0], [-10.5, 0.0]]), False)
    order = ordered([ring, first], (-30.0, 0.0))
    assert order[0] is first
    np.testing.assert_allclose(order[1].points[0], [-10.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(order[1].points[-1], order[1].points[0])


def test_resampled_keeps_the_corners_and_the_spacing():
    square = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 4.0]])
    dense = resampled(square, 0.3)
    assert (np.linalg.norm(np.diff(dense, axis=0), axis=1) <= 0.3 + 1e-9).all()
    for corner in square:
        assert np.isclose(np.linalg.norm(dense - corner, axis=1).min(), 0.0)
