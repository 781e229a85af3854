import json

import numpy as np
import pytest

from armature_rl.common.errors import AlphabetFormatError, ArmatureRLError
from armature_rl.drawing.figures import load_figure
from armature_rl.drawing.job import LearningJob, learn_figure
from armature_rl.drawing.tasks import Task
from armature_rl.core.params import LearningParams, load_params
from armature_rl.files.records import (
    FORMAT_NAME,
    FORMAT_VERSION,
    alphabet_document,
    check_record_fits,
    dumps,
    figure_record,
    load_alphabet,
    parse_alphabet,
    save_alphabet,
)
from armature_rl.files.record_checks import validate_record

from .oracles import arm4_closed_form


@pytest.fixture(scope="module")
def circle_record(world4, arm4):
    result = learn_figure(world4, load_figure("circle"), load_params("tuned"), seed=0)
    return figure_record(result, arm4)


@pytest.fixture(scope="module")
def quarter_record(world4, arm4):
    job = LearningJob(world4, [Task(load_figure("quartercircle"))], LearningParams(solver="planner"), 0)
    return figure_record(job.run()[0], arm4)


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


def test_a_record_names_its_digits_place(quarter_record):
    bad = json.loads(json.dumps(quarter_record))
    bad["actions"] = bad["actions"][:2] + "9" + bad["actions"][2:]
    bad["segments"][0]["actions"] = bad["segments"][0]["actions"][:2] + "9" + bad["segments"][0]["actions"][2:]
    document = {"format": "armature_rl.alphabet", "version": 1, "figures": [bad]}
    with pytest.raises(AlphabetFormatError, match=r"figures\[0\]\.actions: position 3: '9' is not an action "
                                                   r"of a 4-joint rig \(allowed: 01234567\)"):
        parse_alphabet(document)


def test_a_record_learned_on_another_rig_does_not_fit(quarter_record, arm4):
    check_record_fits(quarter_record, arm4)
    check_record_fits(json.loads(json.dumps(quarter_record).replace("85.0", "85")), arm4)
    with pytest.raises(ArmatureRLError, match="learned on rig 'arm4' with links \\[85.0, 55.0\\].*learn it again"):
        check_record_fits(quarter_record, arm4.with_links([70, 55]))


def test_documents_are_deterministic(quarter_record):
    document = alphabet_document([validate_record(quarter_record)])
    assert (document["format"], document["version"]) == (FORMAT_NAME, FORMAT_VERSION)
    assert dumps(document) == dumps(json.loads(dumps(document)))
    assert dumps(document).endswith("}\n")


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


def test_a_file_of_one_record_loads_as_an_alphabet_of_one(tmp_path, world4, arm4):
    record = figure_record(learn_figure(world4, load_figure("quartercircle"), LearningParams(episodes=10)), arm4)
    path = tmp_path / "one.json"
    path.write_text(dumps(record))
    assert load_alphabet(path) == [record]
    broken = dict(record, actions=5)
    path.write_text(dumps(broken))
    with pytest.raises(AlphabetFormatError, match="actions"):
        load_alphabet(path)
