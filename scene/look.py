"""The bake's secondary motion on our rig: the head looks at the chalk, the free arm hangs relaxed
(`armature_rl.motion.gaze`), as sparse Bezier keys on the two body objects; on a user's chain, only the
head bone the user names (``look_bone``), never by default: keys outside the chain change the user's rig.

Each part's keys are one action of ours (marked "look", owned by the rig), made anew by every bake and
the old one removed, so a second bake replaces them and one undo takes the bake back whole.  A part a
user animated (its active action is not ours) is left alone.
"""

from __future__ import annotations

from typing import Sequence

import bpy
import numpy as np
from mathutils import Matrix

from ..armature_rl.common.errors import ArmatureRLError
from ..armature_rl.motion.gaze import arm_sway, head_aim, key_frames, per_frame
from ..armature_rl.motion.timeline import BakeOptions, LaidFigure
from .convention import C, belongs_to, is_ours, mark, our_children, owner_key, scene_fps, scene_of
from .chain import no_bone
from .chain_posing import task_to_local
from .keys import assign, fill, interpolation_value, new_channels
from .rig import HEAD as HEAD_SHAPE

HEAD = "head"
FREE_ARM = "free arm"
LOOK_BONE = "look bone"
LOOK_TRACK = "Armature RL look"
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


def _channel_values(rotations: Sequence[Matrix], mode: str) -> tuple[str, np.ndarray]:
    """(the rotation property, its values (K, n)) of ``rotations`` in a rotation ``mode``, each value
    near the one before (no Euler jumps by a turn, no quaternion flips sign)."""
    values, previous = [], None
    for rotation in rotations:
        if mode in ('QUATERNION', 'AXIS_ANGLE'):
            turn = rotation.to_quaternion()
            if previous is not None:
                turn.make_compatible(previous)
            previous = turn
            if mode == 'AXIS_ANGLE':
                axis, angle = turn.to_axis_angle()
                values.append((angle, *axis))
            else:
                values.append(tuple(turn))
        else:
            previous = rotation.to_euler(mode, previous) if previous is not None else rotation.to_euler(mode)
            values.append(tuple(previous))
    path = {'QUATERNION': "rotation_quaternion", 'AXIS_ANGLE': "rotation_axis_angle"}.get(mode, "rotation_euler")
    return path, np.array(values)


def _look_action(arm_obj, owner, part: str, prefix: str, mode: str, first: int, rotations: Sequence[Matrix]):
    """A new action of ours keying ``rotations`` (one a frame from ``first``) at a few frames a second
    (`gaze.key_frames`) on ``owner`` (an object, or a bone's ``pose.bones[...]`` ``prefix``): (action, slot)."""
    action = bpy.data.actions.new(f"ArmRL {part}")
    mark(action, "look", armrl_owner=owner_key(arm_obj), armrl_part=part)
    kept = key_frames(len(rotations), scene_fps(scene_of(arm_obj)))
    path, values = _channel_values([rotations[i] for i in kept], mode)
    slot, curves = new_channels(action, owner, 'OBJECT', [(prefix + path, k, part) for k in range(values.shape[1])])
    bezier = interpolation_value("BEZIER")
    for k, curve in enumerate(curves):
        fill(curve, first + kept.astype(float), values[:, k], bezier)
    return action, slot


def _key_part(obj, arm_obj, part: str, first: int, rotations: Sequence[Matrix]) -> None:
    """``obj``'s rotation keyed sparsely in a new action of ours, the old one removed."""
    obj.rotation_mode = 'XYZ'
    action, slot = _look_action(arm_obj, obj, part, "", 'XYZ', first, rotations)
    _remove_old(arm_obj, part, keep=action)
    assign(obj, action, slot)
    action.name = f"ArmRL {part}"


def check_look_bone(arm_obj, laid: Sequence[LaidFigure], options: BakeOptions) -> str | None:
    """The head bone to key on a user's chain, checked before the scene changes, or None (not named,
    look OFF, or our rig, whose head is its own)."""
    name = options.look_bone
    if options.look != "ON" or not name or laid[0].rig.chain is None:
        return None
    if name not in arm_obj.data.bones:
        raise ArmatureRLError(f"Look Bone (--look-bone): {no_bone(arm_obj, name)}; nothing was changed")
    if any(name == bone.name for figure in laid for bone in figure.rig.chain.bones):
        raise ArmatureRLError(f"Look Bone (--look-bone) {name!r} is a bone of the drawing chain: name a head "
                              f"bone outside it; nothing was changed")
    return name


def _bone_rotations(arm_obj, laid: Sequence[LaidFigure], name: str) -> tuple[int, list[Matrix]]:
    """(first frame, the bone's pose rotation per frame) turning it from its rest, which faces the
    armature's -Y, toward the chalk; its parents taken at rest (a user's own neck keys add to it)."""
    rig = laid[0].rig
    first, tips = played_tips(laid)
    bone = arm_obj.data.bones[name]
    eye = (np.array(bone.head_local) + np.array(bone.tail_local)) / 2
    # The armature's (x, -y, z) are a thesis frame's (x, z, y): C maps one to the other, as on our rig.
    aim = head_aim(task_to_local(rig, tips) @ C, eye @ C, scene_fps(scene_of(arm_obj)))
    rest = np.array(bone.matrix_local.to_3x3().normalized())
    turns = [np.array(turn) for turn in _head_rotations(aim)]
    return first, [Matrix((rest.T @ turn @ rest).tolist()) for turn in turns]


def _remove_look_tracks(arm_obj) -> None:
    animation = arm_obj.animation_data
    for track in list(animation.nla_tracks) if animation is not None else []:
        if track.name.startswith(LOOK_TRACK) and all(s.action is None or is_ours(s.action, "look")
                                                     for s in track.strips):
            animation.nla_tracks.remove(track)


def _key_look_bone(arm_obj, laid: Sequence[LaidFigure], name: str | None) -> None:
    """The look bone's keys as a strip of our track "Armature RL look" over the chain's (REPLACE keys
    only the channels it has: that bone's rotation), or none; the old ones go."""
    _remove_look_tracks(arm_obj)
    _remove_old(arm_obj, LOOK_BONE)
    if name is None:
        return
    first, rotations = _bone_rotations(arm_obj, laid, name)
    pbone = arm_obj.pose.bones[name]
    prefix = f'pose.bones["{bpy.utils.escape_identifier(name)}"].'
    action, slot = _look_action(arm_obj, arm_obj, LOOK_BONE, prefix, pbone.rotation_mode, first, rotations)
    mark(action, "look", armrl_bone=name)
    track = arm_obj.animation_data_create().nla_tracks.new()
    track.name = LOOK_TRACK
    strip = track.strips.new(action.name, first, action)
    if slot is not None and hasattr(strip, "action_slot"):
        strip.action_slot = slot
    strip.blend_type = 'REPLACE'
    strip.extrapolation = 'HOLD'


def key_body(arm_obj, laid: Sequence[LaidFigure], options: BakeOptions, look_bone: str | None = None) -> list[str]:
    """The head's and the free arm's keys for the figures just baked on our rig (``options.look`` ON),
    or none (OFF: our old ones go and the parts stand as built); on a user's chain, the ``look_bone``'s
    (`check_look_bone`) or none; the parts keyed."""
    if laid[0].rig.chain is not None:
        _key_look_bone(arm_obj, laid, look_bone)
        return [] if look_bone is None else [look_bone]
    keyed = []
    for part in (HEAD, FREE_ARM):
        obj = body_part(arm_obj, part)
        animation = obj.animation_data if obj is not None else None
        if animation is not None and animation.action is not None and not is_ours(animation.action, "look"):
            continue  # the user's own animation of our body
        if options.look != "ON" or obj is None:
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
