"""Rigs as data (thesis step 1) and their grids; the Denavit-Hartenberg products are `dh.py`'s, rigs
read from JSON or presets `rig_file.py`'s.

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
from typing import Sequence

import numpy as np

from .chain import Chain
from .rig_parts import Joint, check_count
from .dh import DHLink, dh_matrices, dh_numbers, forward_kinematics, nudged_hands
from ..common.errors import ArmatureRLError

# States are numbered in 64-bit integers (numpy's index arithmetic): a grid
# with more poses cannot be numbered.  Nothing is allocated per grid state;
# what a learning run may use is checked against the states it can visit
# (`budget.check_budget`).
MAX_STATES = 2**62
# One action digit per move, two per joint: 0-9 then a-z.
MAX_JOINTS = 18
SHARED_DERIVED_RIGS = 4  # rigs whose `Rig.derived` is kept for another Rig of the same numbers
_SHARED_DERIVED: dict = {}  # a rig's `to_dict` as JSON -> its derived dict, the most recently used last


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
        """Hand positions (N, 3) in the thesis frame for poses (N, J) in degrees (`dh.forward_kinematics`)."""
        return forward_kinematics(self, poses)

    def nudged_hands(self, poses: np.ndarray, h: float) -> np.ndarray:
        """The hand at each pose (N, J) and at it with each joint in turn ``h`` degrees further, (N, J+1, 3)
        (`dh.nudged_hands`)."""
        return nudged_hands(self, poses, h)

    @cached_property
    def _dh_numbers(self) -> tuple:
        """What `dh.few_hands` reads of the DH rows, made once (`dh.dh_numbers`)."""
        return dh_numbers(self)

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
        return replace(self, links=dict(zip(self.link_names, map(float, lengths))))

    def with_step(self, step: float) -> "Rig":
        """The same rig with every joint on a grid of ``step`` degrees."""
        if not (math.isfinite(step) and step > 0):
            raise ArmatureRLError(f"step must be a positive angle in degrees, got {step}")
        joints = []
        for joint in self.joints:
            span = joint.maximum - joint.minimum
            check_count(span / step, f"step {step:g}", joint.name)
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




def check_state_space(rig: Rig) -> None:
    count = rig.state_count
    if count > MAX_STATES:
        raise ArmatureRLError(
            f"rig {rig.id!r} has {count:.3g} grid states ({' x '.join(map(str, rig.shape))}), more than "
            f"64-bit numbers can index: use a coarser step or fewer joints"
        )
