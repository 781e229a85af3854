"""The corridor method (coarse to fine) on a fine grid, through the normal LearningJob."""

from dataclasses import replace

import numpy as np

from armature_rl.figures import load_figure
from armature_rl.job import LearningJob, Task
from armature_rl.params import load_params
from armature_rl.records import figure_record, validate_record
from armature_rl.rig import load_rig
from armature_rl.world import GridWorld


def test_fine_preset_draws_a_quarter_circle_on_the_board_in_slices():
    params = load_params("fine")
    assert (params.method, params.grid_step, params.vertex_spacing) == ("corridor", 1.0, 2.0)
    rig = load_rig("arm4", step=params.grid_step)
    world = GridWorld(rig)
    job = LearningJob(world, [Task(load_figure("quartercircle"))], params, 0)
    progress, slices = [], 0
    while not job.advance(0.002):
        progress.append(job.progress)
        slices += 1
    assert slices > 20 and progress == sorted(progress)  # yields often, never goes back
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
    params = replace(load_params("fine"), posture_weight=0.0, grid_step=10.0, vertex_spacing=None)
    world = GridWorld(load_rig("arm4"))
    job = LearningJob(world, [Task(load_figure("vline"))], params, 0)
    job.run()
    assert job.results[0].segments and all(s.goal_radius > 0 for s in job.results[0].segments)


def test_a_figure_over_the_corridor_budget_fails_alone_and_the_others_are_kept(capsys, tmp_path, monkeypatch):
    """The vertical line's corridor holds about 9,000 states on arm4 and the circle's over 30,000:
    under a budget of 30,000 the circle fails at run time, the line is kept and written, exit 1."""
    import json

    from armature_rl import fine
    from armature_rl.cli import EXIT_FAILED, main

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
