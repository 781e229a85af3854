"""A sketch drawn as a text is written (`writing.sketch`): placed (kept, or fitted to the reach, with a
note when not asked), simplified and ordered; bad drawings refused in one message; and learned into a
record of figure kind "sketch" whose chalk follows the strokes."""

import json
import math

import numpy as np
import pytest

from armature_rl.common.errors import ArmatureRLError
from armature_rl.files.record_checks import validate_record
from armature_rl.files.records import FigureRecord
from armature_rl.writing.sketch import (MAX_STROKES, SKETCH_CHAR, SketchOptions, draw_sketch, load_strokes,
                                        plan_sketch, strokes_from_data)
from armature_rl.writing.text_record import writing_record


def ring(count, radius, centre=(0.0, -30.0)):
    t = np.linspace(0, 2 * math.pi, count, endpoint=False)
    return np.column_stack([centre[0] + radius * np.cos(t), centre[1] + radius * np.sin(t)])


def on_board(uv, board_z=63.0):
    """Board points (u, v) as thesis points on the board."""
    return np.column_stack([-uv[:, 0], uv[:, 1], np.full(len(uv), board_z)])


def test_a_drawing_within_reach_is_kept_where_it_is(arm4):
    layout = plan_sketch(arm4, "ring", [(on_board(ring(300, 15)), True)])
    assert not layout.fitted and layout.note == "" and layout.scale == 1.0
    (letter,) = layout.letters
    assert letter.char == SKETCH_CHAR and layout.closed == (True,)
    u0, v0, u1, v1 = layout.bounds()
    assert (u0, v0, u1, v1) == pytest.approx((-15, -45, 15, -15), abs=0.3)
    # Simplified to the tolerance, then sampled densely for the learning and the metrics.
    points = letter.strokes_uv[0]
    assert (np.linalg.norm(np.diff(points, axis=0), axis=1) <= 0.25 + 1e-9).all()
    assert np.abs(np.linalg.norm(points - [0, -30], axis=1) - 15).max() <= SketchOptions().simplify + 1e-6
    np.testing.assert_allclose(letter.strokes[0][:, 2], 63.0)


def test_strokes_off_the_board_are_projected_along_its_normal(arm4):
    flat = plan_sketch(arm4, "ring", [(on_board(ring(100, 10)), True)])
    lifted = plan_sketch(arm4, "ring", [(on_board(ring(100, 10), board_z=20.0), True)])
    np.testing.assert_allclose(lifted.letters[0].strokes_uv[0], flat.letters[0].strokes_uv[0])


def test_out_of_reach_is_fitted_by_default_and_says_so(arm4):
    far = ring(200, 40, centre=(400.0, 0.0))
    layout = plan_sketch(arm4, "far", [(far, True)])
    assert layout.fitted and "beyond the arm's reach: fitted to the reach" in layout.note
    width, tall = layout.size()
    assert max(width, tall) == pytest.approx(SketchOptions().fit_size, abs=0.5)
    u0, v0, u1, v1 = layout.bounds()
    assert ((u0 + u1) / 2, (v0 + v1) / 2) == pytest.approx((0.0, -30.0), abs=0.5)


def test_kept_as_drawn_out_of_reach_is_refused(arm4):
    with pytest.raises(ArmatureRLError, match=r"'far' as drawn has \d+ points up to .* beyond the arm's reach: "
                                              r"move it within reach or fit it"):
        plan_sketch(arm4, "far", [(ring(200, 40, centre=(400.0, 0.0)), True)], SketchOptions(fit="keep"))


def test_fitted_to_the_reach_shrinks_to_what_the_arm_reaches(arm4):
    big = plan_sketch(arm4, "big", [(ring(200, 10), True)], SketchOptions(fit="reach", fit_size=600.0))
    assert big.fitted and "does not fit there" in big.note
    width, _ = big.size()
    assert 150 < width < 600  # arm4 reaches about 125 from the shoulder on its board
    reach = np.linalg.norm(big.points(), axis=1)
    assert reach.max() <= 140.0 + 1.0
    small = plan_sketch(arm4, "small", [(ring(200, 10), True)], SketchOptions(fit="reach", fit_size=30.0))
    assert small.size()[0] == pytest.approx(30.0, abs=0.1) and small.note == ""


def test_the_order_shortens_the_pen_up_travel(arm4):
    rows = [np.array([[u, -30.0], [u, -20.0]]) for u in (-20.0, 20.0, -10.0, 10.0, 0.0)]
    layout = plan_sketch(arm4, "bars", [(r, False) for r in rows])
    assert len(layout.letters) == 5
    starts = [letter.strokes_uv[0][0][0] for letter in layout.letters]
    assert starts == sorted(starts)  # left to right
    assert layout.travel() < 4 * 10 + 4 * math.hypot(10, 10)  # an up-and-down zigzag, not back and forth


@pytest.mark.parametrize("sources, message", [
    ([], "the drawing is empty: it has no strokes"),
    ([(np.zeros((0, 3)), False)], "the drawing is empty"),
    ([(np.array([[1.0, 2.0, 63.0], [1.0, 2.0, 63.0]]), False)], "the drawing is empty: no stroke has two"),
])
def test_an_empty_drawing_is_refused(arm4, sources, message):
    with pytest.raises(ArmatureRLError, match=message):
        plan_sketch(arm4, "empty", sources)


def test_an_edge_on_drawing_is_refused(arm4):
    circle = ring(100, 10, centre=(0.0, 0.0))
    edge_on = np.column_stack([circle[:, 0], np.full(100, -30.0), 63.0 + circle[:, 1]])
    with pytest.raises(ArmatureRLError, match="edge-on to the board"):
        plan_sketch(arm4, "edge", [(edge_on, True)])


def test_ten_thousand_points_are_simplified_not_refused(arm4):
    dense = ring(10_000, 20)
    layout = plan_sketch(arm4, "dense", [(dense, True)])
    assert len(layout.letters) == 1
    assert layout.letters[0].strokes_uv[0].shape[0] < 1000


def test_too_many_strokes_are_refused(arm4):
    dots = [(np.array([[u, -30.0], [u + 0.5, -30.0]]), False) for u in np.linspace(-40, 40, MAX_STROKES + 1)]
    with pytest.raises(ArmatureRLError, match=f"has {MAX_STROKES + 1} strokes after simplifying; at most"):
        plan_sketch(arm4, "dots", dots)


@pytest.mark.parametrize("data, message", [
    ([], 'must be an object with a list "strokes"'),
    ({"strokes": [{"points": [[1, 2, 3], [4, 5]]}]}, r'stroke 1 must have "points"'),
    ({"strokes": [{"points": [[1, 2], [3, "x"]]}]}, r'stroke 1 must have "points"'),
    ({"strokes": [{"points": [[1, 2], [3, 4]], "closed": "yes"}]}, '"closed" must be true or false'),
    ({"name": "", "strokes": []}, '"name" must be a non-empty text'),
])
def test_a_bad_strokes_document_is_refused(data, message):
    with pytest.raises(ArmatureRLError, match=message):
        strokes_from_data(data)


def test_strokes_file_round_trip(tmp_path):
    path = tmp_path / "s.json"
    path.write_text(json.dumps({"name": "two", "strokes": [[[0, 0], [1, 1]], {"points": [[0, 0, 1], [2, 2, 1]],
                                                                              "closed": True}]}))
    name, strokes = load_strokes(str(path))
    assert name == "two" and [s[1] for s in strokes] == [False, True] and strokes[1][0].shape == (2, 3)


@pytest.fixture(scope="module")
def drawn(fine_world, fine_params):
    """A square and its diagonal, learned with the fine preset (a few seconds)."""
    square = np.array([[-8.0, -38.0], [8.0, -38.0], [8.0, -22.0], [-8.0, -22.0]])
    diagonal = np.array([[-8.0, -38.0], [8.0, -22.0]])
    layout = plan_sketch(fine_world.rig, "box", [(square, True), (diagonal, False)])
    seen = []  # (the job's started list, its current figure) at each progress call
    result = draw_sketch(fine_world, layout, fine_params, progress=lambda job: seen.append(
        (list(job.started), job.current_figure)))
    return layout, writing_record(result), seen


def test_a_sketch_is_learned_into_a_record_of_kind_sketch(drawn):
    layout, record, _ = drawn
    validate_record(json.loads(json.dumps(record)))
    view = FigureRecord(record)
    assert view.kind == "sketch" and view.name == "box"
    assert record["figure"]["definition"]["closed"] == [True, False]
    assert len(view.letters) == 2 and [l["char"] for l in view.letters] == [SKETCH_CHAR] * 2
    assert len(view.pen) == len(view.poses) and any(view.pen) and not all(view.pen)
    assert record["figure"]["definition"]["options"] == SketchOptions().to_dict()


def test_the_learned_chalk_follows_the_strokes(drawn):
    _, record, _ = drawn
    drawing = record["metrics"]["drawing"]
    assert record["metrics"]["complete"] is True
    assert drawing["path_to_figure_max"] <= 1.5 and drawing["figure_to_path_max"] <= 1.5
    assert drawing["contact_share"] >= 0.99 and drawing["stray_chalk"] is False


def test_the_progress_names_a_sketch_s_strokes_by_number(drawn):
    """Its letters' char is SKETCH_CHAR: the progress once read "learning ~ (letter 1 of 2)"."""
    _, _, seen = drawn
    assert seen[-1][0] == ["stroke 1 of 2", "stroke 2 of 2"]
    assert seen[-1][1] == "stroke 2"  # the panel's "Learning stroke 2: segment ..."
