"""A user's own armature as the panel's rig: a bone chain read into a rig stored on the armature.

`use_chain` reads the chain FIRST..LAST (`chain.read_chain`) and stores the rig on the armature as
``armrl_rig``, as `rig.build_rig` does on ours, so the panel's Train, Bake and Preview find it the
same way; without a board object of the user's, our board stands at the thesis's z = 63 in the
chain's task frame.  The figures are placed on the board at the largest size the grid reaches
(`armature_rl.drawing.placement`); the bake keys the chain's bones only, with the user's own action
playing on below, and the constraints that would override the keys (`fighting_constraints`) muted
(or refused).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..armature_rl.common.errors import ArmatureRLError
from ..armature_rl.core.params import LearningParams, load_params
from ..armature_rl.drawing.placement import place_figures
from ..armature_rl.core.rig import Rig
from ..armature_rl.core.world import GridWorld
from .bake import keep_user_action
from .board import build_chain_board
from .chain import PANEL, read_chain
from .convention import scene_of
from .rigify import set_fk_switches

BOARD_Z = 63.0  # the thesis's board distance in task units (the chain measures 140 like its arm)
STEP = 10.0  # degrees: the grid of a preset that names none
PANEL_HINTS = ("give a smaller size", "move the board closer, or choose another chain")


def board_centre(obj, rig: Rig, board) -> tuple[float, float]:
    """Where figures are centred on the board, in the chain's task frame: the board object's origin,
    or in front of the shoulder."""
    if board is None:
        return 0.0, 0.0
    local = np.linalg.inv(np.asarray(rig.chain.frame)) @ np.append(
        np.array(obj.matrix_world.inverted_safe() @ board.matrix_world.translation), 1.0)
    return float(local[0]), float(local[1])


def text_centre(centre) -> tuple[float, float]:
    """Where a text is centred on a chain's board, in the board's reading coordinates (the text
    options' Centre Across and Centre Up: u = -x, v = y): on the board's ``centre`` (task x, y),
    where figures are centred."""
    # The layout's own convention (`text_layout.to_thesis`: x = -u, y = v) turned round.
    return round(-float(centre[0]), 3) + 0.0, round(float(centre[1]), 3) + 0.0


# Constraint types that leave keyed rotations as they are (a Limit Rotation clamps only outside
# the ranges, which the grid stays inside).
HARMLESS = {"LIMIT_ROTATION"}


@dataclass(frozen=True)
class FightingConstraint:
    """A constraint that would override keys on a chain's bones: on bone ``bone``, named ``name``
    (a name may hold ": " or " ("), of Blender's type ``kind``; ``reaching`` the chain bone an IK
    from below reaches, else None.  Its text names it for the user."""

    bone: str
    name: str
    kind: str
    reaching: str | None = None

    def __str__(self) -> str:
        return f"{self.bone}: {self.name} ({self.kind}{f', reaching {self.reaching}' if self.reaching else ''})"


def fighting_constraints(obj, names: Sequence[str]) -> list[FightingConstraint]:
    """The active constraints that would override keys on the chain's bones ``names``: any but Limit
    Rotation on a chain bone, and an IK whose chain reaches into it from below."""
    chain = set(names)
    found = []
    for pbone in obj.pose.bones:
        for constraint in pbone.constraints:
            if constraint.mute or constraint.influence <= 0 or not getattr(constraint, "enabled", True):
                continue
            if pbone.name in chain and constraint.type not in HARMLESS:
                found.append(FightingConstraint(pbone.name, constraint.name, constraint.type))
            elif constraint.type in {"IK", "SPLINE_IK"}:
                depth = constraint.chain_count
                bone, reached = pbone.bone if constraint.use_tail else pbone.bone.parent, 0
                while bone is not None and (depth == 0 or reached < depth):
                    if bone.name in chain:
                        found.append(FightingConstraint(pbone.name, constraint.name, constraint.type, bone.name))
                        break
                    bone, reached = bone.parent, reached + 1
    return found


def mute_constraints(obj, found: Sequence[FightingConstraint]) -> None:
    """Mute the constraints `fighting_constraints` found (the user asked to, for the bake)."""
    for constraint in found:
        obj.pose.bones[constraint.bone].constraints[constraint.name].mute = True


def use_chain(obj, first: str, last: str, end_effector: str | None = None, board=None,
              step: float = STEP) -> tuple[Rig, list[FightingConstraint]]:
    """Read the chain of ``obj`` and make it the armature's rig (see the module): (the rig, the
    constraints on the chain that would override its keys)."""
    if not first or not last:
        raise ArmatureRLError("choose the chain's First Bone and Last Bone")
    rig = read_chain(obj, (first, last), end_effector or None, step=step, board=board,
                     board_z=None if board is not None else BOARD_Z, fields=PANEL)
    centre = board_centre(obj, rig, board)
    remember_chain(obj, rig, centre, board)
    if board is None:
        build_chain_board(scene_of(obj), rig, obj, centre, [])
    return rig, fighting_constraints(obj, [bone.name for bone in rig.chain.bones])


def remember_chain(obj, rig: Rig, centre, board=None) -> None:
    """Make the chain ``obj``'s rig, kept on the armature: a file saved after it (Use Bone Chain, or
    ``draw``/``write --chain``) is an Armature RL scene the panel, ``render`` and ``bake`` work on."""
    obj["armrl_rig"] = json.dumps(rig.to_dict())
    obj["armrl_chain_centre"] = [float(c) for c in centre]
    if board is None:
        if "armrl_board" in obj:
            del obj["armrl_board"]
    else:
        obj["armrl_board"] = board.name  # the board a render frames (`chain_view.chain_board`)


def place_on_chain(obj, world: GridWorld, figures: list, params: LearningParams, extra=(), centre=None,
                   size: float | None = None, hints: tuple[str, str] = PANEL_HINTS) -> list:
    """The figures placed on the board of the chain rig of ``world`` (the world that learns them):
    centred on ``centre`` (default: where Use Bone Chain put the board), at ``size`` metres or the
    largest reachable size, checked on the grid the learning checks its vertices on (the coarse one,
    with the corridor method: `GridWorld.on_grid`, the job's own, so the limits are found once)."""
    rig = world.rig
    corridor = params.method == "corridor"
    checked = world.on_grid(params.coarse_step) if corridor else world
    tolerance = load_params(params.coarse_preset, extra).tolerance if corridor else params.tolerance
    centre = tuple(obj.get("armrl_chain_centre", (0.0, 0.0))) if centre is None else centre
    metres = rig.chain.unit * obj.matrix_world.to_scale()[0]
    return place_figures(checked, figures, centre, tolerance, metres, size, hints)


@dataclass
class BakePrepared:
    """What `prepare_chain_bake` changed, to tell the user."""

    muted: list  # the `FightingConstraint`s muted for the bake
    switched: list  # Rigify FK/IK switches set to FK
    kept: str | None  # the user's action moved to a track that plays on below ours

    def lines(self) -> list[str]:
        return ([f"muted for the bake (they would override its keys): {'; '.join(map(str, self.muted))}"] * bool(self.muted)
                + [f"set to FK, so the deform bones follow the keys on the FK controls: {', '.join(self.switched)}"]
                * bool(self.switched)
                + [f"your action {self.kept!r} plays on from an NLA track below the bake's"] * bool(self.kept))


def prepare_chain_bake(obj, rigs: Sequence[Rig], mute: bool) -> BakePrepared:
    """Before a bake onto one or more chains of a user's armature: the constraints that would override
    the keys muted with ``mute``, else refused; on a generated Rigify rig, each limb's FK/IK switch
    set to FK (the keys go on its FK controls); the user's active action moved to a track of its own
    that plays on below ours."""
    bones = [bone.name for rig in rigs for bone in rig.chain.bones]
    fighting = fighting_constraints(obj, bones)
    if fighting and not mute:
        raise ArmatureRLError(f"these constraints would override the bake's keys: {'; '.join(map(str, fighting))}; "
                              f"turn on Mute Constraints, or mute them yourself")
    if fighting:
        mute_constraints(obj, fighting)
    switched = set_fk_switches(obj, bones)
    return BakePrepared(fighting, switched, keep_user_action(obj, mute=False))
