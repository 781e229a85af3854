"""The command line: what a user sees, every mistake one line and exit code 2,
refused before any work, and nothing lost or half written.  In process
through `cli.main`, and a few runs as a real subprocess."""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from armature_rl.drawing import budget, job as job_module
from armature_rl.core import world as world_module
from armature_rl.cli import main
from armature_rl.core.params import PARAM_SPECS, load_params
from armature_rl.files.records import load_alphabet

from .oracles import arm4_closed_form

ROOT = Path(__file__).resolve().parents[2]
FIGURES = "bsline, circle, hline, quartercircle, semicircle, sline, vline"
FAR = {"name": "far", "kind": "polyline", "points": [[0, 0], [400, 0]]}


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def usage_line(code: int, err: str) -> str:
    """The one line of a user's mistake (exit code 2)."""
    assert code == 2, err
    lines = err.splitlines()
    assert len(lines) == 1, lines
    assert "Traceback" not in err
    return lines[0]


@pytest.fixture
def no_tables(monkeypatch, no_learning):
    """Fail the test if the command line computes any grid's hand positions."""
    def refuse(*args, **kwargs):
        raise AssertionError("hand positions computed")

    monkeypatch.setattr(world_module.GridWorld, "tile", refuse)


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
    (["learn", "--figures", "circle", "--episodes", "0"],
     "episodes = 0 is out of range: allowed a whole number from 1 to 1000000"),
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


def test_learning_options_are_made_from_the_specs(capsys):
    code, out, _ = run(capsys, "learn", "--help")
    assert code == 0
    text = " ".join(out.split())
    for spec in PARAM_SPECS:
        assert spec.cli in text, spec.name
        if spec.kind != "choice":
            assert spec.allowed in text, spec.name
    assert "--seed SEED" in text and "a whole number from 0 to 2147483647" in text


@pytest.mark.parametrize("option,value,allowed", [
    ("--alpha", "0", r"alpha = 0.0 is out of range: allowed (0, 1]"),
    ("--alpha", "1.01", r"alpha = 1.01 is out of range: allowed (0, 1]"),
    ("--gamma", "-0.5", r"gamma = -0.5 is out of range: allowed [0, 1]"),
    ("--gamma", "2", r"gamma = 2.0 is out of range: allowed [0, 1]"),
    ("--episodes", "0", "episodes = 0 is out of range: allowed a whole number from 1 to 1000000"),
    ("--episodes", "-5", "episodes = -5 is out of range: allowed a whole number from 1 to 1000000"),
    ("--step-cap", str(10**12), "step_cap = 1000000000000 is out of range: allowed a whole number from 1 to 100000"),
    ("--restarts", "1000", "restarts = 1000 is out of range: allowed a whole number from 0 to 100"),
    ("--tolerance", "-0.1", "tolerance = -0.1 is out of range: allowed [0, 1000]"),
    ("--goal-reward", "1e300", "goal_reward = 1e+300 is out of range: allowed [-1000000, 1000000]"),
    ("--slack", "-2", "slack = -2.0 is out of range: allowed [0, 1000], or none (null in JSON)"),
    ("--alpha", "nan", "alpha must be a number, got nan"),
    ("--seed", "-1", "seed = -1 is out of range: allowed a whole number from 0 to 2147483647"),
    ("--seed", str(2**31), "seed = 2147483648 is out of range: allowed a whole number from 0 to 2147483647"),
])
def test_out_of_range_values_are_refused_before_any_work(capsys, no_tables, option, value, allowed):
    code, out, err = run(capsys, "learn", "--figures", "quartercircle", option, value)
    assert usage_line(code, err) == f"armature_rl: {allowed}"
    assert out == ""


@pytest.mark.parametrize("option,value,message", [
    ("--step-cap", "1e12", "argument --step-cap: expected a whole number (a whole number from 1 to 100000), got '1e12'"),
    ("--episodes", "x", "argument --episodes: expected a whole number"),
    ("--gamma", "0.5.1", "argument --gamma: expected a number ([0, 1])"),
    ("--q-init", "one", "argument --q-init: invalid choice: 'one'"),
])
def test_values_that_are_not_numbers_name_the_option(capsys, no_tables, option, value, message):
    code, _, err = run(capsys, "learn", "--figures", "quartercircle", option, value)
    assert message in usage_line(code, err)


def test_a_panel_float_learns_the_same_strings_as_the_typed_value(capsys):
    strings = []
    for gamma in ("0.9", "0.8999999761581421"):
        # tuned: the strings of a gamma read as another float would differ there too, in a fifth of fine's time
        code, out, _ = run(capsys, "learn", "--preset", "tuned", "--figures", "hline,sline", "--gamma", gamma,
                           "--seed", "1", "--json", "-")
        document = json.loads(out)
        assert code == 0 and all(f["params"]["gamma"] == 0.9 for f in document["figures"])
        strings.append([f["actions"] for f in document["figures"]])
    assert strings[0] == strings[1]


def test_a_long_run_says_how_long_it_has_left_once_it_can_tell(capsys, monkeypatch):
    # Any run is "long" here, and tells once it has run a moment: from what it has done, not before.
    monkeypatch.setattr(job_module, "LONG_RUN_SECONDS", -1.0)
    monkeypatch.setattr(job_module, "REMAINING_AFTER", 0.0)
    code, _, err = run(capsys, "learn", "--preset", "tuned", "--figures", "circle", "--episodes", "3000")
    assert code in (0, 1)
    lines = err.splitlines()
    notes = [line for line in lines if line.startswith("note:")]
    assert len(notes) == 1 and re.fullmatch(r"note: about \d+ s left", notes[0]), err
    assert lines.index(notes[0]) > 0  # after the run began


def test_action_strings_name_position_and_character(capsys):
    code, _, err = run(capsys, "replay", "--start", "0,0,0,0", "--actions", "0128")
    assert usage_line(code, err) == ("armature_rl: action string position 4: '8' is not an action "
                                     "(allowed: 01234567)")


def test_slack_and_initial_q_options(capsys):
    code, out, _ = run(capsys, "learn", "--preset", "tuned", "--figures", "quartercircle", "--slack", "none",
                       "--q-init", "zero", "--episodes", "20", "--json", "-")
    record = json.loads(out)
    assert record["params"]["slack"] is None and record["params"]["q_init"] == "zero"
    assert all(s["goal_radius"] == 5.0 for s in record["segments"])
    code, out, _ = run(capsys, "learn", "--preset", "tuned", "--figures", "quartercircle", "--slack", "0.5",
                       "--solver", "planner", "--json", "-")
    record = json.loads(out)
    assert record["params"]["slack"] == 0.5 and all(s["goal_radius"] < 5.0 for s in record["segments"])


# -- unknown names ------------------------------------------------------------------
def test_unknown_figure_and_preset_names_list_the_known_ones(capsys, no_learning):
    line = usage_line(*run(capsys, "learn", "--figures", "nope")[::2])
    assert line == f"armature_rl: unknown figure 'nope'; known: {FIGURES}"
    line = usage_line(*run(capsys, "learn", "--figures", "circle", "--preset", "nope")[::2])
    assert line == "armature_rl: unknown learning preset 'nope'; known: fine, thesis, tuned"
    line = usage_line(*run(capsys, "learn", "--figures", "circle", "--rig", "arm9")[::2])
    assert line == "armature_rl: unknown rig 'arm9'; known: arm2, arm4"
    line = usage_line(*run(capsys, "replay", "--rig", "arm9", "--start", "0", "--actions", "0")[::2])
    assert "known: arm2, arm4" in line


def test_cli_unknown_figure_as_a_user_sees_it():
    done = subprocess.run([sys.executable, "-m", "armature_rl", "learn", "--figures", "nope"], cwd=ROOT,
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr == f"armature_rl: unknown figure 'nope'; known: {FIGURES}\n"


# -- out of reach -------------------------------------------------------------------
def test_vertex_out_of_reach_names_vertex_distance_and_reach(world4, tmp_path, capsys, no_learning):
    distance = world4.nearest_state([400, 0, 63])[1]
    shown = f"{distance:.2f}"
    pattern = rf"figure 'far' vertex 2 \(400, 0, 63\) is out of reach: .* {shown} away.*reaches 140"
    path = tmp_path / "far.json"
    path.write_text(json.dumps(FAR))
    out = tmp_path / "out.json"
    line = usage_line(*run(capsys, "learn", "--figure-file", path, "--out", out)[::2])
    assert re.search(pattern, line), line
    assert not out.exists()


# -- state spaces too large for memory --------------------------------------------------------
def test_a_run_over_the_visited_state_budget_is_refused_with_its_estimate(capsys, no_learning):
    line = usage_line(*run(capsys, "learn", "--preset", "tuned", "--figures", "circle", "--step", "0.5",
                           "--episodes", "100000")[::2])
    assert re.search(r"may visit up to [\d,]+ of the 9,460,135,321 grid states .* GiB, over the budget", line)
    line = usage_line(*run(capsys, "replay", "--step", "1e-320", "--start", "0,0,0,0", "--actions", "")[::2])
    assert "argument --step: 1e-320 is out of range: allowed [0.25, 90] degrees" in line


# -- output paths ----------------------------------------------------------------------
def test_outputs_are_checked_before_any_work(tmp_path, capsys, no_learning):
    existing = tmp_path / "existing.json"
    existing.write_text("keep me")
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    for option in ("--json", "--out"):
        line = usage_line(*run(capsys, "learn", "--figures", "circle", option, existing)[::2])
        assert line.startswith(f"armature_rl: {existing} exists and is kept") and "--force" in line
        line = usage_line(*run(capsys, "learn", "--figures", "circle", option, blocker / "x.json")[::2])
        assert "is a file, not a folder" in line
        line = usage_line(*run(capsys, "learn", "--figures", "circle", option, tmp_path / "no" / "x.json")[::2])
        assert "does not exist" in line
        line = usage_line(*run(capsys, "learn", "--figures", "circle", option, tmp_path, "--force")[::2])
        assert "is a folder" in line
    line = usage_line(*run(capsys, "reach", "--goal", "0,0,0", "--json", existing)[::2])
    assert "exists" in line
    line = usage_line(*run(capsys, "replay", "--start", "0,0,0,0", "--actions", "0", "--json", existing)[::2])
    assert "exists" in line
    assert existing.read_text() == "keep me"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file", "existing.json"]


def test_force_overwrites_a_file_but_never_a_device_or_link(tmp_path, capsys):
    existing = tmp_path / "existing.json"
    existing.write_text("old")
    code, _, _ = run(capsys, "learn", "--figures", "quartercircle", "--solver", "planner",
                         "--out", existing, "--force")
    assert code == 0 and load_alphabet(existing)[0]["figure"]["name"] == "quartercircle"
    link = tmp_path / "link.json"
    link.symlink_to(existing)
    for target in ("/dev/null", link):
        line = usage_line(*run(capsys, "learn", "--figures", "quartercircle", "--json", target, "--force")[::2])
        assert "is not a regular file" in line or "is a symbolic link" in line
    assert link.is_symlink()


# -- no traceback for a user's mistake ------------------------------------------------------
MISTAKES = [
    ["learn"],
    ["learn", "--figures", "circle", "--links", "a,b"],
    ["learn", "--figures", "circle", "--links", "0,55"],
    ["learn", "--figures", "circle", "--step", "7"],
    ["learn", "--figures", "circle", "--preset", "nope"],
    ["learn", "--figure-file", "/nonexistent/f.json"],
    ["learn", "--figure-file", "."],
    ["learn", "--figures", "circle", "--json", "x\x00.json"],
    ["reach", "--goal", "1,2"],
    ["reach", "--goal", "1,2,nan"],
    ["replay", "--start", "5,0,0,0", "--actions", "0"],
    ["replay", "--start", "0,0", "--actions", "0"],
    ["replay", "--start", "0,0,0,0", "--actions", "0", "--action-map", "0=zz+"],
    ["replay", "--start", "0,0,0,0", "--actions", "0\u2028x"],
    ["nope"],
    [],
]


@pytest.mark.parametrize("argv", MISTAKES, ids=[" ".join(a)[:40] or "empty" for a in MISTAKES])
def test_more_mistakes_are_one_line_and_exit_2(capsys, argv):
    code, out, err = run(capsys, *argv)
    line = usage_line(code, err)
    assert line.startswith("armature_rl")


def test_no_traceback_in_a_real_process(tmp_path):
    far = tmp_path / "far.json"
    far.write_text(json.dumps(FAR))
    for argv in (["learn", "--figure-file", str(far)], ["learn", "--preset", "tuned", "--figures", "circle", "--step", "0.5",
                                                             "--episodes", "100000"],
                 ["replay", "--start", "0,0,0,0", "--actions", "01x"]):
        done = subprocess.run([sys.executable, "-m", "armature_rl", *argv], cwd=ROOT, capture_output=True,
                              text=True, timeout=60, env=dict(os.environ, PYTHONPATH=str(ROOT)))
        assert done.returncode == 2, (argv, done.stderr)
        assert len(done.stderr.splitlines()) == 1 and "Traceback" not in done.stderr, done.stderr


def test_the_memory_estimate_is_shown_before_learning_starts(capsys, no_learning, world4):
    # From the numbers the budget check judges, on stderr, before the first slice of learning.
    with pytest.raises(AssertionError, match="learning started"):
        main(["learn", "--preset", "tuned", "--figures", "circle"])
    visited, need = budget.memory_estimate(world4, load_params("tuned"), 12, 1)
    assert visited == min(76_000, (12 + 6) * 150_000 + 13)
    assert capsys.readouterr().err == (
        f"this run may visit up to {visited:,} of the 76,000 grid states (12 segments of up to 150,000 "
        f"transitions, and up to 6 backtracks per figure): up to about {need / 2**20:.0f} MiB\n")
    with pytest.raises(AssertionError, match="learning started"):
        main(["learn", "--preset", "fine", "--figures", "circle"])
    assert re.fullmatch(r"the coarse pass may visit up to 76,000 of the 76,000 states of its 10 degree grid: "
                        r"up to about \d+ MiB; then each figure's corridor holds at most 5,000,000 states "
                        r"\(about \d+ MiB\)\n", capsys.readouterr().err)


def test_running_out_of_memory_is_one_line_and_exit_1(capsys, monkeypatch):
    def exhausted(self, seconds=0.03):
        raise MemoryError

    monkeypatch.setattr(job_module.LearningJob, "advance", exhausted)
    code, _out, err = run(capsys, "learn", "--figure", "quartercircle", "--preset", "tuned")
    assert code == 1 and "Traceback" not in err
    # After the memory estimate (printed before learning), one line says what happened and what to do.
    assert err.strip().splitlines()[-1] == ("armature_rl: out of memory: use a coarser --step, fewer --episodes "
                                            "or the corridor method")


def test_the_reused_parser_keeps_no_value_from_one_parse_to_the_next():
    """`main` without a parser reuses one (`cli.default_parser`): what a parse gave (an appended list, an
    option's value) is not in the next parse's namespace, and the parser is `make_parser`'s."""
    from armature_rl.cli import default_parser, make_parser

    parser = default_parser()
    assert default_parser() is parser
    first = parser.parse_args(["learn", "--figure-file", "a.json", "--figure-file", "b.json", "--seed", "5",
                               "--alpha", "0.25", "--force"])
    assert first.figure_file == ["a.json", "b.json"] and first.seed == 5 and first.alpha == 0.25
    again = parser.parse_args(["learn", "--figure-file", "c.json"])
    assert again.figure_file == ["c.json"] and first.figure_file == ["a.json", "b.json"]
    plain = parser.parse_args(["learn"])
    fresh = make_parser().parse_args(["learn"])
    assert vars(plain) == vars(fresh) and plain.figure_file is None and plain.seed == 0 and not plain.force
    assert parser.format_help() == make_parser().format_help()
