"""armature_rl/drawing/placement.py: figures centred on a board at a size in world metres, or at the
largest of the thesis's sizes whose vertices the grid reaches and whose whole outline IK reaches."""

from __future__ import annotations

import re

import numpy as np
import pytest

from armature_rl.common.errors import ArmatureRLError
from armature_rl.core.rig_file import load_rig
from armature_rl.core.world import GridWorld
from armature_rl.drawing.figures import figure_from_dict, load_figure
from armature_rl.drawing.placement import figure_size, outline_in_reach, place_figures, placed

LOOSE = 100.0  # a vertex tolerance every grid pose meets: only the outline's reach decides


@pytest.fixture(scope="module")
def world():
    return GridWorld(load_rig("arm4"))


def bounds_middle(figure) -> np.ndarray:
    outline = figure.outline()
    return (outline.min(axis=0) + outline.max(axis=0)) / 2


@pytest.mark.parametrize("name", ["quartercircle", "circle", "hline", "sline"])
@pytest.mark.parametrize("metres", [0.005, 0.01])
def test_a_figure_given_a_size_in_metres_is_that_size_on_the_board(world, name, metres):
    """The size is an arc's diameter, a line's length, a polyline's larger extent, in world metres:
    the same size on a rig of twice the unit is half as many task units."""
    (figure,) = place_figures(world, [load_figure(name)], (5.0, -3.0), LOOSE, metres, 0.3)
    definition = figure.definition
    if definition["kind"] == "arc":
        assert 2 * definition["radius"] * metres == pytest.approx(0.3)
    extent = np.ptp(figure.outline(), axis=0).max()
    if name == "quartercircle":  # a quarter of a circle spans its radius, not its diameter
        assert extent * metres == pytest.approx(0.15, rel=1e-3)
    elif name == "circle":
        assert extent * metres == pytest.approx(0.3, rel=1e-3)
    else:
        assert figure_size(figure) * metres == pytest.approx(0.3)
    np.testing.assert_allclose(bounds_middle(figure), (5.0, -3.0), atol=1e-3)


def test_placing_scales_about_the_middle_of_the_outlines_bounds():
    """A quarter circle's points crowd toward neither end, but its bounds' middle is not its mean:
    placed on a centre, the bounds' middle is there and the shape is scaled, the arc's radius too."""
    quarter = load_figure("quartercircle")
    moved = placed(quarter, (10.0, 20.0), 0.5)
    np.testing.assert_allclose(bounds_middle(moved), (10.0, 20.0), atol=1e-9)
    np.testing.assert_allclose(np.ptp(moved.outline(), axis=0), 0.5 * np.ptp(quarter.outline(), axis=0), rtol=1e-3)
    assert moved.definition["radius"] == pytest.approx(0.5 * quarter.definition["radius"])
    assert figure_size(moved) == pytest.approx(0.5 * figure_size(quarter))


def test_an_outline_partly_out_of_reach_is_not_in_reach(world):
    rig = world.rig
    inside = figure_from_dict({"name": "in", "kind": "line", "start": [-40, 0], "end": [40, 0], "vertices": 2})
    across = figure_from_dict({"name": "across", "kind": "line", "start": [0, 0], "end": [200, 0], "vertices": 2})
    assert outline_in_reach(rig, inside) and not outline_in_reach(rig, across)


def test_without_a_size_an_arc_bulging_past_the_reach_between_its_vertices_is_made_smaller(world):
    """The lower half of a circle with only its two ends as vertices: both ends are within arm4's reach
    (about 125 units on the board), its lowest point 150 units away is not, so the full size is refused
    though every vertex is reached, and the size chosen has its whole outline in reach."""
    bowl = figure_from_dict({"name": "bowl", "kind": "arc", "center": [0, -50], "radius": 100,
                             "start_deg": 180, "end_deg": 360, "vertices": 2})
    rig = world.rig
    assert not outline_in_reach(rig, bowl)
    (chosen,) = place_figures(world, [bowl], tuple(bounds_middle(bowl)), LOOSE, rig.unit, None)
    assert outline_in_reach(rig, chosen)
    assert figure_size(chosen) < 0.7 * figure_size(bowl)


def over_the_tolerance(message: str) -> tuple[float, float, float, float]:
    """(the vertex's distance in m, in units, how far over in m, the tolerance) of a refusal."""
    found = re.search(r"a vertex is ([\d.e+-]+) m \(([\d.]+) units\).* ([\d.e+-]+) m over the tolerance ([\d.]+)",
                      message)
    assert found, message
    return tuple(float(v) for v in found.groups())


def test_a_size_out_of_reach_is_refused_saying_by_how_much_and_what_to_change(world):
    metres = world.rig.unit
    with pytest.raises(ArmatureRLError) as given:
        place_figures(world, [load_figure("hline")], (0.0, 0.0), 2.0, metres, 1.5)
    text = str(given.value)
    assert "at 1.5 m" in text and text.endswith("(give a smaller --size, or none)")
    away_m, away_units, over_m, tolerance = over_the_tolerance(text)
    assert away_m == pytest.approx(away_units * metres, rel=1e-2)
    assert over_m == pytest.approx((away_units - tolerance) * metres, rel=1e-2) and over_m < away_m
    with pytest.raises(ArmatureRLError) as chosen:
        place_figures(world, [load_figure("hline")], (400.0, 0.0), 2.0, metres, None)
    assert str(chosen.value).endswith("(move the board closer)") and "(the smallest tried)" in str(chosen.value)
