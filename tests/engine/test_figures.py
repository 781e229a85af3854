import math

import numpy as np
import pytest

from armature_rl.common.errors import ArmatureRLError
from armature_rl.drawing.figures import THESIS_FIGURES, figure_from_dict, load_figure


def test_thesis_figures_have_the_thesis_vertex_counts():
    counts = {"circle": 13, "semicircle": 7, "quartercircle": 4, "hline": 5, "vline": 5, "sline": 5, "bsline": 5}
    assert {name: len(load_figure(name).points) for name in THESIS_FIGURES} == counts


def test_arcs_lie_on_the_circle_of_radius_65():
    circle = np.array(load_figure("circle").points)
    np.testing.assert_allclose(np.hypot(*circle.T), 65, atol=1e-6)
    np.testing.assert_allclose(circle[0], circle[-1], atol=1e-6)
    np.testing.assert_allclose(circle[3], [0, 65], atol=1e-6)
    semicircle = np.array(load_figure("semicircle").points)
    np.testing.assert_allclose(semicircle[-1], [-65, 0], atol=1e-6)
    np.testing.assert_allclose(semicircle, circle[:7], atol=1e-9)  # a prefix: segments are reused
    np.testing.assert_allclose(np.array(load_figure("quartercircle").points), circle[:4], atol=1e-9)


@pytest.mark.parametrize("name,line", [
    ("hline", lambda x, y: y + 100), ("vline", lambda x, y: x - 55),
    ("sline", lambda x, y: y - x), ("bsline", lambda x, y: y + x),
])
def test_lines_have_length_155_on_their_equation(name, line):
    points = np.array(load_figure(name).points)
    np.testing.assert_allclose([line(x, y) for x, y in points], 0, atol=1e-6)
    assert math.dist(points[0], points[-1]) == pytest.approx(155)
    steps = np.diff(points, axis=0)
    np.testing.assert_allclose(steps, np.broadcast_to(steps[0], steps.shape), atol=1e-6)


def test_vertices_lie_on_the_board_plane():
    vertices = load_figure("circle").vertices(63.0)
    assert vertices.shape == (13, 3) and np.all(vertices[:, 2] == 63.0)


def test_user_figures_and_their_mistakes():
    zigzag = figure_from_dict({"name": "zig", "kind": "polyline", "points": [[0, 0], [10, 10], [20, 0]]})
    assert zigzag.points == ((0, 0), (10, 10), (20, 0))
    arc = figure_from_dict({"name": "a", "kind": "arc", "center": [5, 5], "radius": 10,
                            "start_deg": 90, "end_deg": 180, "vertices": 3})
    np.testing.assert_allclose(arc.points[-1], [-5, 5], atol=1e-9)
    for bad, message in (
        ({"name": "x", "kind": "spiral"}, "'kind' must be"),
        ({"name": "x", "kind": "line", "start": [0, 0], "end": [0, 0], "vertices": 3}, "same point"),
        ({"name": "x", "kind": "arc", "radius": -1, "start_deg": 0, "end_deg": 90, "vertices": 3}, "positive"),
        ({"name": "x", "kind": "polyline", "points": [[0, "a"], [1, 1]]}, "point 1"),
        ({"kind": "polyline"}, "'name'"),
    ):
        with pytest.raises(ArmatureRLError, match=message):
            figure_from_dict(bad)


def test_outline_follows_the_true_arc_not_its_chords():


    circle = load_figure("circle")
    outline = circle.outline()
    radii = np.hypot(outline[:, 0], outline[:, 1])
    assert np.allclose(radii, 65.0) and circle.length() == pytest.approx(2 * np.pi * 65, rel=1e-4)
    assert np.linalg.norm(np.diff(outline, axis=0), axis=1).max() <= 0.25 + 1e-9


def test_vertex_spacing_resamples_along_the_figure():
    from armature_rl.drawing.figures import polyline_figure

    hline = load_figure("hline").with_spacing(2.0)
    gaps = np.linalg.norm(np.diff(np.asarray(hline.points), axis=0), axis=1)
    assert len(hline.points) == 79 and np.allclose(gaps, 155 / 78)
    circle = load_figure("circle").with_spacing(2.0)
    assert np.allclose(np.hypot(*np.asarray(circle.points).T), 65.0) and len(circle.points) == 205
    z = polyline_figure("z", [[0, 0], [10, 0], [0, -10], [10, -10]]).with_spacing(2.0)
    assert [0.0, -10.0] in [list(p) for p in z.points]  # the corners are kept
    with pytest.raises(ArmatureRLError, match="at most"):
        load_figure("circle").with_spacing(0.01)
