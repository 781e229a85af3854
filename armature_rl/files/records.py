"""Figure records and the alphabet file: versioned JSON, strict loader.

Per figure a record (the same object ``learn --json`` prints) holds its name
and vertices, the merged action string, the start pose, the per-segment
strings, the rig id and geometry, the learning parameters, the seed, the
metrics and the package version.  An alphabet file is a list of records,
written through `safe_io.write_text_safely`.  The strict check of a record's JSON is
`record_checks.py`'s.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Mapping, Sequence

import numpy as np

from .. import __version__
from ..core.actions import replay
from ..drawing.chalk import DEFAULT_CONTACT, path_metrics
from ..common.errors import AlphabetFormatError, ArmatureRLError
from ..drawing.tasks import FigureResult
from ..common.presets import read_json_file
from ..core.rig import Rig
from ..common.safe_io import write_text_safely
from .record_checks import json_kind, validate_record

FORMAT_NAME = "armature_rl.alphabet"
FORMAT_VERSION = 1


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
        """A written text's letters (char, line, strokes), a sketch's strokes as letters; None for a figure."""
        letters = self.data.get("letters")
        return letters if isinstance(letters, list) and self.kind in ("text", "sketch") else None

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
        raise AlphabetFormatError(f"{where}: an alphabet file is a JSON object, got {json_kind(data)}")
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
        raise AlphabetFormatError(f"{where}: 'figures' must be a list, got {json_kind(figures)}")
    records = [validate_record(r, f"{where}: figures[{i}]") for i, r in enumerate(figures)]
    names = [r["figure"]["name"] for r in records]
    for i, name in enumerate(names):
        if name in names[:i]:
            raise AlphabetFormatError(f"{where}: figures[{i}]: figure name {name!r} appears twice")
    return records
