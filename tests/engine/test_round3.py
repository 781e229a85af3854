"""Issue 19's engine defects, each test failing on the code before its fix: an empty --action-map,
an explicit posture weight of 0 for pen-up moves, and a word wider than the line told the largest
letter height that fits (and the reach's refusal kept proportionate)."""

from dataclasses import replace

import pytest

from armature_rl.cli import main
from armature_rl.writing.glyphs import glyph_set
from armature_rl.core.params import load_params
from armature_rl.core.rig_file import load_rig
from armature_rl.writing.text_layout import HEIGHT_RESOLUTION, TextDoesNotFit, _line_width, layout_text
from armature_rl.core.world import GridWorld
from armature_rl.writing.text_job import TextOptions, WritingJob, plan_text


def test_an_empty_action_map_is_refused_not_taken_as_the_default(capsys):
    for empty in ("", "  "):
        assert main(["replay", "--start", "0,90,10,100", "--actions", "01", "--action-map", empty]) == 2
        err = capsys.readouterr().err
        assert "--action-map is empty" in err and "Traceback" not in err
    assert main(["replay", "--start", "0,90,10,100", "--actions", "01"]) == 0  # no flag: the rig's own map


def landing_goal(params):
    rig = load_rig("arm4").with_step(params.grid_step)
    world = GridWorld(rig)
    job = WritingJob(world, plan_text(rig, "I", TextOptions()), params, 0)
    end, start = world.nearest_state([0.0, -40.0, 50.0])[0], world.nearest_state([0.0, -30.0, 63.0])[0]
    around = (job._stroke_paths[0], job._stroke_paths[0])  # the strokes the move may touch near: I's one
    return job.pen_up.landing(end, start, around).goals[0]


def test_an_explicit_posture_weight_of_zero_stays_zero_for_pen_up_moves():
    fine = load_params("fine")
    assert landing_goal(fine).posture[1] == fine.posture_weight  # the preset's own 1.5
    assert landing_goal(replace(fine, posture_weight=0.0)).posture is None  # the thesis's reward: no term
    # The direct method has no posture term of its own: its pen-up moves keep the documented 1.0.
    from armature_rl.writing.pen_up import TRAVEL_POSTURE_WEIGHT, travel_posture_weight

    tuned = load_params("tuned")
    assert tuned.method == "direct" and travel_posture_weight(tuned) == TRAVEL_POSTURE_WEIGHT == 1.0


@pytest.mark.parametrize("text, height", [("HI", 200.0), ("0123456789", 20.0)])
def test_a_word_wider_than_the_line_is_told_the_largest_letter_height_that_fits(text, height):
    glyphs = glyph_set("single_stroke")
    with pytest.raises(TextDoesNotFit) as error:
        layout_text(text, glyphs, height, max_width=110.0)
    largest = error.value.largest_height
    assert f"the largest letter height that fits the line is {largest:g}" in str(error.value)
    # Rounded down to the resolution: it fits, one step more does not.
    assert largest > 0 and round(largest / HEIGHT_RESOLUTION, 6).is_integer()
    assert _line_width(text, glyphs, 0.0) * largest <= 110.0 < _line_width(text, glyphs, 0.0) * (largest + 0.1)
    assert layout_text(text, glyphs, largest, max_width=110.0).lines == (text,)
    # The panel and the command line both say it (plan_text's message is the layout's).
    with pytest.raises(TextDoesNotFit, match="fits the line is"):
        plan_text(load_rig("arm4"), text, TextOptions(letter_height=height))


def test_the_reach_refusal_of_a_long_text_checks_few_points(monkeypatch):
    """A long sentence out of reach was checked at every point at each of a dozen heights: the search
    for the largest height now refuses a height at its first points out of reach (or the arm's length)."""
    import armature_rl.writing.text_job as writing

    counted = []
    real = writing.reach_distances
    monkeypatch.setattr(writing, "reach_distances",
                        lambda rig, points, **options: counted.append(len(points)) or real(rig, points, **options))
    text = "THE QUICK BROWN FOX JUMPS OVER THE LAZY DOG AGAIN AND AGAIN"
    with pytest.raises(TextDoesNotFit) as error:
        plan_text(load_rig("arm4"), text, TextOptions())
    first = counted[0]  # the given height, every point (the message counts them)
    assert error.value.largest_height > 0
    assert sum(counted[1:]) < 6 * first, (first, counted)
