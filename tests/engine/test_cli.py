import json

import numpy as np
import pytest

from armature_rl.cli import main
from armature_rl.rig import arm4_closed_form


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_learn_json_has_the_documented_fields(capsys):
    code, out, err = run(capsys, "learn", "--figures", "quartercircle", "--json", "-")
    assert code == 0
    record = json.loads(out)
    assert set(record) >= {"version", "rig", "figure", "params", "seed", "start_pose", "actions",
                           "segments", "poses", "hand", "metrics"}
    assert set(record["rig"]) >= {"id", "links", "board_z", "step_deg", "joints"}
    assert set(record["segments"][0]) >= {"from", "to", "actions", "reached", "error", "optimal_steps"}
    assert set(record["metrics"]) >= {"max_vertex_error", "mean_vertex_error", "steps", "optimal_steps",
                                      "train_steps", "seconds"}
    assert len(record["poses"]) == len(record["hand"]) == len(record["actions"]) + 1
    a1, a2 = record["rig"]["links"]
    np.testing.assert_allclose(arm4_closed_form(record["poses"], a1, a2), record["hand"], atol=1e-5)


def test_learn_prints_a_table_and_writes_an_alphabet(tmp_path, capsys):
    target = tmp_path / "alphabet.json"
    code, out, _ = run(capsys, "learn", "--figures", "vline,quartercircle", "--out", str(target))
    assert code == 0 and "vline" in out and "quartercircle" in out
    document = json.loads(target.read_text())
    assert [f["figure"]["name"] for f in document["figures"]] == ["vline", "quartercircle"]


def test_an_incomplete_figure_is_a_failed_run(capsys):
    # The literal thesis settings never complete the circle (bench/results.md).
    code, out, err = run(capsys, "learn", "--figures", "circle", "--preset", "thesis")
    assert code == 1
    assert "not completed: circle" in err and "NO" in out


def test_replay_json(capsys):
    code, out, _ = run(capsys, "replay", "--start", "10,90,0,100", "--actions", "0246", "--json", "-")
    assert code == 0
    document = json.loads(out)
    assert document["poses"][-1] == [20, 100, 10, 110]
    np.testing.assert_allclose(document["hand"], arm4_closed_form(document["poses"], 85, 55), atol=1e-5)


def test_reach_with_the_planner_is_labelled_not_learned(capsys):
    code, out, _ = run(capsys, "reach", "--goal", "40,20,90", "--start", "0,90,10,100",
                       "--solver", "planner", "--json", "-")
    record = json.loads(out)
    assert code == 0 and record["learned"] is False and record["solver"] == "planner"
    assert record["metrics"]["steps"] == record["metrics"]["optimal_steps"]


def test_listing_commands(capsys):
    code, out, _ = run(capsys, "rigs")
    assert code == 0 and "arm4" in out and "76000 states" in out
    code, out, _ = run(capsys, "figures", "--json")
    assert code == 0 and {f["name"] for f in json.loads(out)} >= {"circle", "bsline"}


@pytest.mark.parametrize("argv,message", [
    (["learn", "--figures", "nope"], "unknown figure 'nope'; known: bsline, circle"),
    (["learn", "--rig", "arm9", "--figures", "circle"], "known: arm2, arm4"),
    (["learn", "--figures", "circle", "--gamma", "2"], r"gamma = 2.0 is out of range: allowed [0, 1]"),
    (["learn", "--figures", "circle", "--episodes", "0"], "episodes = 0 is out of range"),
    (["replay", "--start", "0,0,0,0", "--actions", "019"], "position 3: '9'"),
    (["replay", "--start", "0,0", "--actions", "0"], "4 angles"),
    (["learn"], "name figures"),
    (["fly"], "invalid choice"),
])
def test_user_mistakes_are_one_line_and_exit_2(capsys, argv, message):
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert err.count("\n") == 1 and message in err and "Traceback" not in err


def test_help_exits_0(capsys):
    code, out, _ = run(capsys, "--help")
    assert code == 0 and "learn" in out and "replay" in out


def test_existing_output_is_kept(tmp_path, capsys):
    target = tmp_path / "kept.json"
    target.write_text("mine")
    code, _, err = run(capsys, "learn", "--figures", "quartercircle", "--json", str(target))
    assert code == 2 and "exists" in err and target.read_text() == "mine"
    code, _, _ = run(capsys, "learn", "--figures", "quartercircle", "--json", str(target), "--force")
    assert code == 0 and json.loads(target.read_text())["figure"]["name"] == "quartercircle"
