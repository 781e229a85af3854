"""Rigs as data, and Denavit-Hartenberg forward kinematics (thesis step 1).

A rig is a chain of revolute joints, each on a grid of angles, with one DH
row per joint.  Joint angles are degrees.  The hand is the origin of the last
DH frame, expressed in the thesis frame: ``base @ A_1 @ ... @ A_n``, where
``base`` is a fixed rotation.  For ``arm4`` ``base`` carries the thesis's own
substitutions from eq. 5.1 to eq. 5.4 (negate, then swap y and z) and the
offset of 90 degrees on theta2, so the joint angles are the thesis's angles.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Iterable, Sequence

import numpy as np

from .chain import Chain, chain_from_dict, check_unit
from ..common.errors import ArmatureRLError
from ..common.presets import load_preset, preset_names, read_json_file
from ..common.values import is_real

# States are numbered in 64-bit integers (numpy's index arithmetic): a grid
# with more poses cannot be numbered.  Nothing is allocated per grid state;
# what a learning run may use is checked against the states it can visit
# (`job.check_budget`).
MAX_STATES = 2**62
# One action digit per move, two per joint: 0-9 then a-z.
MAX_JOINTS = 18
# Grid values per joint above which a step is refused before any arithmetic
# on the count (a step of 1e-320 degrees would overflow).
MAX_JOINT_VALUES = 1_000_000
# Up to this many poses forward kinematics runs on Python floats (`Rig._few_hands`): numpy's
# per-call cost is most of the time for the few poses of a Jacobian or an IK step.
FEW_POSES = 16
NUDGE_SHARED_MIN = 256  # poses from which `Rig.nudged_hands` shares the links before a moved joint
NUDGE_SHARED_MIN_CHAIN = 100  # and a chain's bones (`Chain.nudged_hands`; 6 joints gain from 60, 4 from 150)
SHARED_DERIVED_RIGS = 4  # rigs whose `Rig.derived` is kept for another Rig of the same numbers
_SHARED_DERIVED: dict = {}  # a rig's `to_dict` as JSON -> its derived dict, the most recently used last


@dataclass(frozen=True)
class Joint:
    name: str
    minimum: float
    maximum: float
    step: float = 10.0
    bone: str = ""
    plus: str = ""
    minus: str = ""

    @property
    def count(self) -> int:
        return int(round((self.maximum - self.minimum) / self.step)) + 1

    def values(self) -> np.ndarray:
        return self.minimum + self.step * np.arange(self.count, dtype=float)


@dataclass(frozen=True)
class DHLink:
    a: float
    alpha: float
    d: float
    theta_offset: float


@dataclass(frozen=True)
class Rig:
    """A rig as its preset describes it; `dh` is derived from `dh_rows` and `links`."""

    id: str
    joints: tuple[Joint, ...]
    # One DH row per joint as the preset writes it: a, alpha, d and
    # theta_offset are numbers or the names of links, so `with_links` only
    # changes `links` and `to_dict` round-trips.
    dh_rows: tuple[dict, ...]
    links: dict = field(default_factory=dict)
    base: tuple = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    board_z: float | None = None
    unit: float = 0.005
    name: str = ""
    description: str = ""
    link_names: tuple = ()
    # The second kinematics kind (``"kinematics": "chain"``): bones' rest transforms and axes.
    chain: Chain | None = None

    @cached_property
    def dh(self) -> tuple[DHLink, ...]:
        """The DH rows with link names resolved to their lengths.

        A chain rig has none; its rows stand for its lever arms instead (one per joint, ``a`` the
        length from that joint's bone's head to the next bone's head, on the bone's last joint, and
        the end effector's offset on the last), so the bounds made from DH rows (`reach`, the
        hand's largest move per action) hold for it too."""
        if self.chain is not None:
            segments = self.chain.segments()
            rows = []
            for k, (bone, _axis) in enumerate(self.chain.dofs):
                last_of_bone = k + 1 == len(self.chain.dofs) or self.chain.dofs[k + 1][0] != bone
                following = self.chain.dofs[k + 1][0] if k + 1 < len(self.chain.dofs) else len(segments)
                rows.append(DHLink(sum(segments[bone:following]) if last_of_bone else 0.0, 0.0, 0.0, 0.0))
            return tuple(rows)
        return tuple(DHLink(**{key: float(self.links[value]) if isinstance(value, str) else float(value)
                               for key, value in row.items()}) for row in self.dh_rows)

    @cached_property
    def derived(self) -> dict:
        """What `kinematics` derives from this rig alone, each made once (arrays read-only): its atlas by
        step (``("atlas", step)``), a small DH grid's hands (``"grid hands"``) and its grid-limit
        estimates by point.  A figure's placement on a user's chain asks for the atlas a dozen times (the
        hands of up to 50,000 poses each), and every reach check, corridor start and grid-limit
        estimate starts from it.  Shared by every Rig of the same numbers (`to_dict`) among the last
        `SHARED_DERIVED_RIGS`: Blender reads the rig from its object again for each operator, so the
        panel's second Train on a user's chain placed its figures with the same IK again."""
        key = json.dumps(self.to_dict(), sort_keys=True)  # repr of each float: exact, -0.0 kept apart
        found = _SHARED_DERIVED.pop(key, None)
        if found is None:
            found = {}
            while len(_SHARED_DERIVED) >= SHARED_DERIVED_RIGS:
                _SHARED_DERIVED.pop(next(iter(_SHARED_DERIVED)))
        _SHARED_DERIVED[key] = found  # the most recently used last
        return found

    # -- grid -----------------------------------------------------------
    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(j.count for j in self.joints)

    @property
    def steps(self) -> np.ndarray:
        """Each joint's grid step in degrees, (J,)."""
        return np.array([j.step for j in self.joints], dtype=float)

    @property
    def lows(self) -> np.ndarray:
        """Each joint's lowest angle in degrees, (J,)."""
        return np.array([j.minimum for j in self.joints], dtype=float)

    def snap(self, poses: np.ndarray) -> np.ndarray:
        """Continuous poses (..., J) rounded to the nearest grid pose inside the joint limits."""
        counts = np.array(self.shape)
        index = np.clip(np.round((np.asarray(poses, dtype=float) - self.lows) / self.steps), 0, counts - 1)
        return self.lows + self.steps * index

    @property
    def state_count(self) -> int:
        return math.prod(self.shape)  # a Python int: numpy's int64 product wraps around

    @property
    def action_count(self) -> int:
        return 2 * len(self.joints)

    @property
    def reach(self) -> float:
        """Farthest the hand can be from the shoulder (sum of link offsets)."""
        return float(sum(math.hypot(link.a, link.d) for link in self.dh))

    def strides(self) -> tuple[int, ...]:
        """Row-major strides: the last joint varies fastest."""
        strides, acc = [], 1
        for count in reversed(self.shape):
            strides.append(acc)
            acc *= count
        return tuple(reversed(strides))

    def all_poses(self) -> np.ndarray:
        """Every grid pose, in state order, as an (S, J) array of degrees."""
        grids = np.meshgrid(*[j.values() for j in self.joints], indexing="ij")
        return np.stack([g.ravel() for g in grids], axis=1)

    def pose_of_state(self, state: int) -> tuple[float, ...]:
        index = np.unravel_index(int(state), self.shape)
        return tuple(float(j.minimum + j.step * i) for j, i in zip(self.joints, index))

    def state_of_pose(self, pose: Sequence[float]) -> int:
        """The state of a grid pose; a pose off the grid is a user error."""
        if len(pose) != len(self.joints):
            raise ArmatureRLError(
                f"a pose of rig {self.id!r} has {len(self.joints)} angles "
                f"({', '.join(j.name for j in self.joints)}), got {len(pose)}"
            )
        index = []
        for joint, angle in zip(self.joints, pose):
            k = (float(angle) - joint.minimum) / joint.step
            if not (-1e-6 <= k <= joint.count - 1 + 1e-6) or abs(k - round(k)) > 1e-6:
                raise ArmatureRLError(
                    f"{joint.name}={angle:g} is not on the grid "
                    f"{joint.minimum:g}..{joint.maximum:g} step {joint.step:g}"
                )
            index.append(int(round(k)))
        return int(np.ravel_multi_index(index, self.shape))

    # -- kinematics -----------------------------------------------------
    def dh_frames(self, poses: np.ndarray) -> np.ndarray:
        """Frames 0..n of the chain for each pose, shape (N, n+1, 4, 4).

        Frame 0 is ``base``; frame k is ``base @ A_1 @ ... @ A_k``.
        """
        poses = np.atleast_2d(np.asarray(poses, dtype=float))
        count = poses.shape[0]
        frames = np.empty((count, len(self.dh) + 1, 4, 4))
        current = np.broadcast_to(self.base_matrix(), (count, 4, 4)).copy()
        frames[:, 0] = current
        for k, link in enumerate(self.dh):
            current = current @ dh_matrices(poses[:, k] + link.theta_offset, link)
            frames[:, k + 1] = current
        return frames

    def base_matrix(self) -> np.ndarray:
        matrix = np.eye(4)
        matrix[:3, :3] = np.asarray(self.base, dtype=float)
        return matrix

    def forward_kinematics(self, poses: np.ndarray) -> np.ndarray:
        """Hand positions (N, 3) in the thesis frame for poses (N, J) in degrees."""
        poses = np.atleast_2d(np.asarray(poses, dtype=float))
        if self.chain is not None:
            return self.chain.forward_kinematics(poses)
        if 0 < poses.shape[0] <= FEW_POSES:
            return self._few_hands(poses)
        # Only the translation column is needed, so chain (rotation, origin)
        # instead of full 4x4 products: about three times faster for the
        # whole grid, and this runs once per rig and learning task.
        state = self._base_state(poses.shape[0])
        for k, link in enumerate(self.dh):
            theta = np.radians(poses[:, k] + link.theta_offset)
            state = _through_link(state, np.cos(theta)[:, None], np.sin(theta)[:, None], link)
        return state[3]

    def nudged_hands(self, poses: np.ndarray, h: float) -> np.ndarray:
        """The hand at each pose (N, J) and at it with each joint in turn ``h`` degrees further, (N, J+1, 3):
        bit for bit `forward_kinematics` of those N (J+1) poses (a numerical Jacobian's), but a pose moved
        at joint k goes on from its pose's frame before k, and shares its sines and cosines after it:
        J (J+3)/2 links' products and 2J sines of N poses instead of J (J+1) of each."""
        poses = np.atleast_2d(np.asarray(poses, dtype=float))
        n, j = poses.shape
        if self.chain is not None and n >= NUDGE_SHARED_MIN_CHAIN:
            shared = self.chain.nudged_hands(poses, h)
            if shared is not None:
                return shared
        # -0.0 + 0.0 is 0.0: a batch's unmoved angles are pose + h * 0, which may change a zero's sign.
        # Below `NUDGE_SHARED_MIN` poses the 2J calls cost more than the products they save.
        if self.chain is not None or n < NUDGE_SHARED_MIN or (np.signbit(poses) & (poses == 0)).any():
            batch = np.repeat(poses[:, None, :], j + 1, axis=1)
            batch[:, 1:, :] += h * np.eye(j)[None]
            return self.forward_kinematics(batch.reshape(-1, j)).reshape(n, j + 1, 3)
        # Through link k go the poses and those moved at a joint before k (each as far as its pose's
        # frame before the move), and the poses moved at k, which go on from the poses' frame there:
        # J calls on (2..J+1) N rows, in the order [poses, moved at 0, ..., moved at J-1].
        state = self._base_state(2 * n)
        for k, link in enumerate(self.dh):
            theta = np.radians(poses[:, k] + link.theta_offset)
            moved = np.radians((poses[:, k] + h) + link.theta_offset)
            if k:
                state = tuple(np.concatenate([part, part[:n]]) for part in state)
            c = np.concatenate([np.tile(np.cos(theta), k + 1), np.cos(moved)])[:, None]
            s = np.concatenate([np.tile(np.sin(theta), k + 1), np.sin(moved)])[:, None]
            state = _through_link(state, c, s, link)
        return state[3].reshape(j + 1, n, 3).transpose(1, 0, 2)

    def _base_state(self, count: int) -> tuple:
        """`_through_link`'s state before the first link: the base's columns (3,), which broadcast against
        the first link's (N, 1) angles by themselves, and the origin (N, 3)."""
        base = np.asarray(self.base, dtype=float)
        return base[:, 0], base[:, 1], base[:, 2], np.zeros((count, 3))

    @cached_property
    def _dh_numbers(self) -> tuple:
        """What `_few_hands` reads of the DH rows: the theta offsets (J,), per link (a, d, cos alpha,
        sin alpha) as `forward_kinematics` computes them, and the base's columns, as Python floats."""
        offsets = np.array([link.theta_offset for link in self.dh], dtype=float)
        links = tuple((link.a, link.d, math.cos(math.radians(link.alpha)), math.sin(math.radians(link.alpha)))
                      for link in self.dh)
        base = np.asarray(self.base, dtype=float)
        return offsets, links, tuple(tuple(base[:, k].tolist()) for k in range(3))

    def _few_hands(self, poses: np.ndarray) -> np.ndarray:
        """`forward_kinematics` of a few poses (a Jacobian's, one IK step's): the same products and
        sums in the same order, on Python floats after numpy's own cosines and sines (one call each
        for every link, not one per link), so the same numbers bit for bit in a tenth of the time."""
        offsets, links, (first, second, third) = self._dh_numbers
        theta = np.radians(poses[:, :len(links)] + offsets)
        hands = []
        for cosines, sines in zip(np.cos(theta).tolist(), np.sin(theta).tolist()):
            (f0, f1, f2), (g0, g1, g2), (h0, h1, h2) = first, second, third
            o0 = o1 = o2 = 0.0
            for (a, d, ca, sa), c, s in zip(links, cosines, sines):
                x0, x1, x2 = f0 * c + g0 * s, f1 * c + g1 * s, f2 * c + g2 * s
                y0, y1, y2 = -f0 * s + g0 * c, -f1 * s + g1 * c, -f2 * s + g2 * c
                o0, o1, o2 = o0 + a * x0 + d * h0, o1 + a * x1 + d * h1, o2 + a * x2 + d * h2
                f0, f1, f2 = x0, x1, x2
                g0, g1, g2, h0, h1, h2 = (y0 * ca + h0 * sa, y1 * ca + h1 * sa, y2 * ca + h2 * sa,
                                          -y0 * sa + h0 * ca, -y1 * sa + h1 * ca, -y2 * sa + h2 * ca)
            hands.append((o0, o1, o2))
        return np.array(hands, dtype=float)

    def hand_positions(self) -> np.ndarray:
        """The hand at every grid pose, in state order (S, 3)."""
        return self.forward_kinematics(self.all_poses())

    # -- variants -------------------------------------------------------
    def with_links(self, lengths: Sequence[float]) -> "Rig":
        """The same rig with other link lengths, in the order of ``link_names``."""
        if len(lengths) != len(self.link_names):
            raise ArmatureRLError(
                f"{self.id} has {len(self.link_names)} link lengths "
                f"({', '.join(self.link_names)}), got {len(lengths)}"
            )
        for name, value in zip(self.link_names, lengths):
            if not (math.isfinite(value) and value > 0):
                raise ArmatureRLError(f"link {name} must be a positive length, got {value}")
        data = self.to_dict()
        data["links"] = dict(zip(self.link_names, map(float, lengths)))
        return rig_from_dict(data)

    def with_step(self, step: float) -> "Rig":
        """The same rig with every joint on a grid of ``step`` degrees."""
        if not (math.isfinite(step) and step > 0):
            raise ArmatureRLError(f"step must be a positive angle in degrees, got {step}")
        joints = []
        for joint in self.joints:
            span = joint.maximum - joint.minimum
            _check_count(span / step, f"step {step:g}", joint.name)
            if abs(span / step - round(span / step)) > 1e-9:
                raise ArmatureRLError(
                    f"step {step:g} does not divide the range of {joint.name} "
                    f"({joint.minimum:g}..{joint.maximum:g})"
                )
            joints.append(replace(joint, step=float(step)))
        rig = replace(self, joints=tuple(joints))
        check_state_space(rig)
        return rig

    @property
    def step(self) -> float | None:
        steps = {j.step for j in self.joints}
        return steps.pop() if len(steps) == 1 else None

    def to_dict(self) -> dict:
        if self.chain is not None:
            return {
                "id": self.id, "name": self.name, "description": self.description, "kinematics": "chain",
                "joints": [{"name": j.name, "bone": j.bone, "axis": "XYZ"[axis], "min": j.minimum, "max": j.maximum,
                            "step": j.step, "plus": j.plus, "minus": j.minus}
                           for j, (_bone, axis) in zip(self.joints, self.chain.dofs)],
                **self.chain.to_dict(),
                "board_z": self.board_z,
                "unit": self.unit,
            }
        return {
            "id": self.id,
            "name": self.name,
            "description": self.description,
            "links": {name: float(self.links[name]) for name in self.link_names},
            "joints": [
                {"name": j.name, "min": j.minimum, "max": j.maximum, "step": j.step,
                 "bone": j.bone, "plus": j.plus, "minus": j.minus}
                for j in self.joints
            ],
            "dh": [dict(row) for row in self.dh_rows],
            "base": [list(map(float, row)) for row in self.base],
            "board_z": self.board_z,
            "unit": self.unit,
        }

    def summary(self) -> dict:
        """The short form stored with learned figures (the learn JSON's ``rig``)."""
        return {
            "id": self.id,
            "links": [float(self.links[name]) for name in self.link_names],
            "board_z": self.board_z,
            "step_deg": self.step,
            "joints": [{"name": j.name, "min": j.minimum, "max": j.maximum} for j in self.joints],
        }


def _through_link(state: tuple, c: np.ndarray, s: np.ndarray, link: DHLink) -> tuple:
    """The frame after ``link`` at angles of cosines ``c`` and sines ``s`` (N, 1) from the frame before it, each frame as
    its rotation's three columns (N, 3) and its origin (N, 3): the same products in the same order as the
    stacked (N, 3, 3) form, without a stack and strided reads per link."""
    first, second, third, origin = state
    ca, sa = math.cos(math.radians(link.alpha)), math.sin(math.radians(link.alpha))
    x_axis = first * c + second * s
    y_axis = -first * s + second * c
    z_axis = third
    origin = origin + link.a * x_axis + link.d * z_axis
    return x_axis, y_axis * ca + z_axis * sa, -y_axis * sa + z_axis * ca, origin


def dh_matrices(theta_deg: np.ndarray, link: DHLink) -> np.ndarray:
    """The standard DH A-matrices Rz(theta) Tz(d) Tx(a) Rx(alpha), shape (N, 4, 4)."""
    theta = np.radians(np.asarray(theta_deg, dtype=float))
    alpha = math.radians(link.alpha)
    c, s = np.cos(theta), np.sin(theta)
    ca, sa = math.cos(alpha), math.sin(alpha)
    matrices = np.zeros(theta.shape + (4, 4))
    matrices[..., 0, 0] = c
    matrices[..., 0, 1] = -s * ca
    matrices[..., 0, 2] = s * sa
    matrices[..., 0, 3] = link.a * c
    matrices[..., 1, 0] = s
    matrices[..., 1, 1] = c * ca
    matrices[..., 1, 2] = -c * sa
    matrices[..., 1, 3] = link.a * s
    matrices[..., 2, 1] = sa
    matrices[..., 2, 2] = ca
    matrices[..., 2, 3] = link.d
    matrices[..., 3, 3] = 1.0
    return matrices


def check_state_space(rig: Rig) -> None:
    count = rig.state_count
    if count > MAX_STATES:
        raise ArmatureRLError(
            f"rig {rig.id!r} has {count:.3g} grid states ({' x '.join(map(str, rig.shape))}), more than "
            f"64-bit numbers can index: use a coarser step or fewer joints"
        )


def _check_count(intervals: float, what: str, joint: str) -> None:
    if not (math.isfinite(intervals) and intervals <= MAX_JOINT_VALUES):
        raise ArmatureRLError(
            f"{what} gives joint {joint} more than {MAX_JOINT_VALUES:,} grid values: use a coarser step"
        )


def _number(data: dict, key: str, where: str, default=None) -> float:
    value = data.get(key, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not is_real(value):
        raise ArmatureRLError(f"{where}: {key!r} must be a number, got {value!r:.40}")
    return float(value)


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
        _number(links, name, f"{where} links")
    joints_data = data.get("joints")
    if not isinstance(joints_data, list) or not joints_data:
        raise ArmatureRLError(f"{where}: 'joints' must be a non-empty list")
    if len(joints_data) > MAX_JOINTS:
        raise ArmatureRLError(
            f"{where}: {len(joints_data)} joints; at most {MAX_JOINTS} (two action digits 0-9, a-z per joint)"
        )
    joints = _joints_of(joints_data, where)
    kind = data.get("kinematics", "dh")
    if kind == "chain":
        return _chain_rig(data, joints, joints_data, where)
    if kind != "dh":
        raise ArmatureRLError(f"{where}: 'kinematics' must be 'dh' or 'chain', got {kind!r:.40}")
    dh_data = data.get("dh")
    if not isinstance(dh_data, list) or len(dh_data) != len(joints):
        raise ArmatureRLError(f"{where}: 'dh' needs one row per joint ({len(joints)})")
    dh_rows = _dh_rows_of(dh_data, links, where)
    base_array = _base_of(data, where)
    board = data.get("board_z")
    board_z = None if board is None else _number(data, "board_z", where)
    unit = _number(data, "unit", where, 0.005)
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


def _joints_of(joints_data: list, where: str) -> tuple[Joint, ...]:
    """A rig's joints from its JSON list: each with a name, a range its step divides, and distinct names."""
    joints = []
    for k, item in enumerate(joints_data):
        if not isinstance(item, dict) or not isinstance(item.get("name"), str):
            raise ArmatureRLError(f"{where}: joint {k} needs a 'name'")
        joint_where = f"{where} joint {item['name']!r}"
        lo, hi = _number(item, "min", joint_where), _number(item, "max", joint_where)
        step = _number(item, "step", joint_where, 10.0)
        if step <= 0 or hi < lo:
            raise ArmatureRLError(f"{joint_where}: needs min <= max and a positive step")
        _check_count((hi - lo) / step, f"{joint_where}: step {step:g}", item["name"])
        if abs((hi - lo) / step - round((hi - lo) / step)) > 1e-9:
            raise ArmatureRLError(f"{joint_where}: step {step:g} does not divide {lo:g}..{hi:g}")
        joints.append(Joint(item["name"], lo, hi, step, str(item.get("bone") or item["name"]),
                            str(item.get("plus") or item["name"] + "+"),
                            str(item.get("minus") or item["name"] + "-")))
    names = [j.name for j in joints]
    if len(set(names)) != len(names):
        raise ArmatureRLError(f"{where}: joint names must be distinct")
    return tuple(joints)


def _dh_rows_of(dh_data: list, links: dict, where: str) -> tuple[dict, ...]:
    """A DH rig's rows: each value a number, or the name of one of its ``links``."""
    dh_rows = []
    for k, row in enumerate(dh_data):
        if not isinstance(row, dict):
            raise ArmatureRLError(f"{where}: dh row {k + 1} must be an object")
        checked = {}
        for key in ("a", "alpha", "d", "theta_offset"):
            value = row.get(key, 0)
            if isinstance(value, str):
                if value not in links:
                    raise ArmatureRLError(f"{where}: dh row {k + 1} names unknown link {value!r}")
                checked[key] = value
            else:
                checked[key] = _number({key: value}, key, f"{where} dh row {k + 1}")
        dh_rows.append(checked)
    return tuple(dh_rows)


def _base_of(data: dict, where: str) -> np.ndarray:
    """A DH rig's base rotation (the identity when it gives none), a proper 3x3 rotation."""
    base = data.get("base", [[1, 0, 0], [0, 1, 0], [0, 0, 1]])
    try:
        base_array = np.asarray(base, dtype=float) if isinstance(base, list) else None
    except (ValueError, TypeError, OverflowError):  # ragged rows, text, huge numbers
        base_array = None
    if base_array is None or base_array.shape != (3, 3) or not np.allclose(
        base_array @ base_array.T, np.eye(3), atol=1e-9
    ) or np.linalg.det(base_array) < 0:
        raise ArmatureRLError(f"{where}: 'base' must be a 3x3 rotation matrix")
    return base_array


def _chain_rig(data: dict, joints: tuple, joints_data: list, where: str) -> Rig:
    chain = chain_from_dict(data, joints_data, where)
    board = data.get("board_z")
    unit = chain.unit
    if "unit" in data:
        check_unit(chain, _number(data, "unit", where), where)
    rig = Rig(id=data["id"], joints=joints, dh_rows=(), board_z=None if board is None else
              _number(data, "board_z", where), unit=unit, name=str(data.get("name", data["id"])),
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
