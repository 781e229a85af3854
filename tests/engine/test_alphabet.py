import json

import numpy as np
import pytest

from armature_rl.alphabet import LearningJob, Task, learn_figure, learn_figures, reach_task
from armature_rl.errors import AlphabetFormatError, ArmatureRLError
from armature_rl.figures import figure_from_dict, load_figure
from armature_rl.knowledge import figure_record, load_alphabet, save_alphabet
from armature_rl.learning import LearningParams, load_params
from armature_rl.rig import arm4_closed_form


@pytest.fixture(scope="module")
def circle_record(world4, arm4):
    result = learn_figure(world4, load_figure("circle"), load_params("tuned"), seed=0)
    return figure_record(result, arm4)


def test_tuned_circle_reaches_every_vertex(circle_record):
    tolerance = circle_record["params"]["tolerance"]
    assert circle_record["metrics"]["complete"]
    assert all(s["reached"] for s in circle_record["segments"])
    assert max(circle_record["metrics"]["vertex_errors"]) <= tolerance
    assert circle_record["actions"] == "".join(s["actions"] for s in circle_record["segments"])


def test_the_record_replays_through_eq_5_4(circle_record):
    # Someone else's code: the thesis's closed form, not the engine's DH chain.
    a1, a2 = circle_record["rig"]["links"]
    pose = np.array(circle_record["start_pose"], dtype=float)
    hands = [arm4_closed_form(pose, a1, a2)[0]]
    limits = [(0, 90), (0, 180), (0, 240), (0, 150)]
    for digit in circle_record["actions"]:
        joint, sign = int(digit) // 2, (1 if int(digit) % 2 == 0 else -1)
        pose[joint] = min(max(pose[joint] + 10 * sign, limits[joint][0]), limits[joint][1])
        hands.append(arm4_closed_form(pose, a1, a2)[0])
    np.testing.assert_allclose(hands, circle_record["hand"], atol=1e-5)
    # Each segment's end, found by walking the string, is within tolerance of its vertex.
    position = 0
    for segment, vertex in zip(circle_record["segments"], circle_record["figure"]["vertices"][1:]):
        position += len(segment["actions"])
        assert np.linalg.norm(hands[position] - np.array(vertex)) <= circle_record["params"]["tolerance"]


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
    seen = []
    while not job.advance(0.002):
        seen.append(job.progress)
    assert len(seen) > 1 and seen == sorted(seen) and job.progress == 1.0
    assert len(job.results) == 1 and len(job.results[0].segments) == 3


def test_unreachable_vertex_refused_before_learning(world4):
    far = figure_from_dict({"name": "far", "kind": "polyline", "points": [[0, 0], [400, 0]]})
    with pytest.raises(ArmatureRLError, match=r"vertex 2 \(400, 0, 63\) is out of reach.*reaches 140"):
        LearningJob(world4, [Task(far)], LearningParams(), 0)


def test_reach_task_of_the_thesis(world4, arm4):
    goal = world4.hands[arm4.state_of_pose([30, 60, 100, 40])] + [2.0, -1.0, 1.0]
    task = reach_task(world4, [0, 90, 10, 100], goal)
    job = LearningJob(world4, [task], load_params("tuned"), 0)
    record = figure_record(job.run()[0], arm4)
    assert record["start_pose"] == [0, 90, 10, 100]
    assert np.linalg.norm(np.array(record["hand"][-1]) - goal) <= 5


def test_alphabet_file_round_trip(tmp_path, circle_record):
    path = save_alphabet(tmp_path / "a.json", [circle_record])
    text = path.read_bytes()
    again = save_alphabet(tmp_path / "b.json", load_alphabet(path))
    assert again.read_bytes() == text
    with pytest.raises(ArmatureRLError, match="exists"):
        save_alphabet(path, [circle_record])
    assert path.read_bytes() == text


def _broken(tmp_path, document, name="bad.json"):
    path = tmp_path / name
    path.write_text(document if isinstance(document, str) else json.dumps(document))
    return path


def test_malformed_alphabets_are_refused_by_place(tmp_path, circle_record):
    good = {"format": "armature_rl.alphabet", "version": 1, "figures": [circle_record]}
    text = json.dumps(good)
    cases = [
        (text[: len(text) // 2], "not valid JSON at line"),
        ("[1, 2]", "is a JSON object"),
        (good | {"version": 99}, "unknown alphabet version 99"),
        (good | {"figures": {}}, "'figures' must be a list"),
        (good | {"figures": [circle_record | {"seed": "x"}]}, r"figures\[0\].seed: expected a whole number"),
        (good | {"figures": [circle_record | {"actions": circle_record["actions"] + "9"}]}, "is not an action"),
        (good | {"figures": [{k: v for k, v in circle_record.items() if k != "segments"}]}, "missing field 'segments'"),
        (good | {"figures": [circle_record, circle_record]}, "appears twice"),
    ]
    for document, message in cases:
        path = _broken(tmp_path, document)
        before = path.read_bytes()
        with pytest.raises(AlphabetFormatError, match=message):
            load_alphabet(path)
        assert path.read_bytes() == before
    with pytest.raises(AlphabetFormatError, match="no such file"):
        load_alphabet(tmp_path / "missing.json")


def test_backtracking_rescues_a_segment_that_ends_in_a_dead_end(world4):
    # Seed 29: the circle's 8th segment ends in the other arm configuration,
    # from which the 10th vertex is 24 moves away, and learning fails there.
    from dataclasses import replace

    tuned = load_params("tuned")
    stuck = learn_figure(world4, load_figure("circle"), replace(tuned, backtracks=0), seed=29)
    assert not stuck.complete and not stuck.segments[9].reached
    rescued = learn_figure(world4, load_figure("circle"), tuned, seed=29)
    assert rescued.complete and rescued.backtracks > 0
    again = learn_figure(world4, load_figure("circle"), tuned, seed=29)
    assert again.actions == rescued.actions
