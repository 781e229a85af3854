"""The record of a written text (`text_record`): a figure record with the text, its letters'
strokes and one pen flag per pose; it survives its JSON, replays as the engine plays it, is
checked by `validate_record`, and carries the drawing's metrics per letter.

"HI" is learned once for the session (the `fine` preset, about a second: conftest's `hi_written`,
which test_writing checks too)."""

import copy
import json

import numpy as np
import pytest

from armature_rl.core.actions import replay
from armature_rl.drawing.chalk import interpolated_poses, pen_at_frames, pen_of_samples
from armature_rl.common.errors import AlphabetFormatError
from armature_rl.drawing.figures import MAX_NAME_BYTES
from armature_rl.files.records import load_alphabet, record_rig, record_text
from armature_rl.files.record_checks import validate_record
from armature_rl.core.rig_file import load_rig
from armature_rl.writing.text_record import STRAY_DISTANCE, pose_owners, text_metrics, text_name, writing_record
from armature_rl.writing.text_job import TextOptions, plan_text

TEXT = "HI"
SEED = 0
NEAR = 1.5


@pytest.fixture(scope="module")
def params(fine_params):
    return fine_params


@pytest.fixture(scope="module")
def rig(fine_rig):
    return fine_rig


@pytest.fixture(scope="module")
def result(hi_written):
    """"HI" written with the default options (the session's; only read here)."""
    assert (hi_written[0].layout.text, hi_written[0].seed) == (TEXT, SEED)
    return hi_written[0]


@pytest.fixture(scope="module")
def _record(result):
    """The record as a file holds it: through `record_text` and back."""
    return json.loads(record_text(writing_record(result)))


@pytest.fixture
def record(_record):
    return copy.deepcopy(_record)


def segment_poses(record) -> list:
    """Each segment's poses (the indices of the poses its actions end at; pose 0 is the start)."""
    spans, position = [], 1
    for segment in record["segments"]:
        spans.append(range(position, position + len(segment["actions"])))
        position += len(segment["actions"])
    return spans


def runs_of(flags) -> list:
    """(first, last) of each run of True."""
    runs, begin = [], None
    for index, flag in enumerate(list(flags) + [False]):
        if flag and begin is None:
            begin = index
        elif not flag and begin is not None:
            runs.append((begin, index - 1))
            begin = None
    return runs


def test_the_json_record_replays_to_its_poses_and_hand(record, rig):
    validate_record(record)
    assert record["rig"]["id"] == "arm4" and record["rig"]["step_deg"] == rig.joints[0].step
    on = record_rig(record, load_rig("arm4"))  # the grid the string was learned on, from the record
    poses, hand = replay(on, record["start_pose"], record["actions"])
    assert len(record["poses"]) == len(record["hand"]) == len(record["actions"]) + 1
    np.testing.assert_allclose(poses, record["poses"], atol=1e-6)
    np.testing.assert_allclose(hand, record["hand"], atol=1e-5)
    np.testing.assert_allclose(on.forward_kinematics(np.array(record["poses"])), record["hand"], atol=1e-5)
    # Each segment starts at the pose the last one ended at.
    for segment, span in zip(record["segments"], segment_poses(record)):
        np.testing.assert_allclose(segment["start_pose"], record["poses"][span.start - 1], atol=1e-6)
    assert record["actions"] == "".join(s["actions"] for s in record["segments"])


def test_the_record_says_what_it_is(record, result, rig):
    figure = record["figure"]
    assert figure["name"] == record["text"] == TEXT
    definition = figure["definition"]
    assert definition["kind"] == "text" and definition["text"] == TEXT and definition["lines"] == [TEXT]
    assert definition["height"] == TextOptions().letter_height
    assert definition["options"] == TextOptions().to_dict()
    assert len(figure["vertices"]) == len(record["segments"]) + 1
    assert [letter["char"] for letter in record["letters"]] == list(TEXT)
    assert all(letter["line"] == 0 for letter in record["letters"])
    for letter, placed in zip(record["letters"], result.layout.letters):
        assert len(letter["strokes"]) == len(placed.strokes)
        for stroke, ideal in zip(letter["strokes"], placed.strokes):
            np.testing.assert_allclose(stroke, ideal, atol=1e-6)
            assert all(point[2] == rig.board_z for point in stroke)
    assert record["seed"] == SEED and record["params"] == result.params.to_dict()


def test_pen_has_a_flag_per_pose_down_on_strokes_up_between(record, result, rig):
    pen = record["pen"]
    assert len(pen) == len(record["poses"]) and all(isinstance(flag, bool) for flag in pen)
    assert pen[0] is True  # the start is on the first stroke
    lift = TextOptions().lift
    segments = record["segments"]
    landings = 0
    for index, (segment, span) in enumerate(zip(segments, segment_poses(record))):
        # A landing's last pose is the next stroke's first: the pen is down there, so its chalk starts
        # where the stroke does; every other pose takes its segment's flag.
        lands = not segment["pen"] and index + 1 < len(segments) and segments[index + 1]["pen"]
        inner = span[:-1] if lands and len(span) else span
        assert {pen[k] for k in inner} <= {segment["pen"]}, segment
        if lands and len(span):
            assert pen[span[-1]] is True
            landings += 1
        if not segment["pen"]:  # pen up: the move off the board, or the landing onto the next stroke
            to = segment["to"][2]
            assert to == pytest.approx(rig.board_z - lift) or abs(to - rig.board_z) <= 1.0, segment
    strokes = sum(len(letter["strokes"]) for letter in record["letters"])
    assert len(runs_of(pen)) == strokes == 4  # one run of pen-down poses per stroke
    assert landings == strokes - 1  # the landing check above ran for every stroke after the first
    assert pen[-1] is False  # the hand ends with the pen up
    # The pen is up over every travel segment's poses, and the hand there is off the board.
    hand = np.array(record["hand"])
    up = ~np.array(pen)
    assert np.median(rig.board_z - hand[up, 2]) > 2.0
    # The segments' letters: every letter, in order, its strokes' poses down.
    letters = [s["letter"] for s in record["segments"]]
    assert letters == sorted(letters) and sorted(set(letters)) == [0, 1]


def test_validate_record_refuses_a_pen_of_the_wrong_length(record):
    count = len(record["actions"]) + 1
    for pen in (record["pen"][:-1], record["pen"] + [False], []):
        bad = dict(record, pen=pen)
        with pytest.raises(AlphabetFormatError,
                           match=rf"^figure\.pen: needs one true or false per pose, {count} for {count - 1} actions"):
            validate_record(bad)
        with pytest.raises(AlphabetFormatError, match="pen: needs one true or false per pose"):
            record_text(bad)
    with pytest.raises(AlphabetFormatError, match="pen: needs one true or false per pose"):
        validate_record(dict(record, pen=[1] * count))  # numbers are not flags
    with pytest.raises(AlphabetFormatError, match=r"pen: .*a list of true or false"):
        validate_record(dict(record, pen="down"))
    validate_record(dict(record, pen=None))  # a figure's record: the pen always down
    without = dict(record)
    del without["pen"]
    validate_record(without)


def test_a_written_record_file_loads_back(record, tmp_path):
    path = tmp_path / "hi.json"
    path.write_text(record_text(record))
    (loaded,) = load_alphabet(path)
    assert loaded["pen"] == record["pen"] and loaded["letters"] == record["letters"]
    assert loaded["text"] == TEXT and loaded["metrics"] == record["metrics"]


@pytest.mark.parametrize("text", ["HELLO WORLD " * 10, "é" * 40, "ab " + "\u20ac" * 30, "x" * 64],
                         ids=["words", "two-byte", "three-byte", "64-ascii"])
def test_text_name_cuts_a_long_text_to_63_bytes(text):
    name = text_name(text)
    encoded = name.encode("utf-8")
    assert len(encoded) <= MAX_NAME_BYTES == 63
    assert len(encoded) > MAX_NAME_BYTES - 6  # cut no shorter than it must be
    assert name.endswith("...") and " ".join(text.split()).startswith(name[:-3])
    assert encoded.decode("utf-8") == name  # never cut inside a character


def test_text_name_of_short_texts():
    assert text_name("HI") == "HI"
    assert text_name("hello\n  world ") == "hello world"  # on one line
    assert text_name("x" * 63) == "x" * 63  # just fits: kept whole
    assert text_name(" \n ") == "text"


def test_metrics_per_letter(record):
    metrics = record["metrics"]
    assert metrics["complete"] is True
    assert metrics["reused_segments"] == 0 and metrics["learned_segments"] == len(record["segments"])
    assert metrics["steps"] == len(record["actions"]) and metrics["seconds"] > 0
    drawing = metrics["drawing"]
    assert [entry["char"] for entry in drawing["letters"]] == [letter["char"] for letter in record["letters"]]
    for entry in drawing["letters"]:
        assert 0 < entry["path_to_strokes_mean"] <= entry["path_to_strokes_max"] <= NEAR, entry
        assert 0 < entry["strokes_to_path_max"] <= NEAR, entry
        assert entry["contact_share"] >= 0.99, entry
    assert drawing["path_to_figure_max"] == max(e["path_to_strokes_max"] for e in drawing["letters"])
    assert drawing["figure_to_path_max"] == max(e["strokes_to_path_max"] for e in drawing["letters"])
    assert drawing["stray_chalk"] is False and drawing["stray_distance_max"] <= STRAY_DISTANCE
    assert 0 <= drawing["pen_up_touching_share"] < 0.2
    assert 0 <= drawing["deepest"] <= drawing["contact"] == record["params"]["contact"]


def test_metrics_see_chalk_where_the_pen_is_up(result, record, rig):
    """The metrics measured again with other pen flags or another text: they change as they must."""
    poses = np.array(record["poses"])
    owners = pose_owners(result, len(poses))
    contact = result.params.contact
    layout = result.layout
    # The pen never down: no letter drawn, and the chalk along the strokes is no stray chalk.
    up = text_metrics(rig, poses, [False] * len(poses), owners, layout, contact)
    assert all(entry["path_to_strokes_max"] is None for entry in up["letters"])
    assert up["path_to_figure_max"] is None and up["contact_share"] == 0.0
    assert up["pen_up_touching_share"] > 0.3 and up["stray_chalk"] is False
    # The same path measured against the text moved 30 units across: it touches far from its strokes.
    elsewhere = plan_text(rig, TEXT, TextOptions(centre_u=30))
    moved = text_metrics(rig, poses, [False] * len(poses), owners, elsewhere, contact)
    assert moved["stray_chalk"] is True and moved["stray_distance_max"] > 20
    drawn = text_metrics(rig, poses, record["pen"], owners, elsewhere, contact)
    assert all(entry["path_to_strokes_max"] > 20 for entry in drawn["letters"])


def test_pen_of_samples_and_at_frames():
    pen = [True, True, False, False, True, True]
    # Down between two poses when both are down; a sample at a pose (and the last) its own flag.
    assert pen_of_samples(pen, 2).tolist() == [True, True, True, False, False, False, False, False,
                                               True, True, True]
    # A tap: one pose down between poses up is drawn at that pose only.
    assert pen_of_samples([False, True, False], 4).tolist() == [False] * 4 + [True] + [False] * 3 + [False]
    assert pen_of_samples(None) is None
    frames = np.array([1.0, 3.0, 5.0, 7.0, 9.0, 11.0])
    at = [1, 2, 3, 4, 5, 8, 9, 10, 11]
    assert pen_at_frames(pen, frames, np.array(at, dtype=float)).tolist() == [
        True, True, True, False, False, False, True, True, True]
    assert pen_at_frames([False, True, False], np.array([1.0, 2.0, 3.0]), np.array([1.5, 2.0, 2.5])).tolist() == [
        False, True, False]
    assert pen_at_frames(None, frames, frames) is None


def test_record_pen_matches_the_samples_of_the_drawing(record, rig):
    """The chalk the metrics count is where the pen is down and the tip touches: one run per stroke."""
    k = 8
    hand = rig.forward_kinematics(interpolated_poses(np.array(record["poses"]), k))
    touching = np.abs(hand[:, 2] - rig.board_z) <= record["params"]["contact"]
    chalk = pen_of_samples(record["pen"], k) & touching
    assert len(runs_of(chalk)) == 4
