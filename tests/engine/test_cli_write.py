"""``python -m armature_rl write``: a text learned and printed as its record; every mistake one
line and exit code 2, refused before any learning; an incomplete text exit code 1."""

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from armature_rl.core.actions import replay
from armature_rl.files.record_checks import validate_record
from armature_rl.core.rig_file import load_rig
from armature_rl.writing.text_job import TEXT_SPECS, TextOptions

from .test_cli import run, usage_line

ROOT = Path(__file__).resolve().parents[2]
NO_GLYPH = "glyph set 'single_stroke' has no glyph for 'É' (character 2 of 'HÉ')"


def test_write_json_to_stdout_is_the_texts_record(capsys):
    code, out, err = run(capsys, "write", "HI", "--json", "-")
    assert code == 0, err
    record = validate_record(json.loads(out))  # standard output holds the record and nothing else
    assert record["text"] == "HI" and record["figure"]["definition"]["kind"] == "text"
    assert record["metrics"]["complete"] is True
    assert [letter["char"] for letter in record["letters"]] == ["H", "I"]
    assert len(record["pen"]) == len(record["poses"]) == len(record["actions"]) + 1
    assert record["params"]["method"] == "corridor"  # the fine preset, by default
    assert record["figure"]["definition"]["options"] == TextOptions().to_dict()
    rig = load_rig("arm4").with_step(record["rig"]["step_deg"])
    _, hand = replay(rig, record["start_pose"], record["actions"])
    np.testing.assert_allclose(hand, record["hand"], atol=1e-5)
    assert "Traceback" not in err


def test_write_to_a_file_prints_the_tables(tmp_path, capsys):
    target = tmp_path / "i.json"
    code, out, _ = run(capsys, "write", "I", "--letter-height", "15", "--lift", "6", "--json", target)
    assert code == 0
    record = validate_record(json.loads(target.read_text()))
    assert record["figure"]["definition"]["height"] == 15
    assert record["figure"]["definition"]["options"]["lift"] == 6
    assert re.search(r"^letter\s+line\s+path max\s+path mean\s+strokes max\s+contact$", out, re.M)
    assert re.search(r"^I\s+1\s+\d\.\d\d\s+\d\.\d\d\s+\d\.\d\d\s+\d+%$", out, re.M)
    assert "stray chalk with the pen up: no" in out


def test_an_incomplete_text_is_a_failed_run(capsys):
    # The thesis's learner, one episode, no restarts: the strokes are not all reached (fine's second ways
    # and the segments' second way would reach them).
    code, out, err = run(capsys, "write", "I", "--preset", "thesis", "--episodes", "1", "--restarts", "0",
                         "--backtracks", "0", "--json", "-")
    assert code == 1
    assert "not completed: I" in err
    assert json.loads(out)["metrics"]["complete"] is False  # the record is still written


def test_a_typed_backslash_n_breaks_the_line(capsys, no_learning):
    # Out of reach on purpose: the message tells the block's size, two lines high, before any learning.
    line = usage_line(*run(capsys, "write", "I\\nI", "--letter-height", "40", "--centre-across", "110")[::2])
    height = (1 + TextOptions().line_spacing) * 40  # cap height, then a line's pitch
    assert re.match(rf"armature_rl: 'I\\nI' at height 40 needs 0 x {height:.0f} units; ", line), line


def test_a_letter_without_a_glyph_is_one_line_and_exit_2(capsys, no_learning, tmp_path):
    target = tmp_path / "out.json"
    code, out, err = run(capsys, "write", "HÉ", "--json", target)
    assert usage_line(code, err) == f"armature_rl: {NO_GLYPH}"
    assert out == "" and not target.exists()


def test_too_large_a_letter_height_says_the_largest_that_fits(capsys, no_learning):
    line = usage_line(*run(capsys, "write", "HI", "--letter-height", "40", "--centre-across", "110")[::2])
    match = re.fullmatch(r"armature_rl: 'HI' at height 40 needs 38 x 40 units; \d+ of its points are up to "
                         r"[\d.]+ units beyond the reach of rig 'arm4': the largest height that fits is ([\d.]+)", line)
    assert match, line
    assert 5 < float(match.group(1)) < 40
    line = usage_line(*run(capsys, "write", "HI", "--letter-height", "200")[::2])
    assert line == ("armature_rl: the word 'HI' is 236.0 units wide at height 200, "
                    "wider than the maximum line width 110: the largest letter height that fits the line is "
                    "93.2, or give a wider line")


@pytest.mark.parametrize("argv,message", [
    (["HI", "--lift", "1"], "the pen-up lift 1 must be more than the contact distance 1, or the chalk would "
                            "touch the board between strokes"),
    (["HI", "--lift", "61"], "lift = 61.0 is out of range: allowed (0, 60]"),
    (["HI", "--letter-height", "0"], "letter_height = 0.0 is out of range: allowed (0, 1000]"),
    (["HI", "--letter-height", "nan"], "letter_height must be a number, got nan"),
    (["HI", "--line-spacing", "0"], "line_spacing = 0.0 is out of range: allowed (0, 10]"),
    (["HI", "--letter-spacing", "-1"], "letter_spacing = -1.0 is out of range"),
    (["HI", "--line-width", "20"],
     "the word 'HI' is 23.6 units wide at height 20, wider than the maximum line width 20"),
    (["HI", "--align", "middle"], "argument --align: invalid choice: 'middle'"),
    (["HI", "--glyphs", "nope"], "unknown glyph set 'nope'; known: single_stroke"),
    (["HI", "--rig", "arm2"], "rig 'arm2' has no board (board_z): it cannot write"),
    ([" \\n "], "has nothing to write"),
    ([], "the following arguments are required: text"),
])
def test_text_mistakes_are_one_line_and_exit_2_before_any_learning(capsys, no_learning, argv, message):
    code, out, err = run(capsys, "write", *argv)
    assert message in usage_line(code, err)
    assert out == ""


def test_the_lift_is_checked_against_the_runs_contact_distance(capsys, no_learning):
    line = usage_line(*run(capsys, "write", "HI", "--lift", "3", "--contact", "3")[::2])
    assert "the pen-up lift 3 must be more than the contact distance 3" in line
    with pytest.raises(AssertionError, match="learning started"):  # above it: accepted, and learning begins
        run(capsys, "write", "HI", "--lift", "0.5", "--contact", "0.4")


def test_an_existing_output_is_kept_before_any_learning(tmp_path, capsys, no_learning):
    target = tmp_path / "kept.json"
    target.write_text("mine")
    line = usage_line(*run(capsys, "write", "HI", "--json", target)[::2])
    assert "exists and is kept" in line and target.read_text() == "mine"


def test_write_help_lists_the_text_options(capsys):
    code, out, _ = run(capsys, "write", "--help")
    assert code == 0
    text = " ".join(out.split())
    for spec in TEXT_SPECS:
        assert spec.cli in text, spec.name
    assert "--glyphs" in text and "--preset" in text and "backslash n" in text


def test_a_missing_glyph_as_a_user_sees_it():
    done = subprocess.run([sys.executable, "-m", "armature_rl", "write", "HÉ"], cwd=ROOT,
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr == f"armature_rl: {NO_GLYPH}\n"
