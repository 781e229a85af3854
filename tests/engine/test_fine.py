"""The corridor method (coarse to fine) on a fine grid, through the normal LearningJob."""

from dataclasses import replace

import numpy as np

from armature_rl.drawing.figures import load_figure
from armature_rl.drawing.fine import build_corridor
from armature_rl.drawing.job import LearningJob
from armature_rl.drawing.tasks import Task
from armature_rl.core.params import load_params
from armature_rl.files.records import figure_record
from armature_rl.files.record_checks import validate_record
from armature_rl.core.rig_file import load_rig
from armature_rl.core.world import GridWorld


def test_fine_preset_draws_a_quarter_circle_on_the_board_in_slices():
    params = load_params("fine")
    assert (params.method, params.grid_step, params.vertex_spacing) == ("corridor", 1.0, 2.0)
    rig = load_rig("arm4", step=params.grid_step)
    world = GridWorld(rig)
    job = LearningJob(world, [Task(load_figure("quartercircle"))], params, 0)
    # Every point where advance() may end a slice, counted (no clock): one per episode at least, so a
    # slice is never longer than an episode; the progress never goes back.
    progress = [job.progress for _ in job._generator]
    assert job.advance(1.0) and job.progress == 1.0  # the generator is spent: the job ends at once
    coarse = job.total_segments - 51  # the coarse pass's segments, each with its own episodes
    assert len(progress) >= coarse * job.coarse_params.episodes + 51 and progress == sorted(progress)
    assert len(set(progress)) > 2 * job.total_segments  # it moves within segments, not only at their ends
    result = job.results[0]
    assert result.complete and len(result.segments) == 51 and result.limits_source == "corridor"
    record = validate_record(figure_record(result, rig))
    metrics, drawing = record["metrics"], record["metrics"]["drawing"]
    assert metrics["grid_limits_source"] == "corridor" and not metrics["grid_limit_estimated"]
    assert drawing["path_to_figure_max"] <= 1.5 and drawing["figure_to_path_max"] <= 1.5
    assert drawing["contact_share"] == 1.0 and drawing["deepest"] <= params.contact
    # Steps against the optimum: A* on the same corridor graph.
    assert metrics["optimal_steps"] is not None and metrics["steps"] >= metrics["optimal_steps"]
    # Only the corridor's states are kept, not the grid's.
    assert world.cached_states == 0 and metrics["corridor_states"] < 10_000 < rig.state_count
    poses = np.array(record["poses"])
    assert np.abs(np.diff(poses, axis=0)).sum(axis=1).max() == 1.0  # one joint, one degree per action


def test_posture_weight_zero_is_the_thesis_reward_in_the_corridor():
    """With posture weight 0 a corridor goal's reward is the thesis's (sec. 4.3): minus the hand's
    distance to the vertex, plus the goal reward inside the region; with the preset's weight the
    same states' rewards carry the posture term."""
    params = replace(load_params("fine"), posture_weight=0.0, vertex_spacing=None)
    world = GridWorld(load_rig("arm4", step=params.grid_step))
    figure = load_figure("vline")
    job = LearningJob(world, [Task(figure)], params, 0)
    result = job.run()[0]
    assert result.segments and all(s.goal_radius > 0 for s in result.segments)
    # The job's corridor again: its coarse pass (the same seed and settings), then the corridor
    # around the poses at the figure's own vertices.
    coarse = LearningJob(job.coarse_world, [Task(figure)], job.coarse_params, 0).run()[0]
    anchors = np.array([job.coarse_world.pose(s) for s in [coarse.start_state] + [g.end_state for g in coarse.segments]])
    weights = {}
    for weight in (0.0, 1.5):
        corridor = build_corridor(world, figure, result.vertices, anchors, replace(params, posture_weight=weight))
        assert corridor.start_state == result.start_state and corridor.states == result.corridor_states
        states = np.array(sorted(corridor.world.allowed))
        hands = world.rig.forward_kinematics(world.poses_of(states))  # the rig's own FK, apart from the goal's tables
        rewards = []
        for k in range(len(corridor.goals)):
            goal = corridor.goals[k]
            distance = np.linalg.norm(hands - np.asarray(goal.point), axis=1)
            got = np.array([(goal.distance[s], goal.rewards[s])[1] for s in states.tolist()])
            rewards.append((got, np.where(distance <= goal.radius, params.goal_reward - distance, -distance)))
            assert (goal.posture is None) == (weight == 0.0)
        weights[weight] = rewards
    assert len(states) > 500 and len(weights[0.0]) == len(result.segments)
    for got, plain in weights[0.0]:
        np.testing.assert_allclose(got, plain, rtol=0, atol=1e-9)
    assert all((got < plain - 1.0).sum() > len(states) // 2 for got, plain in weights[1.5])  # the posture term


def test_a_figure_over_the_corridor_budget_fails_alone_and_the_others_are_kept(capsys, tmp_path, monkeypatch):
    """The vertical line's corridor holds about 9,000 states on arm4 and the circle's over 30,000:
    under a budget of 30,000 the circle fails at run time, the line is kept and written, exit 1."""
    import json

    from armature_rl.drawing import fine
    from armature_rl.cli import main
    from armature_rl.cli_options import EXIT_FAILED

    monkeypatch.setattr(fine, "MAX_CORRIDOR_STATES", 30_000)
    out = tmp_path / "alphabet.json"
    code = main(["learn", "--figures", "vline,circle", "--preset", "fine", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == EXIT_FAILED and "Traceback" not in err
    assert "not completed: circle" in err and "over the budget of 30,000" in err
    records = {r["figure"]["name"]: r for r in json.loads(out.read_text())["figures"]}
    assert records["vline"]["metrics"]["complete"] is True
    circle = records["circle"]
    assert circle["metrics"]["complete"] is False and "over the budget" in circle["metrics"]["corridor_note"]
    assert validate_record(circle) and circle["actions"] == ""


def test_a_chain_that_still_misses_is_learned_once_more_with_longer_searches(monkeypatch):
    """arm4's horizontal line, seed 3: after the sections and the re-solved reference, its 77th segment
    still ended 1.16 from a region of 1 (its optimum 14 one-degree moves round a bend near full
    extension); learned again with four times the episodes, the line completes."""
    import armature_rl.drawing.chaining as chaining

    params = load_params("fine")
    world = GridWorld(load_rig("arm4", step=params.grid_step))
    figure = load_figure("hline")

    def no_near(*args):  # without the second way near the optimum, which completes the line first
        return None
        yield

    monkeypatch.setattr(chaining, "learn_near_optimum_steps", no_near)
    monkeypatch.setattr(chaining, "LONGER_SEARCH", 1)  # the same search again: no second chance
    # One cache for both runs: the second takes the segments both learn (the same strings: a segment's
    # numbers depend on its own inputs) and learns only the longer searches.
    cache = {}
    without = LearningJob(world, [Task(figure)], params, 3, cache).run()[0]
    assert not without.complete and sum(not s.reached for s in without.segments) == 1
    monkeypatch.setattr(chaining, "LONGER_SEARCH", 4)
    result = LearningJob(world, [Task(figure)], params, 3, cache).run()[0]
    assert 0 < result.reused
    assert result.complete
    drawing = figure_record(result, world.rig)["metrics"]["drawing"]
    assert drawing["path_to_figure_max"] <= 1.7 and drawing["contact_share"] >= 0.95


def test_a_chain_that_misses_is_learned_again_near_the_optimum_of_each_segment_that_misses():
    """arm4's horizontal line, seed 3 (see above): the chain learned again, each segment that misses
    learned near its A* optimum before it is backtracked over, completes before the longer search."""
    params = load_params("fine")
    world = GridWorld(load_rig("arm4", step=params.grid_step))
    figure = load_figure("hline")
    result = LearningJob(world, [Task(figure)], params, 3).run()[0]
    assert result.complete
    assert any(s.solver == "qlearning near the optimum" for s in result.segments)
    drawing = figure_record(result, world.rig)["metrics"]["drawing"]
    assert drawing["path_to_figure_max"] <= 1.7 and drawing["contact_share"] >= 0.95
