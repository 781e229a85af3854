from dataclasses import replace

import numpy as np
import pytest

from armature_rl.drawing import job as job_module
from armature_rl.common.errors import ArmatureRLError
from armature_rl.drawing.figures import figure_from_dict, load_figure
from armature_rl.drawing.job import MAX_SEED, LearningJob, learn_figure, learn_figures, reach_task
from armature_rl.drawing.tasks import Task
from armature_rl.core.params import LearningParams, load_params
from armature_rl.core.world import GridWorld

FAR = {"name": "far", "kind": "polyline", "points": [[0, 0], [400, 0]]}


def test_each_segment_starts_where_the_last_ended(world4):
    result = learn_figure(world4, load_figure("circle"), load_params("tuned"), seed=0)
    assert result.complete and len(result.segments) == 12
    assert max(result.vertex_errors) <= 5.0
    assert result.actions == "".join(s.actions for s in result.segments)
    for before, after in zip(result.segments, result.segments[1:]):
        assert after.start_state == before.end_state


def test_prefix_figures_reuse_the_circle_segments(world4):
    cache = {}
    params = LearningParams(episodes=40)
    circle, semicircle = learn_figures(world4, [load_figure("circle"), load_figure("semicircle")], params, 1, cache)
    assert semicircle.reused == 6
    assert circle.actions.startswith(semicircle.actions)


def test_same_seed_same_alphabet_strings(world4):
    figures = [load_figure("hline"), load_figure("quartercircle")]
    params = LearningParams(episodes=50)
    first = [r.actions for r in learn_figures(world4, figures, params, 5)]
    assert first == [r.actions for r in learn_figures(world4, figures, params, 5)]


def test_job_advances_in_slices_and_reports_progress(world4):
    job = LearningJob(world4, [Task(load_figure("quartercircle"))], LearningParams(episodes=100), 2)
    # Every point where advance() may end a slice, counted (no clock): after every episode.
    seen = [job.progress for _ in job._generator]
    assert job.advance(1.0) and job.progress == 1.0  # the generator is spent: the job ends at once
    assert len(seen) >= 3 * 100 and seen == sorted(seen) and 0 < seen[100] < seen[200] < 1
    assert len(job.results) == 1 and len(job.results[0].segments) == 3


def test_unreachable_vertex_refused_before_learning(world4):
    distance = world4.nearest_state([400, 0, 63])[1]
    pattern = rf"figure 'far' vertex 2 \(400, 0, 63\) is out of reach: .* {distance:.2f} away.*reaches 140"
    with pytest.raises(ArmatureRLError, match=pattern):
        LearningJob(world4, [Task(figure_from_dict(FAR))], LearningParams(), 0)


@pytest.mark.parametrize("seed", [-1, MAX_SEED + 1, True, "3", 1.5])
def test_seeds_outside_the_seed_spec_are_refused(world4, seed):
    with pytest.raises(ArmatureRLError, match="seed"):
        LearningJob(world4, [Task(load_figure("quartercircle"))], LearningParams(), seed)
    assert MAX_SEED == 2**31 - 1


def test_reach_task_of_the_thesis(world4, arm4):
    goal = np.array(world4.hand(arm4.state_of_pose([30, 60, 100, 40]))) + [2.0, -1.0, 1.0]
    task = reach_task(world4, [0, 90, 10, 100], goal)
    # The task's goals are 3D; its figure's points stay (x, y).
    assert np.allclose(task.goals[1], goal) and all(len(p) == 2 for p in task.figure.points)
    assert np.allclose(task.vertices(None), [np.array(world4.hand(task.start_state)), goal])
    result = LearningJob(world4, [task], load_params("tuned"), 0).run()[0]
    assert result.start_state == arm4.state_of_pose([0, 90, 10, 100])
    assert np.linalg.norm(np.array(world4.hand(result.segments[-1].end_state)) - goal) <= 5
    with pytest.raises(ArmatureRLError, match="three numbers"):
        reach_task(world4, [0, 90, 10, 100], [1, 2])


def test_a_rig_without_a_board_learns_reach_tasks_only(arm2):
    world = GridWorld(arm2)
    with pytest.raises(ArmatureRLError, match="no board"):
        LearningJob(world, [Task(load_figure("hline"))], LearningParams(), 0)
    task = reach_task(world, [0, 0], np.array(world.hand(arm2.state_of_pose([40, 30]))))
    assert LearningJob(world, [task], LearningParams(solver="planner"), 0).run()[0].complete


def test_backtracking_rescues_a_segment_that_ends_in_a_dead_end(world4):
    # Seed 29: the circle's 8th segment ends in the other arm configuration,
    # from which the 10th vertex is 24 moves away, and learning fails there.
    tuned = load_params("tuned")
    stuck = learn_figure(world4, load_figure("circle"), replace(tuned, backtracks=0), seed=29)
    assert not stuck.complete and not stuck.segments[9].reached
    rescued = learn_figure(world4, load_figure("circle"), tuned, seed=29)
    assert rescued.complete and rescued.backtracks > 0
    again = learn_figure(world4, load_figure("circle"), tuned, seed=29)
    assert again.actions == rescued.actions


def test_the_time_left_comes_from_the_work_done(world4, monkeypatch):
    job = LearningJob(world4, [Task(load_figure("circle"))], LearningParams(episodes=200), 0)
    assert job.remaining_seconds() is None  # nothing done: no guess
    monkeypatch.setattr(job_module, "REMAINING_AFTER", 0.0)
    while job.progress < 0.3:
        job.advance(0.01)
    left = job.remaining_seconds()
    assert left is not None and left > 0
    job.run()
    assert job.remaining_seconds() is None

