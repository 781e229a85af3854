"""The strict check of a figure record's JSON (`validate_record`): plain JSON only (no NaN, no
surrogate text, at most `MAX_DEPTH` deep), each field of the right kind and range, the action
string's digits within the rig's, with a one-line message naming the field at fault.
"""

from __future__ import annotations

from math import isfinite

from ..common.errors import AlphabetFormatError, ArmatureRLError
from ..common.presets import check_text
from ..common.values import is_real
from ..core.actions import allowed_digits
from ..core.params import PARAM_SPECS, SEED_SPEC
from ..drawing.figures import MAX_NAME_BYTES

# Counts are stored in Blender's 32-bit integer properties.
MAX_INT = 2**31 - 1


def json_kind(value: object) -> str:
    return {dict: "an object", list: "a list", str: "text", bool: "true/false",
            type(None): "null", int: "a number", float: "a number"}.get(type(value), type(value).__name__)


def _expect(value, types, where: str, what: str):
    if isinstance(value, bool) and bool not in types:
        raise AlphabetFormatError(f"{where}: expected {what}, got {json_kind(value)}")
    if not isinstance(value, types):
        raise AlphabetFormatError(f"{where}: expected {what}, got {json_kind(value)}")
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
                raise AlphabetFormatError(f"{where}: object keys must be text, got {json_kind(key)}")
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
