"""A general revolute chain: kinematics from bones' rest transforms and rotation axes.

A chain rig is the second kinematics kind beside DH (`rig.Rig.chain`).  Each
bone has its rest matrix relative to its parent bone (4x4: the parent's rest
inverse times its own rest, the pose's location folded in, in armature
units), a rotation mode (an Euler order such as ``XYZ`` or ``ZXY``, or
``QUATERNION`` / ``AXIS_ANGLE`` driven as Euler XYZ angles) and the angles its
non-DOF axes hold (``fixed``).  The joints (one per degree of freedom) name
their bone and axis; a bone has 1 to 3 of them.  A bone's rotation is
Blender's Euler matrix: for order ``ABC`` the rotation about A is applied
first, so the matrix is R_C @ R_B @ R_A.

The hand is ``base @ L_1 R_1 ... L_n R_n @ end``: ``end`` a point in the last
bone's frame (its tail, or a chalk held in the hand), and ``base`` the fixed
transform from the chain's root space (the armature's, with the parent
bone's pose folded in as ``parent``) into the task frame:
``base = inverse(frame) @ parent``, where ``frame`` maps task points to
armature space (a rotation times a uniform scale, plus a translation).

The task frame a Blender chain is read into (`scene/chain.py`) is the
thesis's: origin at the chain's first bone head, y up, z toward the board,
the board the plane z = board_z, and lengths scaled so the chain from its
first head to the end effector measures `TASK_LENGTH` (the thesis arm's 85 +
55): the presets' tolerances, figure sizes and board distance keep their
meaning.  ``unit`` is armature units per task unit (the frame's scale).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

from typing import Sequence

import numpy as np


TASK_LENGTH = 140.0  # the thesis arm's a1 + a2
AXES = "XYZ"
EULER_ORDERS = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")
# Modes keyed as Euler XYZ angles (converted when baked).
EULER_DRIVEN = ("QUATERNION", "AXIS_ANGLE")
ROTATION_MODES = EULER_ORDERS + EULER_DRIVEN


@dataclass(frozen=True)
class ChainBone:
    name: str
    rest: tuple  # 4x4, relative to the parent bone (the chain's root space for the first)
    rotation_mode: str = "XYZ"
    fixed: tuple = (0.0, 0.0, 0.0)  # degrees about X, Y, Z for the axes that are not DOFs

    @property
    def order(self) -> str:
        return self.rotation_mode if self.rotation_mode in EULER_ORDERS else "XYZ"


@dataclass(frozen=True)
class Chain:
    bones: tuple[ChainBone, ...]
    dofs: tuple[tuple[int, int], ...]  # per joint: (bone index, axis index 0..2)
    end: tuple = (0.0, 0.0, 0.0)  # the end effector in the last bone's frame
    end_name: str = ""
    parent: tuple = tuple(map(tuple, np.eye(4)))  # armature space of the chain's parent pose
    frame: tuple = tuple(map(tuple, np.eye(4)))  # task frame -> armature space

    @property
    def unit(self) -> float:
        """Armature units per task unit: the frame's scale."""
        return float(np.cbrt(np.linalg.det(np.asarray(self.frame)[:3, :3])))

    def base_matrix(self) -> np.ndarray:
        return np.linalg.inv(np.asarray(self.frame, dtype=float)) @ np.asarray(self.parent, dtype=float)

    def bone_rotations(self, poses: np.ndarray) -> list[np.ndarray]:
        """Each bone's local rotation (N, 3, 3) for poses (N, J) in degrees."""
        count = poses.shape[0]
        angles = [np.broadcast_to(np.radians(np.asarray(b.fixed, dtype=float)), (count, 3)).copy()
                  for b in self.bones]
        for joint, (bone, axis) in enumerate(self.dofs):
            angles[bone][:, axis] = np.radians(poses[:, joint])
        return [euler_matrices(bone.order, values) for bone, values in zip(self.bones, angles)]

    def forward_kinematics(self, poses: np.ndarray) -> np.ndarray:
        """The end effector (N, 3) in the task frame for poses (N, J) in degrees.

        The numbers of `end_of_rotations` of `bone_rotations`, bit for bit, with less work per call
        (it runs once per block of states the learner enters): the matrices are read once, and the
        rotations by an identity (an axis neither a DOF nor held at an angle, the first bone's
        parent) are skipped, since a product by an identity is exact."""
        poses = np.atleast_2d(np.asarray(poses, dtype=float))
        count = poses.shape[0]
        base, bones, end = self._fast
        rotation = origin = None
        for rest, factors in bones:
            rotation, origin = _through_bone(rotation, origin, rest,
                                             _turned(rest, _factor_rotations(factors, poses), count), count)
        hand = origin + rotation @ end
        return hand @ base[:3, :3].T + base[:3, 3]

    def nudged_hands(self, poses: np.ndarray, h: float) -> np.ndarray | None:
        """`forward_kinematics` of each pose (N, J) and of it with each joint in turn ``h`` degrees further,
        (N, J+1, 3), bit for bit, or None where a zero's sign would differ (-0.0 + 0.0 is 0.0: the batch's
        unmoved angles are pose + h * 0).  A pose moved at a joint of bone b shares the bones before b
        and, after b, their rotations (a numerical Jacobian's poses: a 7-joint chain's 8 N poses make
        about half the products)."""
        poses = np.atleast_2d(np.asarray(poses, dtype=float))
        if (np.signbit(poses) & (poses == 0)).any():
            return None
        count, joints = poses.shape
        base, bones, end = self._fast
        rotations = []  # per bone, its factors' rotations (application order), and its turned rest
        for rest, factors in bones:
            mine = _factor_rotations(factors, poses)
            rotations.append((mine, _turned(rest, mine, count)))
        after = []  # per bone, the chain's (rotation, origin) after it, at the poses themselves
        rotation = origin = None
        for (rest, _), (_, turned) in zip(bones, rotations):
            rotation, origin = _through_bone(rotation, origin, rest, turned, count)
            after.append((rotation, origin))
        hands = np.empty((count, joints + 1, 3))
        hands[:, 0] = origin + rotation @ end
        for number, (rest, factors) in enumerate(bones):
            for place, (axis, joint, _angle) in enumerate(factors):
                if joint is None:
                    continue
                mine = list(rotations[number][0])
                mine[place] = axis_rotations(axis, np.radians(poses[:, joint] + h))
                before = after[number - 1] if number else (None, None)
                rotation, origin = _through_bone(*before, rest, _turned(rest, mine, count), count)
                for later in range(number + 1, len(bones)):
                    rotation, origin = _through_bone(rotation, origin, bones[later][0], rotations[later][1], count)
                hands[:, joint + 1] = origin + rotation @ end
        # The base's transform on the whole batch at once, as `forward_kinematics` makes it.
        return (hands.reshape(-1, 3) @ base[:3, :3].T + base[:3, 3]).reshape(count, joints + 1, 3)

    def prefix_kinematics(self, poses: np.ndarray, prefixes: Sequence[np.ndarray]) -> np.ndarray | None:
        """`forward_kinematics` of poses (N, J) in degrees, the same numbers bit for bit, with each bone's
        rotation and the chain's product up to it made once per distinct value of ``prefixes[bone]`` (N,):
        a number that two poses share exactly when their joints up to that bone's last are the same (a
        grid state's leading digits).  A corridor's states or a pen-up move's candidates share most of
        their shoulder angles: only the last bone's products are per pose.  None where the joints are
        not listed bone by bone."""
        base, bones, end = self._fast
        if self._owned is None or len(prefixes) != len(bones):
            return None
        poses = np.atleast_2d(np.asarray(poses, dtype=float))
        rotation = origin = rows = None  # per distinct prefix so far; ``rows``: each pose's
        for (rest, factors), prefix in zip(bones, prefixes):
            _, first, inverse = np.unique(prefix, return_index=True, return_inverse=True)
            count = len(first)
            turned = _turned(rest, _factor_rotations(factors, poses[first]), count)
            if rotation is not None:  # the chain before this bone, at each distinct prefix's first pose
                rotation, origin = rotation[rows[first]], origin[rows[first]]
            rotation, origin = _through_bone(rotation, origin, rest, turned, count)
            rows = inverse.reshape(-1)
        hand = origin[rows] + rotation[rows] @ end
        return hand @ base[:3, :3].T + base[:3, 3]

    def grid_kinematics(self, axes: Sequence[np.ndarray]) -> np.ndarray | None:
        """`forward_kinematics` of every pose of the grid ``axes[0] x axes[1] x ...`` (degrees per joint;
        row-major, the last joint fastest), the same numbers bit for bit, or None where the joints are
        not listed bone by bone.  A block of a chain of seven joints (two values a joint, 128 poses)
        holds 8 combinations of the shoulder's three joints and 4 of the forearm's and of the hand's:
        each bone's rotation is made once per combination of its own joints' values, and the chain's
        product once per combination of the bones up to it (every product the one `forward_kinematics`
        makes for that pose, on the same numbers, in arrays as contiguous as its own)."""
        base, bones, end = self._fast
        owned = self._owned
        if owned is None or len(axes) != len(self.dofs):
            return None
        axes = [np.asarray(a, dtype=float) for a in axes]
        turned_of = self._turned_blocks
        if len(turned_of) > TURNED_BLOCKS:  # a long run on a fine whole grid: start the cache again
            turned_of.clear()
        rotation = origin = None
        for number, ((rest, factors), mine) in enumerate(zip(bones, owned)):
            # A bone's rotations depend only on its own joints' values: neighbouring blocks share them
            # (the learner walks from block to block), so they are kept by those values.
            key = (number, *(tuple(axes[j].tolist()) for j in mine))
            turned = turned_of.get(key)
            if turned is None:
                turned = turned_of[key] = self._turned_combinations(rest, factors, [axes[j] for j in mine], mine)
            count = len(turned)
            if rotation is None:
                origin = np.repeat(rest[None, :3, 3], count, axis=0)
                rotation = turned
            else:
                origin = np.repeat(origin + rotation @ rest[:3, 3], count, axis=0)
                # Every pair by broadcasting: the products of the repeated and tiled stacks, bit for
                # bit (each pair's 3x3 product is the same call), without making those stacks.
                rotation = (rotation[:, None] @ turned[None]).reshape(-1, 3, 3)
        hand = origin + rotation @ end
        return hand @ base[:3, :3].T + base[:3, 3]

    @staticmethod
    def _turned_combinations(rest: np.ndarray, factors: tuple, axes: list, mine: list) -> np.ndarray:
        """A bone's rest rotation times its local rotation for every combination of its joints' values
        (row-major: each value repeated for the joints after it, the run tiled for those before it)."""
        counts = [len(a) for a in axes]
        count = math.prod(counts)
        values_of = {j: np.tile(np.repeat(a, math.prod(counts[k + 1:])), math.prod(counts[:k]))
                     for k, (j, a) in enumerate(zip(mine, axes))}
        rotations = [axis_rotations(axis, np.radians(values_of[joint]) if joint is not None else np.full(count, angle))
                     for axis, joint, angle in factors]
        return _turned(rest, rotations, count)

    @cached_property
    def _owned(self) -> list | None:
        """Per bone, its joints in ascending order, or None where the joints are not listed bone by
        bone (`grid_kinematics` then declines)."""
        owned = [sorted(joint for _axis, joint, _angle in factors if joint is not None)
                 for _rest, factors in self._fast[1]]
        return owned if [j for joints in owned for j in joints] == list(range(len(self.dofs))) else None

    @cached_property
    def prefix_joints(self) -> list | None:
        """Per bone, the last joint of the bones up to it (-1 before any), for `prefix_kinematics`'
        prefixes; None where the joints are not listed bone by bone."""
        if self._owned is None:
            return None
        last, found = -1, []
        for joints in self._owned:
            last = joints[-1] if joints else last
            found.append(last)
        return found

    @cached_property
    def _turned_blocks(self) -> dict:
        """`grid_kinematics`' bone rotations by bone and its joints' values (see there)."""
        return {}

    @cached_property
    def _fast(self) -> tuple:
        """What `forward_kinematics` reads: the base, per bone its rest (4x4) and its rotation
        factors in application order as (axis, joint or None, fixed angle in radians), the end."""
        dof_of = {dof: joint for joint, dof in enumerate(self.dofs)}
        bones = []
        for index, bone in enumerate(self.bones):
            fixed = np.radians(np.asarray(bone.fixed, dtype=float))
            factors = []
            for name in bone.order:
                axis = AXES.index(name)
                joint = dof_of.get((index, axis))
                if joint is not None or fixed[axis] != 0.0:
                    factors.append((axis, joint, float(fixed[axis])))
            bones.append((np.asarray(bone.rest, dtype=float), tuple(factors)))
        return self.base_matrix(), tuple(bones), np.asarray(self.end, dtype=float)

    def end_of_rotations(self, rotations: list[np.ndarray]) -> np.ndarray:
        """The end effector (N, 3) in the task frame for each bone's local rotation (N, 3, 3): what
        a baked quaternion bone plays between its keys is a rotation no DOF angles describe."""
        count = rotations[0].shape[0]
        # Rotation and origin only, in the root's rigid space; the base's scale comes last.
        rotation = np.broadcast_to(np.eye(3), (count, 3, 3))
        origin = np.zeros((count, 3))
        for bone, local in zip(self.bones, rotations):
            rest = np.asarray(bone.rest, dtype=float)
            origin = origin + rotation @ rest[:3, 3]
            rotation = rotation @ (rest[:3, :3] @ local)
        hand = origin + rotation @ np.asarray(self.end, dtype=float)
        base = self.base_matrix()
        return hand @ base[:3, :3].T + base[:3, 3]

    def segments(self) -> list[float]:
        """Lengths in task units from each bone's head to the next one's, the last to the end effector."""
        scale = float(np.cbrt(np.linalg.det(np.asarray(self.parent)[:3, :3]))) / self.unit
        lengths = [float(np.linalg.norm(np.asarray(b.rest)[:3, 3])) for b in self.bones[1:]]
        lengths.append(float(np.linalg.norm(self.end)))
        return [scale * length for length in lengths]

    def length(self) -> float:
        """The chain from its first head to the end effector, at rest, in task units."""
        return sum(self.segments())

    def to_dict(self) -> dict:
        return {
            "bones": [{"name": b.name, "rest": _rows(b.rest), "rotation_mode": b.rotation_mode,
                       "fixed": [float(v) for v in b.fixed]} for b in self.bones],
            "end_effector": {"name": self.end_name, "point": [float(v) for v in self.end]},
            "parent": _rows(self.parent),
            "frame": _rows(self.frame),
        }


TURNED_BLOCKS = 50_000  # bone rotations kept by `Chain.grid_kinematics` (a few 3x3 matrices each: about 30 MB at most)


def euler_matrices(order: str, angles: np.ndarray) -> np.ndarray:
    """Blender's Euler rotations (N, 3, 3) for angles (N, 3) in radians about X, Y, Z, in ``order``
    (its first axis applied first)."""
    matrix = None
    for axis_name in order:
        r = axis_rotations(AXES.index(axis_name), angles[:, AXES.index(axis_name)])
        matrix = r if matrix is None else r @ matrix
    return matrix


def _factor_rotations(factors: tuple, poses: np.ndarray) -> list:
    """A bone's rotation factors (N, 3, 3) at poses (N, J) in degrees, in application order (the Euler
    order's first axis first: the bone's rotation is R_C @ R_B @ R_A); a held angle where no joint."""
    count = poses.shape[0]
    return [axis_rotations(axis, np.radians(poses[:, joint]) if joint is not None else np.full(count, angle))
            for axis, joint, angle in factors]


def _turned(rest: np.ndarray, rotations: list, count: int) -> np.ndarray:
    """A bone's rest rotation times its local rotation (its factors' product, the first applied first)."""
    local = None
    for r in rotations:
        local = r if local is None else r @ local
    return rest[:3, :3] @ local if local is not None else np.broadcast_to(rest[:3, :3], (count, 3, 3))


def _through_bone(rotation, origin, rest: np.ndarray, turned: np.ndarray, count: int) -> tuple:
    """The chain's (rotation, origin) after a bone from those before it (None before the first)."""
    if rotation is None:
        return turned, np.broadcast_to(rest[:3, 3], (count, 3)).copy()
    return rotation @ turned, origin + rotation @ rest[:3, 3]


def axis_rotations(axis: int, angles: np.ndarray) -> np.ndarray:
    """Rotations (N, 3, 3) by ``angles`` (radians) about axis 0, 1 or 2."""
    c, s = np.cos(angles), np.sin(angles)
    i, j = (axis + 1) % 3, (axis + 2) % 3
    matrices = np.zeros(angles.shape + (3, 3))
    matrices[..., axis, axis] = 1.0
    matrices[..., i, i] = c
    matrices[..., j, j] = c
    matrices[..., i, j] = -s
    matrices[..., j, i] = s
    return matrices


def _rows(matrix) -> list:
    return [[float(v) for v in row] for row in matrix]
