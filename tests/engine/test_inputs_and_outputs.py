"""Issue 14's examples in the engine: every output checked together before any work, nothing
written that its own loader would refuse, every command-line number in a documented range, text
that cannot be written again refused where it is read, and JSON read with a size cap."""

import copy
import json
import os
import threading

import pytest

from armature_rl.common import presets
from armature_rl.cli import main
from armature_rl.common.errors import AlphabetFormatError, ArmatureRLError
from armature_rl.drawing.figures import figure_from_dict, load_figure
from armature_rl.drawing.job import LearningJob
from armature_rl.drawing.tasks import Task
from armature_rl.core.params import LearningParams
from armature_rl.common.presets import read_json_file
from armature_rl.files.records import (
    alphabet_text,
    figure_record,
    load_alphabet,
    parse_alphabet,
    record_text,
    save_alphabet,
)
from armature_rl.files.record_checks import validate_record
from armature_rl.core.world import GridWorld

PLANNED = ("--figures", "quartercircle", "--preset", "tuned", "--solver", "planner")


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def usage_line(code, out, err) -> str:
    assert code == 2, err
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    return err.strip()


@pytest.fixture
def record(arm4):
    job = LearningJob(GridWorld(arm4), [Task(load_figure("quartercircle"))], LearningParams(solver="planner"), 0)
    job.run()
    return figure_record(job.results[0], arm4)


# -- 1. outputs, every combination, before any work ----------------------------------------
def test_one_file_named_twice_is_refused_however_spelled(tmp_path, capsys, no_learning, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sub").mkdir()
    (tmp_path / "via").symlink_to(tmp_path / "sub")
    spellings = [("x.json", "x.json"), ("x.json", "./x.json"), (str(tmp_path / "x.json"), "x.json"),
                 ("sub/y.json", "via/y.json"), ("sub/../x.json", "x.json")]
    for json_path, out_path in spellings:
        line = usage_line(*run(capsys, "learn", *PLANNED, "--json", json_path, "--out", out_path))
        assert line == f"armature_rl: --json and --out name the same file {out_path}"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sub", "via"] and not any((tmp_path / "sub").iterdir())


def test_a_hard_link_is_the_same_file_and_an_input_is_never_an_output(tmp_path, capsys, no_learning):
    first = tmp_path / "a.json"
    first.write_text("mine")
    os.link(first, tmp_path / "b.json")
    line = usage_line(*run(capsys, "learn", *PLANNED, "--json", first, "--out", tmp_path / "b.json", "--force"))
    assert "name the same file" in line
    figure = tmp_path / "f.json"
    figure.write_text(json.dumps({"name": "mine", "kind": "line", "start": [0, 60], "end": [20, 60], "vertices": 2}))
    line = usage_line(*run(capsys, "learn", "--figure-file", figure, "--out", figure, "--force"))
    assert line == f"armature_rl: --out {figure} is the file --figure-file reads: writing it would replace the input"
    assert first.read_text() == "mine" and json.loads(figure.read_text())["name"] == "mine"


@pytest.mark.parametrize("argv,message", [
    (["learn", *PLANNED, "--json", "-", "--out", "-"], "--out writes a file: name one ('-', standard output, is for --json)"),
    (["learn", *PLANNED, "--out", "-"], "--out writes a file"),
    (["reach", "--goal", "0,-100,0", "--json", "/dev/null"], "is not a regular file"),
    (["replay", "--start", "0,0,0,0", "--actions", "0", "--json", "/nonexistent/x.json"], "does not exist"),
])
def test_standard_output_and_bad_targets(capsys, no_learning, argv, message):
    assert message in usage_line(*run(capsys, *argv))


def test_json_to_standard_output_and_a_file_together(tmp_path, capsys):
    code, out, err = run(capsys, "learn", *PLANNED, "--json", "-", "--out", tmp_path / "a.json")
    assert code == 0, err
    assert json.loads(out)["figure"]["name"] == "quartercircle"
    assert load_alphabet(tmp_path / "a.json")[0]["figure"]["name"] == "quartercircle"


# -- 2. nothing written that the loader refuses -----------------------------------------
def test_a_figure_named_twice_is_refused_before_work(tmp_path, capsys, no_learning):
    line = usage_line(*run(capsys, "learn", "--figures", "quartercircle,quartercircle", "--out", tmp_path / "dup.json"))
    assert line == ("armature_rl: figure 'quartercircle' is named twice (by --figures or a --figure-file): "
                    "an alphabet holds each figure once")
    same = tmp_path / "q.json"
    same.write_text(json.dumps({"name": " quartercircle ", "kind": "line", "start": [0, 60], "end": [9, 60],
                                "vertices": 2}))
    assert "named twice" in usage_line(*run(capsys, "learn", "--figures", "quartercircle", "--figure-file", same))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["q.json"]


def test_writers_read_their_text_back_first(tmp_path, record):
    with pytest.raises(AlphabetFormatError, match="figures\\[1\\]: figure name 'quartercircle' appears twice"):
        save_alphabet(tmp_path / "dup.json", [record, copy.deepcopy(record)])
    with pytest.raises(AlphabetFormatError, match="figures\\[1\\]: figure name 'quartercircle' appears twice"):
        alphabet_text([record, record])
    broken = copy.deepcopy(record)
    broken["actions"] += "9"
    with pytest.raises(AlphabetFormatError, match="the record to write.actions: position"):
        record_text(broken)
    assert not any(tmp_path.iterdir())
    assert parse_alphabet(json.loads(alphabet_text([record])))[0] == json.loads(record_text(record))


# -- 3. every number in a documented range, refused while parsing ---------------------------
@pytest.mark.parametrize("argv,message", [
    (["learn", *PLANNED, "--links", "1e308,55"], "argument --links: 1e308 is out of range: allowed (0, 10000] thesis units"),
    (["learn", *PLANNED, "--links", "0,55"], "argument --links: 0 is out of range"),
    (["reach", "--goal", "1e308,0,0"], "argument --goal: 1e308 is out of range: allowed [-1e+06, 1e+06] thesis units"),
    (["reach", "--goal", "0,0,0", "--start", "0,inf,0,0"], "argument --start: inf is out of range"),
    (["replay", "--start", "1e308,0,0,0", "--actions", "0"], "argument --start: 1e308 is out of range: allowed "
                                                             "[-360, 360] degrees"),
    (["replay", "--start", "0,0,0,0", "--actions", "0", "--step", "1e308"],
     "argument --step: 1e308 is out of range: allowed [0.25, 90] degrees"),
    (["replay", "--start", "0,0,0,0", "--actions", "0", "--step", "5,5"], "argument --step: expected a number"),
    (["learn", *PLANNED, "--step-cap", "1e12"], "argument --step-cap: expected a whole number"),
    (["learn", *PLANNED, "--step-cap", str(10**12)], "step_cap = 1000000000000 is out of range"),
])
def test_numbers_out_of_range(capsys, no_learning, argv, message):
    assert message in usage_line(*run(capsys, *argv))


def test_the_ranges_are_in_the_help(capsys):
    for command, words in (("learn", ["(0, 10000] thesis units"]), ("reach", ["[-1e+06, 1e+06] thesis units",
                                                                              "[-360, 360] degrees"]),
                           ("replay", ["[0.25, 90] degrees"])):
        code, out, _ = run(capsys, command, "--help")
        assert code == 0 and all(word in " ".join(out.split()) for word in words), command


# -- 4. text and types a loader accepts but cannot use later ----------------------------------
SURROGATE = '"\\ud800"'


def test_a_lone_surrogate_is_refused_where_it_is_read(tmp_path, capsys, record, no_learning):
    figure = tmp_path / "f.json"
    figure.write_text('{"name": "a\\ud800", "kind": "line", "start": [0, 60], "end": [9, 60], "vertices": 2}')
    line = usage_line(*run(capsys, "learn", "--figure-file", figure))
    assert line == (f"armature_rl: {figure}: name: text 'a\\ud800' holds '\\ud800', a lone surrogate escape, "
                    f"which is not a character")
    alphabet = tmp_path / "a.json"
    alphabet.write_text(alphabet_text([record]).replace('"solver": "planner"', f'"solver": {SURROGATE}', 1))
    with pytest.raises(AlphabetFormatError, match=r"a.json: figures\[0\].params.solver: text '\\ud800' holds"):
        load_alphabet(alphabet)
    preset = tmp_path / "learning"
    preset.mkdir()
    (preset / "mine.json").write_text('{"name": "x", "description": ' + SURROGATE + '}')
    with pytest.raises(ArmatureRLError, match="mine.json: description: text"):
        presets.load_preset("learning", "mine", [tmp_path])
    (preset / "key.json").write_text('{"\\udfff": 1}')
    with pytest.raises(ArmatureRLError, match="key.json: a key in the document: text"):
        read_json_file(preset / "key.json")
    damaged = json.loads(record_text(record))
    damaged["figure"]["name"] = "q\ud800"
    with pytest.raises(AlphabetFormatError, match=r"figure.figure.name: text 'q\\ud800'"):
        validate_record(damaged)
    with pytest.raises(ArmatureRLError, match="a figure: name: text"):
        figure_from_dict({"name": "b\udc00", "kind": "line", "start": [0, 0], "end": [1, 0], "vertices": 2})


@pytest.mark.parametrize("change,message", [
    (lambda r: r["rig"].update(links=["85", 55]), r"rig.links\[0\]: expected a number, got text"),
    (lambda r: r["rig"].update(step_deg="10"), "rig.step_deg: expected a number or null, got text"),
    (lambda r: r["rig"].update(step_deg=0), "rig.step_deg: must be a positive angle"),
    (lambda r: r["rig"].update(board_z="63"), "rig.board_z: expected a number or null, got text"),
    (lambda r: r["rig"].update(links=[-85, 55]), r"rig.links\[0\]: must be a positive length"),
    (lambda r: r["rig"]["joints"][0].update(min="0"), r"rig.joints\[0\].min: expected a number"),
    (lambda r: r["rig"].update(joints=[]), "rig.joints: needs at least one joint"),
    (lambda r: r["params"].update(contact="1"), "params.contact: contact must be a number, got '1'"),
    (lambda r: r["params"].update(gamma=7), "params.gamma: gamma = 7 is out of range"),
    (lambda r: r["segments"][0].update(start_pose=[0, "90", 0, 0]), r"segments\[0\].start_pose\[1\]: expected"),
    (lambda r: r["metrics"].update(complete="yes"), "metrics.complete: expected true or false"),
    (lambda r: r["figure"].update(name="n" * 64), "figure.name: 'nnnnnnnnnnnnnnnnnnnn'... is longer than Blender's 63 bytes"),
])
def test_record_fields_of_the_wrong_type_are_named(record, change, message):
    change(record)
    with pytest.raises(AlphabetFormatError, match=message):
        validate_record(record)


def test_a_figure_name_longer_than_blender_holds_is_refused_before_work(tmp_path, capsys, no_learning):
    figure = tmp_path / "f.json"
    figure.write_text(json.dumps({"name": "é" * 32, "kind": "line", "start": [0, 60], "end": [9, 60], "vertices": 2}))
    assert "is longer than Blender's 63 bytes" in usage_line(*run(capsys, "learn", "--figure-file", figure))


# -- 5. input size ---------------------------------------------------------------------
def test_an_endless_device_is_read_with_a_cap(capsys):
    with pytest.raises(ArmatureRLError, match="/dev/zero: gives more than a JSON file here may hold "
                                              r"\(67,108,864 bytes\)"):
        read_json_file("/dev/zero")


def test_a_fifo_that_never_ends_is_read_with_a_cap(tmp_path):
    fifo = tmp_path / "endless"
    os.mkfifo(fifo)

    def write_forever():
        try:
            with open(fifo, "wb") as stream:
                while True:
                    stream.write(b" " * 2**20)
        except (BrokenPipeError, OSError):
            pass

    writer = threading.Thread(target=write_forever, daemon=True)
    writer.start()
    with pytest.raises(ArmatureRLError, match="endless: gives more than a JSON file here may hold"):
        load_alphabet(fifo)
    writer.join(timeout=10)
    assert not writer.is_alive()


def test_a_regular_file_over_the_cap_is_refused_by_its_size_unread(tmp_path, monkeypatch):
    huge = tmp_path / "huge.json"
    with open(huge, "wb") as stream:
        stream.truncate(presets.MAX_JSON_BYTES + 1)  # sparse: no disk, and never read
    with pytest.raises(AlphabetFormatError, match="huge.json: 67,108,865 bytes is more than a JSON file here may hold"):
        load_alphabet(huge)
    small = tmp_path / "small.json"
    small.write_text('{"name": "s", "kind": "line", "start": [0, 60], "end": [9, 60], "vertices": 2}')
    monkeypatch.setattr(presets, "MAX_JSON_BYTES", 10)
    with pytest.raises(ArmatureRLError, match="small.json: 78 bytes is more than a JSON file here may hold "
                                              r"\(10 bytes\)"):
        read_json_file(small)
