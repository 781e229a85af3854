"""Figure records and the alphabet file: versioned JSON, strict loader.

Per figure a record (the same object ``learn --json`` prints) holds its name
and vertices, the merged action string, the start pose, the per-segment
strings, the rig id and geometry, the learning parameters, the seed, the
metrics and the package version.  An alphabet file is a list of records,
written through `safe_io.write_text_safely`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from math import isfinite
from pathlib import Path
from types import MappingProxyType
from typing import Mapping, Sequence

import numpy as np

from .. import __version__
from ..core.actions import allowed_digits, replay
from ..drawing.chalk import DEFAULT_CONTACT, path_metrics
from ..common.errors import AlphabetFormatError, ArmatureRLError
from ..drawing.figures import MAX_NAME_BYTES
from ..drawing.tasks import FigureResult
from ..core.params import PARAM_SPECS, SEED_SPEC
from ..common.presets import check_text, read_json_file
from ..core.rig import Rig
from ..common.safe_io import write_text_safely
from ..common.values import is_real

FORMAT_NAME = "armature_rl.alphabet"
FORMAT_VERSION = 1
# Counts are stored in Blender's 32-bit integer properties.
MAX_INT = 2**31 - 1


def _round(value: float) -> float:
    return round(float(value), 6) + 0.0


def _points(array) -> list:
    return [[_round(c) for c in row] for row in np.asarray(array, dtype=float)]


@dataclass(frozen=True)
class FigureRecord:
    """A read-only view of one figure record (a dict `figure_record` made or `validate_record`
    accepted, whose shape it fixes): its fields by name, so no layer digs into the JSON by key.
    ``data`` is the record itself, what is stored and written (the format stays as it is)."""

    data: Mapping

    @property
    def figure(self) -> Mapping:
        return MappingProxyType(self.data["figure"])

    @property
    def name(self) -> str:
        return str(self.data["figure"]["name"])

    @property
    def definition(self) -> Mapping:
        """The figure's definition (`figures.figure_from_dict` reads it), empty when a record has none."""
        return MappingProxyType(self.data["figure"].get("definition") or {})

    @property
    def kind(self) -> str | None:
        return self.definition.get("kind")

    @property
    def vertices(self) -> np.ndarray:
        return np.asarray(self.data["figure"]["vertices"], dtype=float)

    @property
    def rig(self) -> Mapping:
        """The rig summary (`Rig.summary`) the string was learned on."""
        return MappingProxyType(self.data.get("rig") or {})

    @property
    def params(self) -> Mapping:
        return MappingProxyType(self.data.get("params") or {})

    @property
    def contact(self) -> float:
        """How near the board the chalk marks it, as the record was learned with."""
        return float(self.params.get("contact") or DEFAULT_CONTACT)

    @property
    def seed(self) -> int:
        return int(self.data["seed"])

    @property
    def start_pose(self) -> list[float]:
        return [float(angle) for angle in self.data["start_pose"]]

    @property
    def actions(self) -> str:
        return self.data["actions"]

    @property
    def poses(self) -> np.ndarray | None:
        """The poses the record holds (None if it holds none); a bake replays the string instead."""
        poses = self.data.get("poses")
        return None if poses is None else np.asarray(poses, dtype=float)

    @property
    def pen(self) -> list | None:
        """A written text's pen state, one flag per pose; None for a figure (the pen always down)."""
        return self.data.get("pen")

    @property
    def letters(self) -> list | None:
        """A written text's letters (char, line, strokes), None for a figure."""
        letters = self.data.get("letters")
        return letters if isinstance(letters, list) and self.kind == "text" else None

    @property
    def metrics(self) -> Mapping:
        return MappingProxyType(self.data.get("metrics") or {})

    @property
    def drawing(self) -> Mapping:
        """The chalk's metrics (`drawing.path_metrics`), empty for a reach."""
        drawing = self.metrics.get("drawing")
        return MappingProxyType(drawing if isinstance(drawing, dict) else {})

    @property
    def complete(self) -> bool:
        return bool(self.metrics.get("complete", False))

    def renamed(self, name: str) -> "FigureRecord":
        """The same record under another figure name (its definition's name too); this one is left as it is."""
        figure = dict(self.data["figure"], name=name, definition=dict(self.definition, name=name))
        return FigureRecord({**self.data, "figure": figure})


def segment_entries(rig: Rig, vertices, segments) -> list[dict]:
    """The records' ``segments``: each segment from its vertex to the next, what it learned and cost."""
    return [{"from": _points([v])[0], "to": _points([w])[0],
             "start_pose": [_round(a) for a in rig.pose_of_state(s.start_state)],
             "actions": s.actions, "reached": bool(s.reached), "error": _round(s.error),
             "goal_radius": _round(s.goal_radius), "optimal_steps": s.optimal_steps,
             "optimal_reason": s.optimal_reason, "train_steps": s.train_steps, "attempts": s.attempts}
            for v, w, s in zip(vertices[:-1], vertices[1:], segments)]


def record_head(rig: Rig, figure: dict, params, seed: int, start_pose, actions: str) -> dict:
    """The fields every record starts with: format, rig, figure, settings, start pose and string."""
    return {"version": FORMAT_VERSION, "package_version": __version__, "rig": rig.summary(), "figure": figure,
            "params": params.to_dict(), "solver": params.solver, "learned": params.solver == "qlearning",
            "seed": seed, "start_pose": [_round(a) for a in start_pose], "actions": actions}


def figure_record(result: FigureResult, rig: Rig) -> dict:
    """The JSON object of one learned figure."""
    start_pose = list(rig.pose_of_state(result.start_state))
    poses, hand = replay(rig, start_pose, result.actions)
    errors = result.vertex_errors
    optimal = [s.optimal_steps for s in result.segments]
    return {
        **record_head(rig, {"name": result.figure.name, "vertices": _points(result.vertices),
                            "definition": result.figure.definition}, result.params, result.seed, start_pose,
                      result.actions),
        "segments": segment_entries(rig, result.vertices, result.segments),
        "poses": _points(poses),
        "hand": _points(hand),
        "metrics": {
            "complete": result.complete,
            "max_vertex_error": _round(max(errors)),
            "mean_vertex_error": _round(sum(errors) / len(errors)),
            "vertex_errors": [_round(e) for e in errors],
            "grid_limits": [_round(g) for g in result.grid_limits],
            "max_grid_limit": _round(max(result.grid_limits)),
            # "grid": every pose searched; "estimate": IK on a fine grid (an upper bound of the true
            # limit); "corridor": the nearest state of the figure's corridor (the corridor method).
            "grid_limits_source": result.limits_source,
            "grid_limit_estimated": result.limits_source == "estimate",
            "corridor_states": result.corridor_states,
            # Why the corridor does not join the start to every vertex, where it does not (else null).
            "corridor_note": result.corridor_note,
            "steps": len(result.actions),
            # The sum of the segments' A* optima; null when a search did not finish (the reason says why).
            "optimal_steps": None if None in optimal else int(sum(optimal)),
            "optimal_reason": next((s.optimal_reason for s in result.segments if s.optimal_steps is None), None),
            "train_steps": int(sum(s.train_steps for s in result.segments)),
            "reused_segments": result.reused,
            "backtracks": result.backtracks,
            "seconds": _round(result.seconds),
            "drawing": drawing_of(result, rig, poses),
        },
    }


def drawing_of(result: FigureResult, rig: Rig, poses: np.ndarray) -> dict | None:
    """The chalk's metrics of a figure drawn on the board (None for a reach task)."""
    if rig.board_z is None or result.figure.definition.get("kind") == "reach":
        return None
    metrics = path_metrics(rig, poses, result.figure.outline(), contact=result.params.contact)
    return {key: None if value is None else _round(value) for key, value in metrics.items()}


def record_rig(record: dict, rig: Rig) -> Rig:
    """The rig a record's string replays on: ``rig`` (the same arm: id, links, board
    and joint ranges) on the grid step the record was learned on.  A string learned
    on another arm is refused: replayed here it would draw something else."""
    theirs, mine = record.get("rig", {}), rig.summary()
    name = record.get("figure", {}).get("name")
    arm = {key: value for key, value in theirs.items() if key != "step_deg"} if isinstance(theirs, dict) else theirs
    if _rounded(arm) != _rounded({key: value for key, value in mine.items() if key != "step_deg"}):
        raise ArmatureRLError(
            f"figure {name!r} was learned on rig {theirs.get('id')!r} with links {theirs.get('links')} and "
            f"board {theirs.get('board_z')}, not on this rig {mine['id']!r} with links {mine['links']} and "
            f"board {mine['board_z']} (or its joint ranges differ): learn it again on this rig"
        )
    step = theirs.get("step_deg")
    if step is None or _rounded(step) == _rounded(mine["step_deg"]):
        return rig
    return rig.with_step(float(step))


def check_record_fits(record: dict, rig: Rig) -> None:
    """Refuse a string learned on another arm (see `record_rig`)."""
    record_rig(record, rig)


def _rounded(value):
    """Numbers as floats to 6 places, so a file's 85 and a rig's 85.0 compare equal."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, (int, float)):
        return round(float(value), 6)
    if isinstance(value, dict):
        return {k: _rounded(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_rounded(v) for v in value]
    return value


def alphabet_document(records: Sequence[dict]) -> dict:
    """The alphabet file's JSON object holding ``records``."""
    return {"format": FORMAT_NAME, "version": FORMAT_VERSION,
            "package_version": __version__, "figures": list(records)}


def dumps(document: dict) -> str:
    """Deterministic text: the same document always gives the same bytes."""
    return json.dumps(document, indent=1, ensure_ascii=False, allow_nan=False) + "\n"


def alphabet_text(records: Sequence[dict]) -> str:
    """The text of an alphabet file holding ``records``, read back by `parse_alphabet` first:
    what cannot be loaded again (a figure named twice, a bad field) is refused, not written."""
    text = dumps(alphabet_document(records))
    parse_alphabet(json.loads(text), "the alphabet to write")
    return text


def record_text(record: dict) -> str:
    """The text of one record (``learn --json``), checked as `validate_record` reads it."""
    text = dumps(record)
    validate_record(json.loads(text), "the record to write")
    return text


def save_alphabet(path: Path | str, records: Sequence[dict], force: bool = False) -> Path:
    """Write the records as an alphabet file (see `safe_io`), after `alphabet_text`'s check."""
    return write_text_safely(path, alphabet_text(records), force)


def load_alphabet(path: Path | str) -> list[dict]:
    """The figure records of an alphabet file, or of a file holding one record (what
    ``learn --json`` writes for one figure); any flaw is named with its place."""
    try:
        data = read_json_file(path)
    except ArmatureRLError as error:
        raise AlphabetFormatError(str(error)) from None
    if isinstance(data, dict) and "format" not in data and "figure" in data and "actions" in data:
        return [validate_record(data, str(path))]
    return parse_alphabet(data, str(path))


def parse_alphabet(data: object, where: str = "alphabet") -> list[dict]:
    """The figure records of an alphabet file's JSON object, checked; ``where`` starts each message."""
    if not isinstance(data, dict):
        raise AlphabetFormatError(f"{where}: an alphabet file is a JSON object, got {_kind(data)}")
    if data.get("format") != FORMAT_NAME:
        raise AlphabetFormatError(f"{where}: 'format' must be {FORMAT_NAME!r}, got {data.get('format')!r}")
    version = data.get("version")
    if isinstance(version, bool) or version != FORMAT_VERSION:
        raise AlphabetFormatError(
            f"{where}: unknown alphabet version {version!r}; this is version {__version__}, "
            f"which reads version {FORMAT_VERSION}"
        )
    figures = data.get("figures")
    if not isinstance(figures, list):
        raise AlphabetFormatError(f"{where}: 'figures' must be a list, got {_kind(figures)}")
    records = [validate_record(r, f"{where}: figures[{i}]") for i, r in enumerate(figures)]
    names = [r["figure"]["name"] for r in records]
    for i, name in enumerate(names):
        if name in names[:i]:
            raise AlphabetFormatError(f"{where}: figures[{i}]: figure name {name!r} appears twice")
    return records


def _kind(value: object) -> str:
    return {dict: "an object", list: "a list", str: "text", bool: "true/false",
            type(None): "null", int: "a number", float: "a number"}.get(type(value), type(value).__name__)


def _expect(value, types, where: str, what: str):
    if isinstance(value, bool) and bool not in types:
        raise AlphabetFormatError(f"{where}: expected {what}, got {_kind(value)}")
    if not isinstance(value, types):
        raise AlphabetFormatError(f"{where}: expected {what}, got {_kind(value)}")
    if isinstance(value, (int, float)) and not isinstance(value, bool) and not is_real(value):
        raise AlphabetFormatError(f"{where}: expected a finite number")
    return value


def _whole(value, where: str, minimum: int = 0, maximum: int = MAX_INT) -> int:
    _expect(value, (int,), where, "a whole number")
    if not minimum <= value <= maximum:
        raise AlphabetFormatError(f"{where}: must be from {minimum} to {maximum}, got {value}")
    return value


NUMBER = (int, float)


def _numbers(value, where: str, length: int | None = None) -> list:
    _expect(value, (list,), where, "a list of numbers")
    if length is not None and len(value) != length:
        raise AlphabetFormatError(f"{where}: expected {length} numbers, got {len(value)}")
    if all(type(v) is float and isfinite(v) for v in value):  # the usual case, no place named
        return value
    for i, v in enumerate(value):
        _expect(v, NUMBER, f"{where}[{i}]", "a number")
    return value


MAX_DEPTH = 32


class _Place:
    """Where a value is: its container's place and its key (an object's) or index (a list's), spelled
    ``where.key`` or ``where[i]`` only when a message names it (most values are never named)."""

    __slots__ = ("parent", "key", "index")

    def __init__(self, parent, key, index: bool):
        self.parent, self.key, self.index = parent, key, index

    def __str__(self) -> str:
        steps, place = [], self
        while isinstance(place, _Place):
            steps.append(f"[{place.key}]" if place.index else f".{place.key}")
            place = place.parent
        return str(place) + "".join(reversed(steps))


def _plain_json(value, where, depth: int = 0) -> None:
    """Only what `dumps` writes back: finite numbers, text, true/false, null,
    lists and objects with text keys, not nested absurdly deep.

    The first flaw in document order is named, with its place (``where`` a text or a `_Place`); a
    plain leaf (a finite float, text, true/false, null) is passed over where it stands."""
    if depth > MAX_DEPTH:
        raise AlphabetFormatError(f"{where}: nested more than {MAX_DEPTH} levels deep")
    if isinstance(value, dict):
        leaves = depth < MAX_DEPTH  # a leaf one level down is within the depth
        for key, item in value.items():
            if not isinstance(key, str):
                raise AlphabetFormatError(f"{where}: object keys must be text, got {_kind(key)}")
            if not _utf8(key):
                _encodable(key, f"{where}: a key")
            if not (leaves and _plain_leaf(item)):
                _plain_json(item, _Place(where, key, False), depth + 1)
    elif isinstance(value, list):
        leaves = depth < MAX_DEPTH
        for i, item in enumerate(value):
            if not (leaves and _plain_leaf(item)):
                _plain_json(item, _Place(where, i, True), depth + 1)
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        if not is_real(value):
            raise AlphabetFormatError(f"{where}: expected a finite number, got {value!r:.40}")
    elif isinstance(value, str):
        if not _utf8(value):
            _encodable(value, str(where))
    elif not (value is None or isinstance(value, bool)):
        raise AlphabetFormatError(f"{where}: {type(value).__name__} is not a JSON value")


def _plain_leaf(value) -> bool:
    """True for a leaf `_plain_json` passes (a finite float, an int a float holds, text UTF-8 can
    hold, true/false, null), by its exact type; False for anything else, which it looks at itself."""
    kind = type(value)
    if kind is float:
        return isfinite(value)
    if kind is str:
        return _utf8(value)
    return value is None or kind is bool or (kind is int and is_real(value))


def _utf8(text: str) -> bool:
    """Whether `check_text` passes ``text`` (what it tries, without building its message)."""
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return False
    return True


def _encodable(text: str, where: str) -> None:
    try:
        check_text(text, where)
    except ArmatureRLError as error:
        raise AlphabetFormatError(str(error)) from None


def validate_record(record: object, where: str = "figure") -> dict:
    """Check one figure record's shape and types; returns it unchanged."""
    _expect(record, (dict,), where, "an object")
    _plain_json(record, where)
    for key in ("rig", "figure", "params", "seed", "start_pose", "actions", "segments", "metrics"):
        if key not in record:
            raise AlphabetFormatError(f"{where}: missing field {key!r}")
    joints = _check_rig(record["rig"], where)
    vertices = _check_figure(record["figure"], where)
    params = _expect(record["params"], (dict,), f"{where}.params", "an object")
    for param in PARAM_SPECS:  # what a bake reads back (the contact, ...): the spec's type and range
        if param.name in params:
            try:
                param.check(params[param.name])
            except ArmatureRLError as error:
                raise AlphabetFormatError(f"{where}.params.{param.name}: {error}") from None
    _whole(record["seed"], f"{where}.seed", SEED_SPEC.minimum, SEED_SPEC.maximum)
    _numbers(record["start_pose"], f"{where}.start_pose", len(joints))
    _check_actions(record, len(joints), len(vertices), where)
    _check_metrics(record["metrics"], where)
    return record


def _check_rig(rig: object, where: str) -> list:
    """A record's rig summary; its joints."""
    rig = _expect(rig, (dict,), f"{where}.rig", "an object")
    _expect(rig.get("id"), (str,), f"{where}.rig.id", "text")
    joints = _expect(rig.get("joints"), (list,), f"{where}.rig.joints", "a list")
    if not joints:
        raise AlphabetFormatError(f"{where}.rig.joints: needs at least one joint")
    for i, joint in enumerate(joints):
        _expect(joint, (dict,), f"{where}.rig.joints[{i}]", "an object")
        _expect(joint.get("name"), (str,), f"{where}.rig.joints[{i}].name", "text")
        for key in ("min", "max"):
            if key in joint:
                _expect(joint[key], NUMBER, f"{where}.rig.joints[{i}].{key}", "a number")
    for i, length in enumerate(_numbers(rig.get("links"), f"{where}.rig.links")):
        if length <= 0:
            raise AlphabetFormatError(f"{where}.rig.links[{i}]: must be a positive length, got {length}")
    if rig.get("board_z") is not None:
        _expect(rig["board_z"], NUMBER, f"{where}.rig.board_z", "a number or null")
    if rig.get("step_deg") is not None and _expect(rig["step_deg"], NUMBER, f"{where}.rig.step_deg",
                                                   "a number or null") <= 0:
        raise AlphabetFormatError(f"{where}.rig.step_deg: must be a positive angle, got {rig['step_deg']}")
    return joints


def _check_figure(figure: object, where: str) -> list:
    """A record's figure: its name (one Blender can hold) and vertices; the vertices."""
    figure = _expect(figure, (dict,), f"{where}.figure", "an object")
    name = _expect(figure.get("name"), (str,), f"{where}.figure.name", "text")
    if not name.strip():
        raise AlphabetFormatError(f"{where}.figure.name: must not be empty")
    if len(name.encode("utf-8")) > MAX_NAME_BYTES:
        raise AlphabetFormatError(f"{where}.figure.name: {name[:20]!r}... is longer than Blender's "
                                  f"{MAX_NAME_BYTES} bytes")
    vertices = _expect(figure.get("vertices"), (list,), f"{where}.figure.vertices", "a list")
    if len(vertices) < 2:
        raise AlphabetFormatError(f"{where}.figure.vertices: needs at least two vertices")
    for i, v in enumerate(vertices):
        _numbers(v, f"{where}.figure.vertices[{i}]", 3)
    return vertices


def _check_actions(record: dict, joints: int, vertices: int, where: str) -> None:
    """A record's action string (digits of a rig of ``joints`` joints), its segments (one per pair of
    its ``vertices`` vertices, their strings joined the action string) and a text's pen state."""
    actions = _expect(record["actions"], (str,), f"{where}.actions", "text")
    digits = allowed_digits(joints)
    for position, character in enumerate(actions, start=1):
        if character not in digits:
            raise AlphabetFormatError(
                f"{where}.actions: position {position}: {character!r} is not an action of "
                f"a {joints}-joint rig (allowed: {digits})"
            )
    segments = _expect(record["segments"], (list,), f"{where}.segments", "a list")
    if len(segments) != vertices - 1:
        raise AlphabetFormatError(f"{where}.segments: {vertices} vertices need {vertices - 1} segments, got {len(segments)}")
    joined = []
    for i, segment in enumerate(segments):
        at = f"{where}.segments[{i}]"
        _expect(segment, (dict,), at, "an object")
        joined.append(_expect(segment.get("actions"), (str,), f"{at}.actions", "text"))
        _expect(segment.get("reached"), (bool,), f"{at}.reached", "true or false")
        _expect(segment.get("error"), NUMBER, f"{at}.error", "a number")
        if segment.get("start_pose") is not None:
            _numbers(segment["start_pose"], f"{at}.start_pose", joints)
    if "".join(joined) != actions:
        raise AlphabetFormatError(f"{where}.actions: is not the segments' strings joined in order")
    if record.get("pen") is not None:  # a written text's pen state: one flag per pose
        pen = _expect(record["pen"], (list,), f"{where}.pen", "a list of true or false")
        if len(pen) != len(actions) + 1 or not all(isinstance(flag, bool) for flag in pen):
            raise AlphabetFormatError(f"{where}.pen: needs one true or false per pose, {len(actions) + 1} "
                                      f"for {len(actions)} actions")


def _check_metrics(metrics: object, where: str) -> None:
    metrics = _expect(metrics, (dict,), f"{where}.metrics", "an object")
    for key in ("max_vertex_error", "mean_vertex_error"):
        if _expect(metrics.get(key), NUMBER, f"{where}.metrics.{key}", "a number") < 0:
            raise AlphabetFormatError(f"{where}.metrics.{key}: must be >= 0")
    if "complete" in metrics:
        _expect(metrics["complete"], (bool,), f"{where}.metrics.complete", "true or false")
    _whole(metrics.get("steps"), f"{where}.metrics.steps")
    if metrics.get("optimal_steps") is not None:
        _whole(metrics["optimal_steps"], f"{where}.metrics.optimal_steps")
