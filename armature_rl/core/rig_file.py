"""Rigs from their JSON: a rig object, preset or file read and checked into a `Rig`, a DH rig's
rows or a chain rig's bones (``"kinematics": "chain"``), each fault named in one line.
"""

from __future__ import annotations

import math
from typing import Iterable, Sequence

import numpy as np

from .chain import AXES, ROTATION_MODES, Chain, ChainBone
from .rig import MAX_JOINTS, Rig, check_state_space
from .rig_parts import base_of, dh_rows_of, joints_of, number_of
from ..common.errors import ArmatureRLError
from ..common.presets import load_preset, preset_names, read_json_file


def rig_from_dict(data: dict) -> Rig:
    """Build and validate a rig from its JSON object."""
    if not isinstance(data, dict):
        raise ArmatureRLError("a rig must be a JSON object")
    rig_id = data.get("id")
    if not isinstance(rig_id, str) or not rig_id:
        raise ArmatureRLError("a rig needs a non-empty string 'id'")
    where = f"rig {rig_id!r}"
    links = data.get("links", {})
    if not isinstance(links, dict):
        raise ArmatureRLError(f"{where}: 'links' must map names to lengths")
    for name in links:
        number_of(links, name, f"{where} links")
    joints_data = data.get("joints")
    if not isinstance(joints_data, list) or not joints_data:
        raise ArmatureRLError(f"{where}: 'joints' must be a non-empty list")
    if len(joints_data) > MAX_JOINTS:
        raise ArmatureRLError(
            f"{where}: {len(joints_data)} joints; at most {MAX_JOINTS} (two action digits 0-9, a-z per joint)"
        )
    joints = joints_of(joints_data, where)
    kind = data.get("kinematics", "dh")
    if kind == "chain":
        return _chain_rig(data, joints, joints_data, where)
    if kind != "dh":
        raise ArmatureRLError(f"{where}: 'kinematics' must be 'dh' or 'chain', got {kind!r:.40}")
    dh_data = data.get("dh")
    if not isinstance(dh_data, list) or len(dh_data) != len(joints):
        raise ArmatureRLError(f"{where}: 'dh' needs one row per joint ({len(joints)})")
    dh_rows = dh_rows_of(dh_data, links, where)
    base_array = base_of(data, where)
    board = data.get("board_z")
    board_z = None if board is None else number_of(data, "board_z", where)
    unit = number_of(data, "unit", where, 0.005)
    if unit <= 0:
        raise ArmatureRLError(f"{where}: 'unit' must be positive")
    rig = Rig(
        id=rig_id,
        joints=joints,
        dh_rows=dh_rows,
        links={k: float(v) for k, v in links.items()},
        base=tuple(tuple(map(float, r)) for r in base_array),
        board_z=board_z,
        unit=unit,
        name=str(data.get("name", rig_id)),
        description=str(data.get("description", "")),
        link_names=tuple(links.keys()),
    )
    check_state_space(rig)
    return rig



def _chain_rig(data: dict, joints: tuple, joints_data: list, where: str) -> Rig:
    chain = chain_from_dict(data, joints_data, where)
    board = data.get("board_z")
    unit = chain.unit
    if "unit" in data:
        check_unit(chain, number_of(data, "unit", where), where)
    rig = Rig(id=data["id"], joints=joints, dh_rows=(), board_z=None if board is None else
              number_of(data, "board_z", where), unit=unit, name=str(data.get("name", data["id"])),
              description=str(data.get("description", "")), chain=chain)
    check_state_space(rig)
    return rig


def load_rig(name: str, extra: Iterable = (), links: Sequence[float] | None = None,
             step: float | None = None) -> Rig:
    """A rig preset by name, or a rig JSON file by its path (one ending in .json, such as the batch
    command's ``rig --out``), optionally with other link lengths or grid step."""
    if str(name).lower().endswith(".json"):
        data = read_json_file(name)
        if not isinstance(data, dict):
            raise ArmatureRLError(f"{name}: a rig file is a JSON object")
        rig = rig_from_dict(data)
    else:
        rig = rig_from_dict(load_preset("rigs", name, extra))
    if links is not None:
        rig = rig.with_links(links)
    if step is not None:
        rig = rig.with_step(step)
    return rig


def rig_names(extra: Iterable = ()) -> list[str]:
    return preset_names("rigs", extra)


def _matrix(value, where: str, shape=(4, 4)) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=float) if isinstance(value, list) else None
    except (ValueError, TypeError, OverflowError):
        array = None
    if array is None or array.shape != shape or not np.isfinite(array).all():
        raise ArmatureRLError(f"{where} must be a {shape[0]}x{shape[1]} matrix of numbers")
    return array


def _similarity(array: np.ndarray, where: str) -> None:
    """A rotation times a positive uniform scale, plus a translation (what bone chains keep rigid)."""
    linear = array[:3, :3]
    scale = np.cbrt(np.linalg.det(linear))
    if not (scale > 0) or not np.allclose(linear @ linear.T, scale * scale * np.eye(3), atol=1e-6 * scale * scale) \
            or not np.allclose(array[3], [0, 0, 0, 1]):
        raise ArmatureRLError(f"{where} must be a rotation with a uniform scale and a translation")


def chain_from_dict(data: dict, joints_data: list, where: str) -> Chain:
    """The chain of a rig JSON (``"kinematics": "chain"``), its joints given by ``bone`` and ``axis``."""
    bones_data = data.get("bones")
    if not isinstance(bones_data, list) or not bones_data:
        raise ArmatureRLError(f"{where}: a chain rig needs a non-empty list 'bones'")
    bones, index = [], {}
    for k, item in enumerate(bones_data):
        if not isinstance(item, dict) or not isinstance(item.get("name"), str) or not item["name"]:
            raise ArmatureRLError(f"{where}: bone {k} needs a 'name'")
        name = item["name"]
        if name in index:
            raise ArmatureRLError(f"{where}: bone {name!r} is listed twice")
        rest = _matrix(item.get("rest"), f"{where} bone {name!r} 'rest'")
        _similarity(rest, f"{where} bone {name!r} 'rest'")
        mode = item.get("rotation_mode", "XYZ")
        if mode not in ROTATION_MODES:
            raise ArmatureRLError(f"{where} bone {name!r}: rotation_mode must be one of "
                                  f"{', '.join(ROTATION_MODES)}, got {mode!r:.40}")
        fixed = _matrix(item.get("fixed", [0.0, 0.0, 0.0]), f"{where} bone {name!r} 'fixed'", (3,))
        index[name] = k
        bones.append(ChainBone(name, tuple(map(tuple, rest)), mode, tuple(map(float, fixed))))
    dofs = []
    for item in joints_data:
        bone, axis = item.get("bone"), item.get("axis")
        joint_where = f"{where} joint {item['name']!r}"
        if bone not in index:
            raise ArmatureRLError(f"{joint_where}: 'bone' must name one of the chain's bones "
                                  f"({', '.join(index)}), got {bone!r:.40}")
        if axis not in tuple(AXES):
            raise ArmatureRLError(f"{joint_where}: 'axis' must be X, Y or Z, got {axis!r:.40}")
        dof = (index[bone], AXES.index(axis))
        if dof in dofs:
            raise ArmatureRLError(f"{joint_where}: bone {bone!r} axis {axis} is already a joint")
        if dofs and dof[0] < dofs[-1][0]:
            raise ArmatureRLError(f"{joint_where}: joints must follow the bones' order")
        dofs.append(dof)
    end = data.get("end_effector", {})
    if not isinstance(end, dict):
        raise ArmatureRLError(f"{where}: 'end_effector' must be an object")
    point = _matrix(end.get("point"), f"{where} end_effector 'point'", (3,))
    parent = _matrix(data.get("parent", np.eye(4).tolist()), f"{where} 'parent'")
    _similarity(parent, f"{where} 'parent'")
    frame = _matrix(data.get("frame", np.eye(4).tolist()), f"{where} 'frame'")
    _similarity(frame, f"{where} 'frame'")
    return Chain(tuple(bones), tuple(dofs), tuple(map(float, point)), str(end.get("name") or ""),
                 tuple(map(tuple, parent)), tuple(map(tuple, frame)))


def check_unit(chain: Chain, unit: float, where: str) -> None:
    if not math.isclose(unit, chain.unit, rel_tol=1e-6):
        raise ArmatureRLError(f"{where}: 'unit' {unit:g} is not the frame's scale {chain.unit:g}")
