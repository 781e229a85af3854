"""The bake's secondary motion on our rig: the head looks at the chalk, the free arm hangs relaxed
(`armature_rl.motion.gaze`), as sparse Bezier keys on the two body objects.

Each part's keys are one action of ours (marked "look", owned by the rig), made anew by every bake and
the old one removed, so a second bake replaces them and one undo takes the bake back whole.  A part a
user animated (its active action is not ours) is left alone.
"""

from __future__ import annotations

from typing import Sequence

import bpy
import numpy as np
from mathutils import Matrix

from ..armature_rl.motion.gaze import arm_sway, head_aim, key_frames, per_frame
from ..armature_rl.motion.timeline import BakeOptions, LaidFigure
from .convention import C, belongs_to, is_ours, mark, our_children, owner_key, scene_fps, scene_of
from .keys import assign, fill, interpolation_value, new_channels
from .rig import HEAD as HEAD_SHAPE

HEAD = "head"
FREE_ARM = "free arm"
_SUFFIXES = {HEAD: " head", FREE_ARM: " left arm"}  # rigs built before the parts were marked


def body_part(arm_obj, part: str):
    """Our rig's mesh object of ``part`` (HEAD or FREE_ARM), or None (a rig with no board has no body)."""
    for obj in our_children(arm_obj, "body"):
        if obj.get("armrl_part") == part or (obj.get("armrl_part") is None and obj.name.endswith(_SUFFIXES[part])):
            return obj
    return None


def played_tips(laid: Sequence[LaidFigure]) -> tuple[int, np.ndarray]:
    """(first frame, the tip (F, 3) thesis units once a frame from there to the last figure's end), of
    the played motion where there is one, else of the learned poses at their keys."""
    times, tips = [], []
    for figure in laid:
        if figure.played is not None:
            times.append(figure.played.frames)
            tips.append(figure.rig.forward_kinematics(figure.played.angles))
        else:
            frames, index = figure.keys()
            times.append(frames)
            tips.append(figure.rig.forward_kinematics(figure.poses[index]))
    first, last = int(laid[0].first), int(laid[-1].last)
    return first, per_frame(np.concatenate(times), np.concatenate(tips), first, last)


def _rotation(thesis: np.ndarray) -> Matrix:
    """A rotation in the thesis frame as the armature-local one (C maps thesis to local)."""
    return Matrix((C @ thesis @ C.T).tolist())


def _about(axis: int, degrees: float) -> np.ndarray:
    c, s = np.cos(np.radians(degrees)), np.sin(np.radians(degrees))
    i, j = (axis + 1) % 3, (axis + 2) % 3
    rotation = np.eye(3)
    rotation[i, i], rotation[i, j], rotation[j, i], rotation[j, j] = c, -s, s, c
    return rotation


def _head_rotations(aim: np.ndarray) -> list[Matrix]:
    """Yaw about the thesis y axis, then pitch up (the head rests looking along thesis +z)."""
    return [_rotation(_about(1, yaw) @ _about(0, -pitch)) for yaw, pitch in aim]


def _arm_rotations(sway: np.ndarray) -> list[Matrix]:
    """Forward toward the board (about thesis x), then sideways (about thesis z), from the shoulder."""
    return [_rotation(_about(2, side) @ _about(0, -forward)) for forward, side in sway]


def _remove_old(arm_obj, part: str, keep=None) -> None:
    for old in list(bpy.data.actions):
        if old is not keep and is_ours(old, "look") and belongs_to(old, arm_obj) and old.get("armrl_part") == part:
            bpy.data.actions.remove(old)


def _key_part(obj, arm_obj, part: str, first: int, rotations: Sequence[Matrix]) -> None:
    """``obj``'s rotation keyed at a few frames a second (`gaze.key_frames`) in a new action of ours."""
    action = bpy.data.actions.new(f"ArmRL {part}")
    mark(action, "look", armrl_owner=owner_key(arm_obj), armrl_part=part)
    obj.rotation_mode = 'XYZ'
    slot, curves = new_channels(action, obj, 'OBJECT', [("rotation_euler", k, part) for k in range(3)])
    kept = key_frames(len(rotations))
    eulers, previous = [], None
    for i in kept:  # each Euler near the one before, so no curve jumps by a turn
        previous = rotations[i].to_euler('XYZ', previous) if previous is not None else rotations[i].to_euler('XYZ')
        eulers.append(tuple(previous))
    values = np.array(eulers)
    bezier = interpolation_value("BEZIER")
    for k, curve in enumerate(curves):
        fill(curve, first + kept.astype(float), values[:, k], bezier)
    _remove_old(arm_obj, part, keep=action)
    assign(obj, action, slot)
    action.name = f"ArmRL {part}"


def key_body(arm_obj, laid: Sequence[LaidFigure], options: BakeOptions) -> list[str]:
    """The head's and the free arm's keys for the figures just baked on our rig (``options.look`` ON),
    or none (OFF: our old ones go and the parts stand as built); the parts keyed."""
    keyed = []
    for part in (HEAD, FREE_ARM):
        obj = body_part(arm_obj, part)
        animation = obj.animation_data if obj is not None else None
        if animation is not None and animation.action is not None and not is_ours(animation.action, "look"):
            continue  # the user's own animation of our body
        if options.look != "ON" or obj is None or laid[0].rig.chain is not None:
            _remove_old(arm_obj, part)
            if obj is not None:
                obj.rotation_euler = (0.0, 0.0, 0.0)
            continue
        first, tips = played_tips(laid)
        fps = scene_fps(scene_of(arm_obj))
        if part == HEAD:
            rotations = _head_rotations(head_aim(tips, np.asarray(HEAD_SHAPE[0]), fps))
        else:
            rotations = _arm_rotations(arm_sway(tips, laid[0].rig.unit, fps))
        _key_part(obj, arm_obj, part, first, rotations)
        keyed.append(part)
    return keyed
