"""Reliability: every user mistake is a clear error that names the problem and
its place, refused before any work, and nothing is lost or half written.

Engine and command line (in process through `cli.main`, and a few runs as a
real subprocess to see what a user sees).  The panel's side is in
tests/blender/test_reliability.py; fuzzing in test_fuzz.py.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from armature_rl import alphabet as alphabet_module
from armature_rl import cli
from armature_rl.actions import ActionStringError, replay, validate_actions
from armature_rl.alphabet import LearningJob, Task
from armature_rl.errors import AlphabetFormatError, ArmatureRLError
from armature_rl.figures import figure_from_dict, load_figure
from armature_rl.knowledge import figure_record, load_alphabet, parse_alphabet, save_alphabet, write_text_safely
from armature_rl.learning import LearningParams, load_params
from armature_rl.rig import rig_from_dict

ROOT = Path(__file__).resolve().parents[2]
FIGURES = "bsline, circle, hline, quartercircle, semicircle, sline, vline"
FAR = {"name": "far", "kind": "polyline", "points": [[0, 0], [400, 0]]}


def run_cli(capsys, *argv) -> tuple[int, str, str]:
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def usage_line(code: int, err: str) -> str:
    """The one line of a user's mistake (exit code 2)."""
    assert code == 2, err
    lines = err.splitlines()
    assert len(lines) == 1, lines
    assert "Traceback" not in err
    return lines[0]


@pytest.fixture(scope="module")
def quarter_record(world4, arm4):
    job = LearningJob(world4, [Task(load_figure("quartercircle"))], LearningParams(solver="planner"), 0)
    return figure_record(job.run()[0], arm4)


@pytest.fixture
def no_learning(monkeypatch):
    """Fail the test if the command line starts any learning."""
    def refuse(*args, **kwargs):
        raise AssertionError("learning started")
    monkeypatch.setattr(alphabet_module.LearningJob, "advance", refuse)


# -- unknown names ------------------------------------------------------------------
def test_unknown_figure_and_preset_names_list_the_known_ones(capsys, no_learning):
    with pytest.raises(ArmatureRLError, match=f"unknown figure 'nope'; known: {FIGURES}"):
        load_figure("nope")
    with pytest.raises(ArmatureRLError, match="unknown learning preset 'nope'; known: thesis, tuned"):
        load_params("nope")
    line = usage_line(*run_cli(capsys, "learn", "--figures", "nope")[::2])
    assert line == f"armature_rl: unknown figure 'nope'; known: {FIGURES}"
    line = usage_line(*run_cli(capsys, "learn", "--figures", "circle", "--rig", "arm9")[::2])
    assert line == "armature_rl: unknown rig 'arm9'; known: arm2, arm4"
    line = usage_line(*run_cli(capsys, "replay", "--rig", "arm9", "--start", "0", "--actions", "0")[::2])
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
    with pytest.raises(ArmatureRLError, match=pattern):
        LearningJob(world4, [Task(figure_from_dict(FAR))], LearningParams(), 0)
    path = tmp_path / "far.json"
    path.write_text(json.dumps(FAR))
    out = tmp_path / "out.json"
    line = usage_line(*run_cli(capsys, "learn", "--figure-file", path, "--out", out)[::2])
    assert re.search(pattern, line), line
    assert not out.exists()


# -- action strings ------------------------------------------------------------------
def test_action_strings_name_position_and_character(arm2, arm4, tmp_path, capsys, quarter_record):
    # arm2 has 4 actions: the digit 4 is one past them.
    with pytest.raises(ActionStringError, match=r"position 4: '4' is not an action \(allowed: 0123\)"):
        replay(arm2, [0, 0], "0124")
    with pytest.raises(ActionStringError, match=r"position 2: U\+0000"):
        validate_actions("0\x00", arm4)
    with pytest.raises(ActionStringError, match=r"position 1: ' '"):
        validate_actions(" 0", arm4)
    with pytest.raises(ActionStringError, match="must be text"):
        validate_actions(12, arm4)
    code, _, err = run_cli(capsys, "replay", "--start", "0,0,0,0", "--actions", "0128")
    assert usage_line(code, err) == ("armature_rl: action string position 4: '8' is not an action "
                                     "(allowed: 01234567)")
    # The alphabet loader: the record's place, the position and the character.
    bad = json.loads(json.dumps(quarter_record))
    bad["actions"] = bad["actions"][:2] + "9" + bad["actions"][2:]
    bad["segments"][0]["actions"] = bad["segments"][0]["actions"][:2] + "9" + bad["segments"][0]["actions"][2:]
    document = {"format": "armature_rl.alphabet", "version": 1, "figures": [bad]}
    with pytest.raises(AlphabetFormatError, match=r"figures\[0\]\.actions: position 3: '9' is not an action"):
        parse_alphabet(document)


# -- alphabet files ------------------------------------------------------------------------
WRONG_TYPES = [
    (("figure", "name"), 3, r"figures\[0\]\.figure\.name: expected text, got a number"),
    (("figure", "vertices"), "x", r"figures\[0\]\.figure\.vertices: expected a list"),
    (("figure", "vertices", 1), [1, 2], r"figures\[0\]\.figure\.vertices\[1\]: expected 3 numbers"),
    (("start_pose", 0), "0", r"figures\[0\]\.start_pose\[0\]: expected a number, got text"),
    (("start_pose",), [0, 0], r"figures\[0\]\.start_pose: expected 4 numbers"),
    (("actions",), ["0"], r"figures\[0\]\.actions: expected text, got a list"),
    (("segments", 0, "reached"), 1, r"figures\[0\]\.segments\[0\]\.reached: expected true or false"),
    (("metrics", "steps"), "9", r"figures\[0\]\.metrics\.steps: expected a whole number, got text"),
    (("metrics", "steps"), 2.5, r"figures\[0\]\.metrics\.steps: expected a whole number"),
    (("metrics", "steps"), 10**12, r"figures\[0\]\.metrics\.steps: must be from 0 to"),
    (("metrics", "max_vertex_error"), True, r"figures\[0\]\.metrics\.max_vertex_error: expected a number"),
    (("metrics", "optimal_steps"), -4, r"figures\[0\]\.metrics\.optimal_steps: must be from 0"),
    (("seed",), 2**40, r"figures\[0\]\.seed: must be from 0 to 2147483647"),
    (("seed",), True, r"figures\[0\]\.seed: expected a whole number, got true/false"),
    (("rig",), [], r"figures\[0\]\.rig: expected an object, got a list"),
    (("rig", "links", 0), None, r"figures\[0\]\.rig\.links\[0\]: expected a number, got null"),
    (("params", "alpha"), float("nan"), r"figures\[0\]\.params\.alpha: expected a finite number"),
    (("poses", 3, 1), float("inf"), r"figures\[0\]\.poses\[3\]\[1\]: expected a finite number"),
    (("hand", 0, 0), 10**400, r"figures\[0\]\.hand\[0\]\[0\]: expected a finite number"),
]


@pytest.mark.parametrize("path,value,message", WRONG_TYPES, ids=[".".join(map(str, c[0])) for c in WRONG_TYPES])
def test_alphabet_fields_of_the_wrong_type_are_named_by_place(quarter_record, tmp_path, path, value, message):
    record = json.loads(json.dumps(quarter_record))
    target = record
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    document = {"format": "armature_rl.alphabet", "version": 1, "figures": [record]}
    with pytest.raises(AlphabetFormatError, match=message):
        parse_alphabet(document)
    # The same from a file (json writes NaN/Infinity, which its reader accepts); the file is kept.
    file = tmp_path / "bad.json"
    file.write_text(json.dumps(document))
    before = file.read_bytes()
    with pytest.raises(AlphabetFormatError, match=message.replace(r"figures\[0\]", r"bad\.json: figures\[0\]")):
        load_alphabet(file)
    assert file.read_bytes() == before


@pytest.mark.parametrize("content,message", [
    (b"\xff\xfe\x00garbage", "cannot be read"),
    (b"", "not valid JSON at line 1, column 1"),
    (b"[" * 100_000 + b"]" * 100_000, "nested too deeply"),
    (b'{"format": "armature_rl.alphabet", "version": ' + b"9" * 5000 + b"}", "cannot be read"),
    (b'{"format": "armature_rl.alphabet", "version": true, "figures": []}', "unknown alphabet version True"),
    (b'{"format": "armature_rl.alphabet", "version": 2, "figures": []}', "unknown alphabet version 2"),
    (b'{"format": "armature_rl.alphabet", "version": 1}', "'figures' must be a list, got null"),
    (b'{"format": "something else", "version": 1, "figures": []}', "'format' must be"),
])
def test_alphabet_files_that_are_not_alphabets(tmp_path, content, message):
    file = tmp_path / "bad.json"
    file.write_bytes(content)
    with pytest.raises(AlphabetFormatError, match=message):
        load_alphabet(file)
    assert file.read_bytes() == content


def test_deeply_nested_record_is_refused(quarter_record):
    record = json.loads(json.dumps(quarter_record))
    deep: list = []
    record["params"]["extra"] = deep
    for _ in range(200):
        deep.append([])
        deep = deep[0]
    with pytest.raises(AlphabetFormatError, match="nested more than"):
        parse_alphabet({"format": "armature_rl.alphabet", "version": 1, "figures": [record]})


# -- hyperparameters and long runs ---------------------------------------------------------
@pytest.mark.parametrize("option,value,allowed", [
    ("--alpha", "0", r"alpha = 0.0 is out of range: allowed (0, 1]"),
    ("--alpha", "1.01", r"alpha = 1.01 is out of range: allowed (0, 1]"),
    ("--gamma", "-0.5", r"gamma = -0.5 is out of range: allowed [0, 1]"),
    ("--gamma", "2", r"gamma = 2.0 is out of range: allowed [0, 1]"),
    ("--episodes", "0", "episodes = 0 is out of range: allowed a whole number >= 1"),
    ("--episodes", "-5", "episodes = -5 is out of range: allowed a whole number >= 1"),
    ("--tolerance", "-0.1", "tolerance = -0.1 is out of range: allowed >= 0"),
    ("--seed", "-1", "seed must be a whole number from 0 to 2147483647"),
    ("--seed", str(2**31), "seed must be a whole number from 0 to 2147483647"),
])
def test_cli_hyperparameters_out_of_range(capsys, no_learning, option, value, allowed):
    code, out, err = run_cli(capsys, "learn", "--figures", "quartercircle", option, value)
    assert usage_line(code, err).startswith(f"armature_rl: {allowed}")
    assert out == ""


def test_long_runs_are_announced_with_an_estimate(world4, capsys, monkeypatch):
    params = LearningParams(episodes=1_000_000, step_cap=100)
    job = LearningJob(world4, [Task(load_figure("circle"))], params, 0)
    assert job.is_long
    assert job.estimated_seconds == pytest.approx(12 * 1_000_000 * 100 / alphabet_module.ESTIMATED_TRANSITIONS_PER_SECOND)
    short = LearningJob(world4, [Task(load_figure("quartercircle"))], LearningParams(episodes=20), 0)
    assert not short.is_long and short.estimated_seconds < 1
    # The planner's time does not grow with the episodes.
    planner = LearningJob(world4, [Task(load_figure("circle"))], LearningParams(episodes=1_000_000, solver="planner"), 0)
    assert not planner.is_long
    # The command line prints a note before it starts (any run is "long" here).
    monkeypatch.setattr(alphabet_module, "LONG_RUN_SECONDS", -1.0)
    code, _, err = run_cli(capsys, "learn", "--figures", "quartercircle", "--episodes", "3")
    assert code in (0, 1)
    assert re.match(r"note: this run may take about \d+ s\n", err), err


# -- state spaces too large for memory --------------------------------------------------------
def test_state_space_too_large_is_refused_with_its_memory(arm4, capsys, no_learning):
    with pytest.raises(ArmatureRLError, match=r"9,460,135,321 states .* about [\d.]+ GiB"):
        arm4.with_step(0.5)
    line = usage_line(*run_cli(capsys, "learn", "--figures", "circle", "--step", "0.5")[::2])
    assert re.search(r"rig 'arm4' has 9,460,135,321 states \(181 x 361 x 481 x 301\); .* GiB", line)
    line = usage_line(*run_cli(capsys, "replay", "--step", "1e-320", "--start", "0,0,0,0", "--actions", "")[::2])
    assert "coarser step" in line
    # Many joints: counts too big for a 64-bit product are still refused.
    for count in (8, 12, 18):
        joints = [{"name": f"j{k}", "min": 0, "max": 180, "step": 1} for k in range(count)]
        with pytest.raises(ArmatureRLError, match="GiB"):
            rig_from_dict({"id": "many", "joints": joints, "dh": [{"a": 1}] * count})
    joints = [{"name": f"j{k}", "min": 0, "max": 10, "step": 10} for k in range(19)]
    with pytest.raises(ArmatureRLError, match="at most 18"):
        rig_from_dict({"id": "many", "joints": joints, "dh": [{"a": 1}] * 19})


# -- output paths ----------------------------------------------------------------------
def test_outputs_are_checked_before_any_work(tmp_path, capsys, no_learning):
    existing = tmp_path / "existing.json"
    existing.write_text("keep me")
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    for option in ("--json", "--out"):
        line = usage_line(*run_cli(capsys, "learn", "--figures", "circle", option, existing)[::2])
        assert line.startswith(f"armature_rl: {existing} exists and is kept") and "--force" in line
        line = usage_line(*run_cli(capsys, "learn", "--figures", "circle", option, blocker / "x.json")[::2])
        assert "is a file, not a folder" in line
        line = usage_line(*run_cli(capsys, "learn", "--figures", "circle", option, tmp_path / "no" / "x.json")[::2])
        assert "does not exist" in line
        line = usage_line(*run_cli(capsys, "learn", "--figures", "circle", option, tmp_path, "--force")[::2])
        assert "is a folder" in line
    line = usage_line(*run_cli(capsys, "reach", "--goal", "0,0,0", "--json", existing)[::2])
    assert "exists" in line
    line = usage_line(*run_cli(capsys, "replay", "--start", "0,0,0,0", "--actions", "0", "--json", existing)[::2])
    assert "exists" in line
    assert existing.read_text() == "keep me"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file", "existing.json"]


def test_force_overwrites_and_the_engine_refuses_alike(tmp_path, capsys, quarter_record):
    existing = tmp_path / "existing.json"
    existing.write_text("old")
    code, _, _ = run_cli(capsys, "learn", "--figures", "quartercircle", "--solver", "planner",
                         "--out", existing, "--force")
    assert code == 0 and load_alphabet(existing)[0]["figure"]["name"] == "quartercircle"
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    for target, message in ((blocker / "x.json", "is a file, not a folder"),
                            (tmp_path / "missing" / "x.json", "does not exist"),
                            (str(tmp_path / "nul\x00.json"), "NUL")):
        with pytest.raises(ArmatureRLError, match=message):
            save_alphabet(target, [quarter_record])
    with pytest.raises(ArmatureRLError, match="exists"):
        write_text_safely(existing, "new")
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".armrl-")]  # no temporary left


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
def test_user_mistakes_are_one_line_and_exit_2(capsys, argv):
    code, out, err = run_cli(capsys, *argv)
    line = usage_line(code, err)
    assert line.startswith("armature_rl")


def test_no_traceback_in_a_real_process(tmp_path):
    far = tmp_path / "far.json"
    far.write_text(json.dumps(FAR))
    for argv in (["learn", "--figure-file", str(far)], ["learn", "--figures", "circle", "--step", "0.5"],
                 ["replay", "--start", "0,0,0,0", "--actions", "01x"]):
        done = subprocess.run([sys.executable, "-m", "armature_rl", *argv], cwd=ROOT, capture_output=True,
                              text=True, timeout=60, env=dict(os.environ, PYTHONPATH=str(ROOT)))
        assert done.returncode == 2, (argv, done.stderr)
        assert len(done.stderr.splitlines()) == 1 and "Traceback" not in done.stderr, done.stderr


# -- safety ---------------------------------------------------------------------------------
FORBIDDEN = re.compile(
    r"^\s*(import|from)\s+(pickle|cPickle|dill|marshal|shelve|urllib|socket|http|requests|ftplib)\b"
    r"|\b(pickle|marshal|shelve|socket|urllib)\.|\b(eval|exec|compile|__import__)\("
)


def test_sources_use_no_code_loading_or_network_modules():
    sources = sorted((ROOT / "armature_rl").rglob("*.py")) + sorted((ROOT / "operators").rglob("*.py"))
    sources += sorted((ROOT / "ui").rglob("*.py")) + [ROOT / "__init__.py"]
    assert len(sources) > 15
    found = []
    for path in sources:
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
            code = line.split("#", 1)[0]
            if FORBIDDEN.search(code):
                found.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()}")
    assert found == []


def test_engine_never_imports_bpy():
    # (numpy itself imports pickle, so the data-loader check is the source scan above.)
    names = sorted(p.stem for p in (ROOT / "armature_rl").glob("*.py") if p.stem not in ("__init__", "__main__"))
    script = (
        "import importlib, sys\n"
        f"for name in {names!r}:\n"
        "    importlib.import_module('armature_rl.' + name)\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('bpy', '_bpy', 'bpy_extras', 'mathutils',"
        " 'addon_utils', 'socket', 'http'))\n"
        "print(repr(bad))\n"
    )
    done = subprocess.run([sys.executable, "-I", "-c", f"import sys; sys.path.insert(0, {str(ROOT)!r})\n" + script],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"
    assert len(names) >= 10
