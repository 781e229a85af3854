"""The alphabet stored in the scene (`scene.armrl.alphabet`): items and their records.

Each item keeps the engine's whole record as JSON (``record_json``); its
other fields are copies for the list.  The list lets a user rename an item:
the item's current name is the figure's name wherever its record is used.
"""

from __future__ import annotations

import json
from typing import Sequence

from ..armature_rl.common.errors import ArmatureRLError
from ..armature_rl.files.records import FigureRecord
from ..armature_rl.files.record_checks import validate_record
from ..armature_rl.motion.timeline import BAKE_SPECS

def item_values(record: dict) -> dict:
    """The alphabet item's fields of a record; raises ArmatureRLError for a bad one (the engine's
    check includes the name's length, which Blender cuts at 63 bytes)."""
    view = FigureRecord(validate_record(record))
    metrics, drawing = view.metrics, view.drawing
    optimal = metrics.get("optimal_steps")
    errors = [drawing.get(k) for k in ("path_to_figure_max", "figure_to_path_max")]
    chalk_error = max(errors) if all(isinstance(e, (int, float)) for e in errors) else -1.0
    contact = drawing.get("contact_share")
    return {
        "name": view.name,
        "actions": view.actions,
        "record_json": json.dumps(record, ensure_ascii=False, separators=(",", ":"), allow_nan=False),
        "rig_id": str(view.rig.get("id", "")),
        "max_vertex_error": float(metrics.get("max_vertex_error", 0.0)),
        "steps": int(metrics.get("steps", len(view.actions))),
        "optimal_steps": -1 if optimal is None else int(optimal),
        "chalk_error": float(chalk_error),
        "contact_share": float(contact) if isinstance(contact, (int, float)) else -1.0,
        "complete": view.complete,
        "frame_start": 0,
        "frame_end": 0,
    }


def store_records(props, records: list, replace_all: bool = False) -> list:
    """Put records into the scene's alphabet, replacing same-named items (or,
    with ``replace_all``, every item); their names.

    Every record is checked and turned into item values first, so a bad one
    leaves the alphabet exactly as it was (all or nothing)."""
    values = [item_values(record) for record in records]
    if replace_all:
        props.alphabet.clear()
    names = []
    for fields in values:
        name = fields["name"]
        index = props.alphabet.find(name)
        item = props.alphabet[index] if index >= 0 else props.alphabet.add()
        for key, value in fields.items():
            setattr(item, key, value)
        names.append(name)
        props.alphabet_index = props.alphabet.find(name)
    return names


def item_record(item) -> dict:
    """One item's own record under the item's current name, checked by the engine."""
    try:
        record = json.loads(item.record_json)
    except ValueError as error:
        raise ArmatureRLError(f"figure {item.name!r}: its stored record is damaged ({error})") from None
    figure = record.get("figure") if isinstance(record, dict) else None
    if isinstance(figure, dict) and figure.get("name") != item.name:
        figure["name"] = item.name
        if isinstance(figure.get("definition"), dict) and "name" in figure["definition"]:
            figure["definition"]["name"] = item.name
    return validate_record(record, f"figure {item.name!r}")


def scene_records(props) -> list:
    """Every record of the scene's alphabet, checked by the engine, in list order.

    Two items renamed to one name are refused: the figures' actions and
    traces are found by name, and an alphabet file must not repeat one.
    """
    records, seen = [], {}
    for index, item in enumerate(props.alphabet):
        if item.name in seen:
            raise ArmatureRLError(f"figures {seen[item.name] + 1} and {index + 1} of the alphabet are both "
                                  f"named {item.name!r}: rename one (double-click its name)")
        seen[item.name] = index
        records.append(item_record(item))
    return records


def active_item(props):
    """The alphabet item the list has selected, or None."""
    if 0 <= props.alphabet_index < len(props.alphabet):
        return props.alphabet[props.alphabet_index]
    return None


def summary_text(props, names: list) -> str:
    parts = []
    for name in names:
        item = props.alphabet.get(name)
        if item is None:
            continue
        optimum = "?" if item.optimal_steps < 0 else str(item.optimal_steps)
        parts.append(f"{name}: {item.steps} actions (optimum {optimum}), max error {item.max_vertex_error:.2f}"
                     + ("" if item.complete else ", incomplete"))
    return "Learned " + "; ".join(parts) if parts else "Nothing learned"


def set_baked_frames(props, names: list, frames: list) -> None:
    """Record each named item's baked (first, last) frame, for Preview."""
    for name, (first, last) in zip(names, frames):
        item = props.alphabet.get(name)
        if item is not None:
            item.frame_start, item.frame_end = int(first), int(last)


def adopt_bake(scene, arm_obj, records: Sequence[FigureRecord], frames: list, params=None, seed: int | None = None,
               options=None, replace_all: bool = False) -> list:
    """Leave the scene as the panel leaves it after training ``records`` and baking them:
    the rig chosen, the alphabet filled with the records and their frames, and the
    settings used (learning ``params`` and ``seed``, bake ``options``) in the panel."""
    props = scene.armrl
    props.armature = arm_obj
    names = store_records(props, [dict(record.data) for record in records], replace_all=replace_all)
    set_baked_frames(props, names, frames)
    if params is not None:
        props.apply_params(params)
    if seed is not None:
        props.seed = int(seed)
    if options is not None:
        for spec in BAKE_SPECS:
            setattr(props, spec.name, getattr(options, spec.name))
        props.build_traces = bool(options.traces)
        props.wipe = bool(options.wipe)
        props.bake_all = not options.active_action
    return names
