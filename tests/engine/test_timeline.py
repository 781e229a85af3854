"""armature_rl/motion/timeline.py: the bake's options and the one typed object per figure the scene
keys from (poses, frames, rests, pen, vertices, contact, guides, the strokes the chalk is judged by)."""

from __future__ import annotations

import numpy as np
import pytest

from armature_rl.common.errors import ArmatureRLError
from armature_rl.core.actions import replay
from armature_rl.core.params import LearningParams
from armature_rl.drawing.figures import load_figure
from armature_rl.drawing.job import LearningJob
from armature_rl.drawing.tasks import Task
from armature_rl.core.world import GridWorld
from armature_rl.files.records import FigureRecord, figure_record
from armature_rl.motion import timeline as T
from armature_rl.writing.text_record import writing_record


@pytest.fixture(scope="module")
def learned(arm4) -> list[dict]:
    """A quarter circle and a vertical line on arm4, by the exact planner (fast; the strings are not the point)."""
    job = LearningJob(GridWorld(arm4), [Task(load_figure(n)) for n in ("quartercircle", "vline")],
                      LearningParams(solver="planner"), seed=0)
    job.run()
    return [figure_record(result, arm4) for result in job.results]


def typed(records):
    return [FigureRecord(r) for r in records]


def test_the_options_are_checked_before_anything(arm4, learned):
    with pytest.raises(ArmatureRLError, match="last frame"):
        T.lay_out(arm4, typed(learned), T.BakeOptions(motion="LEARNED", timing="FRAMES", start_frame=1_048_000, frames_per_action=100))
    with pytest.raises(ArmatureRLError, match="last frame"):
        T.lay_out(arm4, typed(learned), T.BakeOptions(start_frame=1_048_000, speed=1.0))
    with pytest.raises(ArmatureRLError, match="start_frame = -5 is out of range"):
        T.lay_out(arm4, typed(learned), T.BakeOptions(start_frame=-5))
    with pytest.raises(ArmatureRLError, match="frames_per_action = 0 is out of range"):
        T.lay_out(arm4, typed(learned), T.BakeOptions(frames_per_action=0))
    with pytest.raises(ArmatureRLError, match="frames_per_action must be a number"):
        T.BakeOptions(frames_per_action=True).validate()  # a bool is not a frame count
    with pytest.raises(ArmatureRLError, match="timing"):
        T.BakeOptions(timing="SLOW").validate()
    with pytest.raises(ArmatureRLError, match="no figures"):
        T.lay_out(arm4, [], T.BakeOptions())
    # The options' defaults are the specs' (the panel's and the command line's).
    defaults = T.BakeOptions()
    assert {s.name: s.default for s in T.BAKE_SPECS} == {s.name: getattr(defaults, s.name) for s in T.BAKE_SPECS}


def test_frames_per_action_lays_figures_one_after_another(arm4, learned):
    options = T.BakeOptions(motion="LEARNED", timing="FRAMES", thinning=0.0, start_frame=7, frames_per_action=2, gap_frames=5)
    laid = T.lay_out(arm4, typed(learned), options)
    assert [f.name for f in laid] == ["quartercircle", "vline"]
    assert laid[0].first == 7 and laid[0].last == 7 + 2 * len(learned[0]["actions"])
    assert laid[1].first == laid[0].last + 5
    np.testing.assert_allclose(laid[0].frames, 7 + 2 * np.arange(len(learned[0]["actions"]) + 1))


def test_a_figure_is_handed_down_with_its_poses_vertices_outline_and_contact(arm4, learned):
    record = dict(learned[0], params=dict(learned[0]["params"], contact=0.75))
    (figure,) = T.lay_out(arm4, [FigureRecord(record)], T.BakeOptions())
    poses, _hand = replay(arm4, record["start_pose"], record["actions"])
    np.testing.assert_array_equal(figure.poses, poses)
    ends = np.cumsum([0] + [len(s["actions"]) for s in record["segments"]])
    assert figure.vertex_poses == tuple(int(e) for e in ends)
    assert figure.contact == 0.75 and figure.pen is None and figure.pen_down_at(figure.frames) is None
    (name, outline), = figure.guides
    expected = load_figure("quartercircle").outline()[:, :2]
    assert name == "quartercircle"
    np.testing.assert_allclose(outline, expected)
    np.testing.assert_allclose(figure.ideal[0], expected)
    assert figure.holds.shape == figure.frames.shape and np.all(np.diff(figure.frames) >= 0)


def test_a_text_is_handed_down_with_its_pen_and_each_strokes_guide(hi_written, fine_rig):
    result, _cache = hi_written
    record = writing_record(result)
    (figure,) = T.lay_out(fine_rig, [FigureRecord(record)], T.BakeOptions())
    np.testing.assert_array_equal(figure.pen, np.asarray(record["pen"], dtype=bool))
    strokes = [stroke for letter in record["letters"] for stroke in letter["strokes"]]
    assert len(figure.guides) == len(strokes) == len(figure.ideal) == 4  # H's three strokes, I's one
    for (name, guide), ideal, stroke in zip(figure.guides, figure.ideal, strokes):
        np.testing.assert_allclose(guide, np.asarray(stroke)[:, :2])
        np.testing.assert_allclose(ideal, np.asarray(stroke)[:, :2])
    assert [name for name, _ in figure.guides] == [f"HI {n}" for n in range(1, 5)]
    down = figure.pen_down_at(figure.frames)
    assert down is not None and down.any() and not down.all()  # pen up between strokes


def test_records_cross_the_layers_typed(arm4, learned):
    with pytest.raises(TypeError, match="FigureRecord"):
        T.lay_out(arm4, learned, T.BakeOptions())


def test_the_smooth_motion_is_laid_out_once_from_each_figures_first_frame(hi_written, fine_rig, arm4, learned):
    result, _cache = hi_written
    records = [FigureRecord(writing_record(result)), FigureRecord(learned[0])]
    options = T.BakeOptions(start_frame=10, gap_frames=7)
    smooth = T.lay_out(fine_rig, records, options)
    raw = T.lay_out(fine_rig, records, T.BakeOptions(motion="LEARNED", start_frame=10, gap_frames=7))
    assert options.motion == "SMOOTH" and all(f.played is None for f in raw)
    text, figure = smooth
    for laid in smooth:
        played = laid.played
        assert played.frames[0] == laid.first and laid.last == round(played.frames[-1])
        assert played.key_frames[0] == laid.first and played.key_frames[-1] == laid.last
        assert all(keys.frames[0] == laid.first and np.all(keys.left[:, 0] < keys.frames) for keys in played.keys)
        assert played.contact.kept and played.metrics.within_1mm >= 0.95 and played.metrics.stutter <= 0.05
    assert figure.first == text.last + 7
    # The quarter circle learned on the 10 degree grid (tips 11 units apart, 3.4 off the board) is
    # drawn whole, on the board.
    assert figure.played.metrics.strokes_to_chalk <= 0.6 and figure.played.metrics.chalk_to_strokes <= 0.6
    # The learned poses and their timing are handed down as they were: LEARNED bakes them.
    for a, b in zip(smooth, raw):
        np.testing.assert_array_equal(a.poses, b.poses)
        np.testing.assert_array_equal(a.frames - a.first, b.frames - b.first)
    # The pen as played: down on the played strokes' frames, up between them.
    down = text.pen_down_at(text.played.frames)
    np.testing.assert_array_equal(down, text.played.pen)
    assert figure.pen_down_at(figure.played.frames) is None  # a figure: pen down throughout
    # Nothing to draw by (a record made by hand without a figure's definition): its learned path.
    bare = dict(learned[1], figure=dict(learned[1]["figure"], definition={}))
    assert T.lay_out(arm4, [FigureRecord(bare)], T.BakeOptions())[0].played is None


def test_a_reach_plays_smoothly_with_the_pen_up(arm4):
    """A reach's record has no pen: the smooth motion takes it as up throughout (nothing to draw), and
    the hand still ends where the learned string took it (within the goal region)."""
    from armature_rl.drawing.job import reach_task

    world = GridWorld(arm4)
    start = [j.minimum + j.step * (j.count // 2) for j in arm4.joints]
    goal = np.asarray(world.hand(arm4.state_of_pose(start))) + [20.0, -15.0, 0.0]
    job = LearningJob(world, [reach_task(world, start, goal)], LearningParams(solver="planner"), seed=0)
    job.run()
    record = figure_record(job.results[0], arm4)
    (figure,) = T.lay_out(arm4, [FigureRecord(record)], T.BakeOptions())
    assert figure.played is not None and not figure.played.pen.any()
    end = arm4.forward_kinematics(figure.played.angles[-1:])[0]
    assert np.linalg.norm(end - np.asarray(record["hand"][-1])) < 1.0
