"""A user's chain's keys chosen by where its tip goes (`key_fit.fit_keys`), as its bones' channels play.

On our arm each joint is one F-curve.  On a chain a bone holds its DOFs in its own rotation mode
(`chain_posing.bone_values`): a quaternion bone's four channels interpolate between its keys to a
rotation no DOF angles describe, and a bone is keyed on all its channels at once.  So the fit keeps
keys per DOF, a bone keys where any of its DOFs does, and the tip is judged as Blender plays those
channels (`chain.end_of_rotations`): within the key tolerance of the learned path, half of it along
the path of where the timing has it, touching the board where the learned path does.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..armature_rl.motion.key_fit import fit_keys, test_times
from ..armature_rl.core.rig import Rig
from .chain_posing import BoneChannels, rotations_of_channels
from .keys import clear_keys, fill

# (bone masks {bone: (n,) bool}, times (m,)) -> each bone's channel values (m, k) at the times
ChannelPlayer = Callable[[dict, np.ndarray], dict]


def bone_columns(rig: Rig, bones) -> dict[str, list]:
    """The DOF columns of each keyed bone."""
    chain = rig.chain
    return {name: [j for j, (bone, _axis) in enumerate(chain.dofs) if chain.bones[bone].name == name]
            for name in bones}


def linear_channels(frames: np.ndarray, values: dict[str, BoneChannels]) -> ChannelPlayer:
    """LINEAR F-curves: each channel straight between its bone's kept keys."""
    def play(kept: dict, at: np.ndarray) -> dict:
        return {name: np.column_stack([np.interp(at, frames[kept[name]], column[kept[name]])
                                       for column in channels.values.T])
                for name, channels in values.items()}
    return play


def fit_chain_keys(rig: Rig, frames: np.ndarray, poses: np.ndarray, values: dict[str, BoneChannels],
                   keep: list, tolerance: float, board: tuple | None,
                   play: ChannelPlayer | None = None) -> dict[str, np.ndarray]:
    """Which keys each bone keeps ({bone: (n,) bool}) of keys at ``frames`` holding ``poses`` (n, J),
    whose channels hold ``values`` (`bone_values`); ``play`` plays the channels (default LINEAR)."""
    columns = bone_columns(rig, values)
    at = test_times(frames)
    play = play or linear_channels(frames, values)

    def kept_of(masks: np.ndarray) -> dict:
        return {name: masks[:, cols].any(axis=1) for name, cols in columns.items()}

    def tips(masks: np.ndarray) -> np.ndarray:
        played = play(kept_of(masks), at)
        channels = {name: BoneChannels(values[name].path, values[name].indices, played[name]) for name in values}
        return rig.chain.end_of_rotations(rotations_of_channels(rig, channels))

    masks = fit_keys(frames, poses, rig.forward_kinematics, keep, tolerance, board, tips=tips)
    return kept_of(masks)


def curve_writer(curves, owners: list, frames: np.ndarray, values: dict[str, BoneChannels], interpolation: int):
    """(write, play): ``write(kept)`` fills each F-curve with its bone's kept keys (``owners``: the bone and
    channel column of each curve); ``play`` writes them and evaluates them as Blender does (Bezier)."""
    def write(kept: dict) -> None:
        for curve, (name, column) in zip(curves, owners):
            clear_keys(curve)
            fill(curve, frames[kept[name]], values[name].values[kept[name], column], interpolation)

    def play(kept: dict, at: np.ndarray) -> dict:
        write(kept)
        played: dict = {}
        for curve, (name, _column) in zip(curves, owners):
            played.setdefault(name, []).append([curve.evaluate(t) for t in at])
        return {name: np.column_stack(columns) for name, columns in played.items()}

    return write, play
