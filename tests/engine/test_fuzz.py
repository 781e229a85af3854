"""Fuzzing the loaders and parsers with seeded random inputs (no extra packages).

Each target has exactly two allowed outcomes: success (checked for sense) or
the documented error type, `ArmatureRLError` or one of its subclasses.  For
the command line: an exit code 0, 1 or 2 and, for 2, one line on stderr;
never an exception.  Seeds are fixed, so a failure reproduces; its input is
in the assertion message.
"""

from __future__ import annotations

import contextlib
import io
import json
import random

import numpy as np
import pytest

from armature_rl import cli
from armature_rl.core.actions import default_action_map, parse_action_map, parse_actions, replay
from armature_rl.common.errors import ActionStringError, AlphabetFormatError, ArmatureRLError
from armature_rl.drawing.figures import Figure, figure_from_dict, load_figure
from armature_rl.drawing.job import LearningJob
from armature_rl.drawing.tasks import Task
from armature_rl.core.params import LearningParams
from armature_rl.files.records import alphabet_document, dumps, figure_record, load_alphabet, parse_alphabet

UNICODE = "0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ+-=,._ \t\n\r\x00\x1f\x7f" \
          "\u00e9\u2028\u2029\ufeff\U0001F600\ud800"


def random_text(rng: random.Random, length: int | None = None) -> str:
    length = rng.randrange(0, 12) if length is None else length
    return "".join(rng.choice(UNICODE) if rng.random() < 0.8 else chr(rng.randrange(0, 0x11000))
                   for _ in range(length))


def random_json(rng: random.Random, depth: int = 0):
    """Any value json.loads can return (NaN and Infinity included), small."""
    kind = rng.randrange(11 if depth < 4 else 8)
    if kind == 0:
        return None
    if kind == 1:
        return rng.random() < 0.5
    if kind == 2:
        return rng.choice([0, 1, -1, 2, 3, 7, 2**31, -2**63, 10**400, rng.randrange(-1000, 1000)])
    if kind == 3:
        return rng.choice([0.0, -0.0, 0.5, 1e-320, 1e308, -1e308, float("nan"), float("inf"), -float("inf"),
                           rng.uniform(-500, 500)])
    if kind in (4, 5):
        return random_text(rng)
    if kind == 6:
        return rng.choice(["armature_rl.alphabet", "0123", "circle", "arm4", "", "polyline", "arc", "line"])
    if kind == 7:
        return [rng.uniform(-200, 200) for _ in range(rng.choice([0, 1, 2, 3, 4, 5]))]
    if kind in (8, 9):
        return [random_json(rng, depth + 1) for _ in range(rng.randrange(0, 4))]
    return {random_text(rng): random_json(rng, depth + 1) for _ in range(rng.randrange(0, 4))}


def deep(rng: random.Random):
    value: object = random_json(rng, 4)
    for _ in range(rng.randrange(20, 400)):
        value = [value] if rng.random() < 0.5 else {"k": value}
    return value


def _items(value):
    """The (key, item) pairs of a dict or a list, in order."""
    return iter(value.items()) if isinstance(value, dict) else enumerate(value)


def paths_of(value) -> list:
    """Every (container, key) pair of a JSON value, depth first, each before what it holds.

    With a stack, not nested generators: those passed each pair up through every level above it,
    and a mutated document nests 20 to 400 levels deep (`deep`), so listing its places took most
    of this file's time. Each container rides on the stack beside its own (key, item) iterator (no
    generator per container re-yielding it with every item). The same pairs in the same order, so
    the same seeds give the same cases."""
    places = []
    stack = [(value, _items(value))] if isinstance(value, (dict, list)) else []
    while stack:
        container, items = stack[-1]
        for key, item in items:
            places.append((container, key))
            if isinstance(item, (dict, list)):
                stack.append((item, _items(item)))  # its places next, then the rest of this container's
                break
        else:
            stack.pop()
    return places


def copy_json(value):
    """A copy of a JSON value (dicts, lists and immutable leaves, nothing shared, as json.loads
    gives): what copy.deepcopy gives for one, without its memo of every object (several times
    faster on the fuzzed documents)."""
    if isinstance(value, dict):
        return {key: copy_json(item) for key, item in value.items()}
    if isinstance(value, list):
        return [copy_json(item) for item in value]
    return value


def mutate(rng: random.Random, document):
    document = copy_json(document)
    for _ in range(rng.choice([1, 1, 1, 2, 3])):
        places = paths_of(document)
        if not places:
            return random_json(rng)
        container, key = rng.choice(places)
        action = rng.randrange(7)
        if action == 0:  # drop a key or an item
            del container[key]
        elif action in (1, 2):  # a value of another type
            container[key] = random_json(rng)
        elif action == 3:  # a deep nest
            container[key] = deep(rng)
        elif action == 4 and isinstance(container[key], str):  # change text
            text = container[key]
            cut = rng.randrange(len(text) + 1)
            container[key] = text[:cut] + random_text(rng, rng.randrange(0, 3)) + text[cut + rng.randrange(3):]
        elif action == 5 and isinstance(container[key], (int, float)) and not isinstance(container[key], bool):
            container[key] = rng.choice([-1, 0, 1e9, -1e9, 0.5, container[key] + 1, 2**40])
        elif isinstance(container, dict):  # an extra key
            container[random_text(rng)] = random_json(rng)
        else:
            container.insert(key, random_json(rng))
    return document


@pytest.fixture(scope="module")
def document(world4, arm4):
    figures = [load_figure("quartercircle"), load_figure("hline")]
    job = LearningJob(world4, [Task(f) for f in figures], LearningParams(solver="planner"), 0)
    return json.loads(dumps(alphabet_document([figure_record(r, arm4) for r in job.run()])))


def check_loaded(records, label):
    """What a successful load gives must write back and read again the same."""
    assert isinstance(records, list), label
    text = dumps(alphabet_document(records))
    assert parse_alphabet(json.loads(text)) == json.loads(json.dumps(records)), label


def test_fuzz_alphabet_documents(document):
    assert parse_alphabet(document)  # the base document is good
    rng = random.Random(1234)
    outcomes = {"ok": 0, "refused": 0}
    for case in range(3000):
        candidate = mutate(rng, document) if case % 10 else random_json(rng)
        try:
            records = parse_alphabet(candidate)
        except AlphabetFormatError as error:
            assert str(error), case
            outcomes["refused"] += 1
            continue
        check_loaded(records, case)
        outcomes["ok"] += 1
    assert outcomes["refused"] > 1000 and outcomes["ok"] > 10, outcomes


def test_fuzz_alphabet_files(document, tmp_path):
    rng = random.Random(99)
    text = dumps(document).encode()
    path = tmp_path / "fuzz.json"
    refused = 0
    for case in range(1500):
        choice = case % 5
        if choice == 0:  # truncated
            content = text[: rng.randrange(len(text))]
        elif choice == 1:  # random bytes
            content = bytes(rng.randrange(256) for _ in range(rng.randrange(0, 64)))
        elif choice == 2:  # bytes flipped in place
            data = bytearray(text)
            for _ in range(rng.randrange(1, 5)):
                data[rng.randrange(len(data))] = rng.randrange(256)
            content = bytes(data)
        elif choice == 3:  # deep nesting, closed or not
            depth = rng.choice([10, 500, 5000, 50_000])
            content = b"[" * depth + (b"]" * depth if rng.random() < 0.5 else b"")
        else:  # a mutated document, written the way json writes NaN and Infinity
            content = json.dumps(mutate(rng, document)).encode()
        path.write_bytes(content)
        try:
            records = load_alphabet(path)
        except AlphabetFormatError as error:
            assert str(error).startswith(str(path)), (case, str(error)[:200])
            refused += 1
        else:
            check_loaded(records, case)
        assert path.read_bytes() == content, case  # never rewritten
    assert refused > 900


def test_fuzz_action_strings(arm2, arm4):
    rng = random.Random(7)
    maps = [default_action_map(arm4), default_action_map(arm2),
            parse_action_map("0=elPitch+,1=elPitch-,z=shRoll+", arm4)]
    for case in range(4000):
        mapping = rng.choice(maps)
        allowed = list(mapping)
        if rng.random() < 0.5:  # mostly actions, a few other characters
            text = "".join(rng.choice(allowed) if rng.random() < 0.97 else random_text(rng, 1)
                           for _ in range(rng.randrange(0, 60)))
        else:
            text = random_text(rng, rng.randrange(0, 20))
        bad = next((k for k, c in enumerate(text) if c not in mapping), None)
        try:
            moves = parse_actions(text, mapping)
        except ActionStringError as error:
            assert bad is not None, (case, text)
            assert f"position {bad + 1}:" in str(error), (case, text, str(error))
            continue
        assert bad is None and len(moves) == len(text), (case, text)
    for value in (None, 5, b"01", ["0"], 1.5):
        with pytest.raises(ActionStringError):
            parse_actions(value, maps[0])


def test_fuzz_replay_stays_on_the_grid(arm4):
    rng = np.random.default_rng(5)
    digits = "01234567"
    for _ in range(200):
        start = [j.minimum + j.step * rng.integers(j.count) for j in arm4.joints]
        text = "".join(rng.choice(list(digits), size=int(rng.integers(0, 80))))
        poses, hand = replay(arm4, start, text)
        assert poses.shape == (len(text) + 1, 4) and hand.shape == (len(text) + 1, 3)
        lo = np.array([j.minimum for j in arm4.joints])
        hi = np.array([j.maximum for j in arm4.joints])
        assert np.all(poses >= lo) and np.all(poses <= hi)
        assert np.all(np.abs(np.diff(poses, axis=0)).sum(axis=1) <= 10 + 1e-9)


def test_fuzz_action_maps(arm4):
    rng = random.Random(11)
    pieces = ["0", "1", "7", "z", "Z", "=", "+", "-", ",", " ", "shRoll", "shYaw", "elPitch", "nope", "",
              "\u2028", "\x00", "9=", "=+"]
    for case in range(3000):
        text = "".join(rng.choice(pieces) for _ in range(rng.randrange(0, 14)))
        if case % 50 == 0:
            text = rng.choice([None, 3, [], {}])
        try:
            mapping = parse_action_map(text, arm4)
        except ArmatureRLError as error:
            assert str(error), case
            continue
        assert mapping and all(isinstance(d, str) and len(d) == 1 for d in mapping), (case, text)
        assert all(0 <= j < 4 and s in (1, -1) for j, s in mapping.values()), (case, text)


def test_fuzz_figures():
    rng = random.Random(3)
    good = [
        {"name": "c", "kind": "arc", "center": [0, 0], "radius": 65, "start_deg": 0, "end_deg": 90, "vertices": 4},
        {"name": "l", "kind": "line", "start": [0, -100], "end": [50, -100], "vertices": 5},
        {"name": "p", "kind": "polyline", "points": [[0, 0], [10, 10], [20, 0]]},
    ]
    ok = 0
    for case in range(4000):
        candidate = mutate(rng, rng.choice(good)) if case % 8 else random_json(rng)
        try:
            figure = figure_from_dict(candidate)
        except ArmatureRLError as error:
            assert str(error), case
            continue
        ok += 1
        assert isinstance(figure, Figure) and figure.name.strip(), case
        points = np.asarray(figure.points, dtype=float)
        assert points.ndim == 2 and points.shape[1] == 2 and len(points) >= 2, case
        assert np.isfinite(points).all(), case
        assert figure.vertices(63.0).shape == (len(points), 3)
    assert ok > 100


# -- the command line ---------------------------------------------------------------------
COMMANDS = ["rigs", "figures", "learn", "reach", "replay", "nope", "", "--help", "--version"]
OPTIONS = ["--rig", "--links", "--step", "--preset", "--alpha", "--gamma", "--episodes", "--tolerance",
           "--step-cap", "--goal-reward", "--restarts", "--backtracks", "--q-init", "--slack", "--solver", "--seed", "--figures", "--figure",
           "--figure-file", "--alphabet", "--json", "--out", "--force", "--goal", "--start", "--actions",
           "--action-map", "--help", "-h", "--version", "--"]
VALUES = ["arm4", "arm2", "nope", "0", "-1", "1", "1e-320", "1e309", "nan", "inf", "-inf", "0.5", "7", "30",
          "85,55", "0,1", "0,0,0,0", "0,90,10,100", "0,0", "a,b", ",", "", "0123", "01x9", "\x00", "\u00e9",
          "planner", "qlearning", "zero", "distance", "none", "circle", "quartercircle", "quartercircle,nope", "hline,vline", "thesis",
          "tuned", "1,2,3", "10,-120,63", "0=shRoll+", "0=zz+,", "0=shRoll+,0=shRoll-", str(10**30), "-",
          "out.json", "sub/out.json", "missing/x.json", "figure.json", "broken.json", ".", "-x", "=", "3e3",
          "\u2028", "a\nb"]


def random_argv(rng: random.Random) -> list[str]:
    argv = [rng.choice(COMMANDS)] if rng.random() < 0.95 else []
    for _ in range(rng.randrange(0, 8)):
        r = rng.random()
        if r < 0.6:
            argv.append(rng.choice(OPTIONS))
            if rng.random() < 0.85:
                argv.append(rng.choice(VALUES))
        elif r < 0.85:
            argv.append(rng.choice(VALUES))
        else:
            argv.append(random_text(rng))
    if argv and argv[0] in ("learn", "reach"):
        # Keep every run short: the exact planner, whatever the episodes.
        argv += ["--solver", "planner"]
    return argv


def test_fuzz_command_line(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "figure.json").write_text(json.dumps({"name": "f", "kind": "polyline",
                                                       "points": [[0, -80], [20, -80]]}))
    (tmp_path / "broken.json").write_text("{\"name\": ")
    (tmp_path / "sub").mkdir()
    rng = random.Random(2024)
    codes = {0: 0, 1: 0, 2: 0}
    for case in range(2500):
        argv = random_argv(rng)
        out, err = io.StringIO(), io.StringIO()
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                code = cli.main(argv)
        except BaseException as error:  # noqa: BLE001 - the point of the test
            pytest.fail(f"case {case} {argv!r} raised {type(error).__name__}: {error}")
        assert code in codes, (case, argv, code)
        codes[code] += 1
        if code == 2:
            lines = err.getvalue().splitlines()
            assert len(lines) == 1, (case, argv, lines[:4])
            assert "Traceback" not in lines[0]
    assert codes[0] > 50 and codes[2] > 1000, codes
