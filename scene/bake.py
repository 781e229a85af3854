"""Bake: learned action strings become keyframes on the rig, through one public `bake`.

The figures go one after another as strips of ONE NLA track "Armature RL"
(strips default to HOLD, and an upper track's strip would cover every other
frame), or, with ``active_action``, the only figure becomes the rig's
active action.  The engine lays the figures out (`armature_rl.motion.timeline.lay_out`)
before the scene changes, and the bake keys them from what it was handed.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Sequence

import bpy
import numpy as np

from ..armature_rl.common.errors import ArmatureRLError, one_line
from ..armature_rl.core.rig import Rig
from ..armature_rl.motion.key_fit import chalk_times, fit_keys, keep_chalk, test_times
from ..armature_rl.motion.timeline import BakeOptions, LaidFigure
from .chain_keys import bone_columns, curve_writer, fit_chain_keys
from .chain_posing import bone_values
from .convention import belongs_to, fit_name, is_ours, mark, owner_key, scene_of
from .played_keys import played_curves
from .keys import assign, clear_keys, fill, interpolation_value, new_channels, thin_keys
from .look import check_look_bone, key_body
from .traces import build_trace, remove_traces, traces_collection

TRACK_NAME = "Armature RL"


@dataclass
class Baked:
    """What `bake` made: the actions, each figure's (first, last) frame, the traces."""

    actions: list
    frames: list
    traces: list
    removed_traces: list


def _action_name(figure: str) -> str:
    return f"ArmRL {figure}"


def _make_action(arm_obj, figure: LaidFigure, options: BakeOptions):
    """A new action keying each joint's Z rotation at the figure's pose frames, or the played motion's
    sparse Bezier keys when the engine laid one out (`played_keys`): (action, slot, curves).

    Keys are thinned by ``options.thinning`` (every vertex's pose keeps its
    key).  Nothing else changes: the figure's earlier action stays until
    `_retire_old_actions` (so a failure later leaves the scene as it was).
    """
    record, rig = figure.record, figure.rig
    action = bpy.data.actions.new(_action_name(figure.name))  # named properly by _retire_old_actions
    mark(action, "action", armrl_figure=figure.name, armrl_owner=owner_key(arm_obj),
         armrl_actions=record.actions, armrl_start_frame=int(figure.first),
         armrl_timing=options.timing, armrl_speed=options.speed,
         armrl_frames_per_action=options.frames_per_action, armrl_seed=int(record.data.get("seed", 0) or 0),
         armrl_params=json.dumps(dict(record.params)), armrl_interpolation=options.interpolation,
         armrl_key_tolerance=options.key_tolerance, armrl_motion="SMOOTH" if figure.played else "LEARNED")
    action.use_fake_user = True
    if figure.played is not None:
        if rig.chain is not None:
            mark(action, "action", armrl_chain=[bone.name for bone in rig.chain.bones],
                 armrl_end_effector=rig.chain.end_name)
        return (action, *played_curves(action, arm_obj, figure))
    if rig.chain is not None:
        return _chain_action(action, arm_obj, rig, figure, options)
    channels = [(f'pose.bones["{bpy.utils.escape_identifier(j.bone)}"].rotation_euler', 2, j.bone)
                for j in rig.joints]
    slot, curves = new_channels(action, arm_obj, 'OBJECT', channels)
    interpolation = interpolation_value(options.interpolation)
    frames, index = figure.keys()
    keep = _vertex_keys(figure, index)
    if options.interpolation != "CONSTANT" and options.key_tolerance > 0 and options.thinning > 0:
        # The fit keeps a rest's two keys (the hold), not every vertex's: `fine` has a vertex every 2
        # units, and the played path passes within the tolerance of each anyway.
        _fit_curves(curves, figure, frames, index, _rest_keys(index), options)
        return action, slot, curves
    for k, curve in enumerate(curves):
        angles = figure.poses[index, k]
        kept = thin_keys(frames, angles, options.thinning, keep, options.interpolation)
        fill(curve, frames[kept], np.radians(angles[kept]), interpolation)
    return action, slot, curves


def _fit_curves(curves: Sequence, figure: LaidFigure, frames: np.ndarray, index: np.ndarray, keep: list,
                options: BakeOptions) -> None:
    """Each joint's fewest keys that keep the tip, as Blender plays them, within the key tolerance of the
    learned path and its timing (`key_fit.fit_keys`); Bezier curves are judged by Blender's own evaluation."""
    rig, poses = figure.rig, figure.poses[index]
    interpolation = interpolation_value(options.interpolation)
    board = (rig.board_z, figure.contact) if rig.board_z is not None else None

    def write(masks: np.ndarray) -> None:
        for k, curve in enumerate(curves):
            clear_keys(curve)
            fill(curve, frames[masks[:, k]], np.radians(poses[masks[:, k], k]), interpolation)

    def player(at: np.ndarray):
        def played(masks: np.ndarray) -> np.ndarray:  # Blender's Bezier between the kept keys, at ``at``
            write(masks)
            return np.degrees(np.column_stack([[curve.evaluate(t) for t in at] for curve in curves]))
        return played if options.interpolation == "BEZIER" else None

    masks = fit_keys(frames, poses, rig.forward_kinematics, keep, options.key_tolerance, board,
                     player(test_times(frames)))
    ideal = figure.ideal
    if ideal and board is not None:  # the chalk's metrics as the learned path's (within 0.02)
        at = chalk_times(frames)
        down = figure.pen_down_at(at)
        masks = keep_chalk(frames, poses, masks, rig.forward_kinematics, ideal, board, down, player(at))
    # Bezier between a staircase's keys eases off the path, and the fit may then need more keys than
    # the thinning in degrees keeps: the fewer of the two is written.
    thinned = np.column_stack([thin_keys(frames, poses[:, k], options.thinning, keep, options.interpolation)
                               for k in range(poses.shape[1])])
    write(masks if masks.sum() <= thinned.sum() else thinned)


def _vertex_keys(figure: LaidFigure, index: np.ndarray) -> list:
    """The keys at a vertex's pose (both of a pose that rests), which thinning keeps."""
    return np.flatnonzero(np.isin(index, figure.vertex_poses)).tolist()


def _rest_keys(index: np.ndarray) -> list:
    """The two keys of each pose that rests (a pose keyed twice)."""
    twice = np.flatnonzero(index[1:] == index[:-1])
    return sorted({*twice.tolist(), *(twice + 1).tolist()})


def _chain_action(action, arm_obj, rig: Rig, figure: LaidFigure, options: BakeOptions):
    """`_make_action` on a user's bone chain: each bone's channels in its own rotation mode (`bone_values`),
    a bone keyed where any of its DOFs is: by the key tolerance as the tip plays (`chain_keys`), or thinned
    (a key goes where every one of its DOFs' curves passes within the thinning anyway), the fewer of the
    two; the action names the chain's bones and end effector."""
    chain = rig.chain
    mark(action, "action", armrl_chain=[bone.name for bone in chain.bones], armrl_end_effector=chain.end_name)
    frames, index = figure.keys()
    keep = _vertex_keys(figure, index)
    poses = figure.poses[index]
    values = bone_values(rig, poses)
    channels, owners = [], []
    for name, (path, indices, _values) in values.items():
        for k, channel in enumerate(indices):
            channels.append((f'pose.bones["{bpy.utils.escape_identifier(name)}"].{path}', channel, name))
            owners.append((name, k))
    slot, curves = new_channels(action, arm_obj, 'OBJECT', channels)
    write, bezier = curve_writer(curves, owners, frames, values, interpolation_value(options.interpolation))
    kept = {name: np.logical_or.reduce([thin_keys(frames, poses[:, j], options.thinning, keep, options.interpolation)
                                        for j in columns]) for name, columns in bone_columns(rig, values).items()}
    if options.interpolation != "CONSTANT" and options.key_tolerance > 0 and options.thinning > 0:
        board = (rig.board_z, figure.contact) if rig.board_z is not None else None
        fitted = fit_chain_keys(rig, frames, poses, values, _rest_keys(index), options.key_tolerance, board,
                                bezier if options.interpolation == "BEZIER" else None)
        if sum(m.sum() for m in fitted.values()) <= sum(m.sum() for m in kept.values()):
            kept = fitted
    write(kept)
    return action, slot, curves


def _retire_old_actions(arm_obj, new_actions: Sequence) -> None:
    """Remove the actions we made earlier for these figures on this armature; name the new ones.
    Our tracks lose the strips that played them, and a track left with none goes."""
    animation = arm_obj.animation_data
    # Our tracks are told by their actions, so find them before the old actions go: a track whose
    # every strip played one would then look like a user's, and keep strips playing nothing.
    ours = [t for t in animation.nla_tracks if is_our_track(t)] if animation is not None else []
    for action in new_actions:
        figure = action["armrl_figure"]
        for old in list(bpy.data.actions):
            if (old not in new_actions and is_ours(old, "action") and old.get("armrl_figure") == figure
                    and belongs_to(old, arm_obj)):
                bpy.data.actions.remove(old)
        action.name = _action_name(figure)  # a user's action of that name makes ours .001
    for track in ours:
        for strip in list(track.strips):
            if strip.action is None:
                track.strips.remove(strip)
        if not len(track.strips):
            animation.nla_tracks.remove(track)


def is_our_track(track) -> bool:
    """A track this extension made: its name, and every strip playing one of our actions (a
    user's track that happens to share the name holds other actions, or none, and is kept)."""
    strips = list(track.strips)
    return (track.name.startswith(TRACK_NAME) and bool(strips)
            and all(strip.action is None or is_ours(strip.action, "action") for strip in strips)
            and any(strip.action is not None for strip in strips))


def keep_user_action(arm_obj, mute: bool = True) -> str | None:
    """Move a user's active action (not one of ours) onto a muted NLA track of its own, so a bake
    never leaves it with no user; its name, or None when there was none.  On a user's own character
    (``mute`` False) the track plays, below ours: the bones the bake does not key keep their animation."""
    animation = arm_obj.animation_data
    action = animation.action if animation is not None else None
    if action is None or is_ours(action):
        return None
    track = animation.nla_tracks.new()
    track.name = f"{action.name} (kept)"
    start = int(action.frame_range[0])
    strip = track.strips.new(fit_name(action.name, 60), start, action)
    if hasattr(animation, "action_slot") and hasattr(strip, "action_slot") and animation.action_slot is not None:
        strip.action_slot = animation.action_slot
    track.mute = mute
    track.lock = False
    animation.action = None
    return action.name


def user_frames(scene) -> tuple[int, int] | None:
    """The frames the user's own animation in ``scene`` plays (actions and unmuted NLA strips that are
    not ours, on any object), or None."""
    spans = []
    for obj in scene.objects:
        animation = obj.animation_data
        if animation is None:
            continue
        if animation.action is not None and not is_ours(animation.action):
            spans.append(tuple(animation.action.frame_range))
        for track in animation.nla_tracks:
            if not track.mute:
                spans.extend((s.frame_start, s.frame_end) for s in track.strips
                             if s.action is not None and not is_ours(s.action) and not s.mute)
    if not spans:
        return None
    return math.floor(min(s[0] for s in spans)), math.ceil(max(s[1] for s in spans))


def set_frame_range(scene, first: int, last: int) -> None:
    """The scene's range holds the bake (``first``..``last``) and, beyond it, the user's own
    animation: a bake never cuts a user's animation out of playback."""
    mine = user_frames(scene)
    if mine is not None:
        first, last = min(first, mine[0]), max(last, mine[1])
    scene.frame_start, scene.frame_end = first, max(last, first + 1)


def _set_frame_range(arm_obj, laid: Sequence[LaidFigure]) -> None:
    set_frame_range(scene_of(arm_obj), laid[0].first, laid[-1].last)


def _bake_active(arm_obj, made: Sequence) -> None:
    (action, slot, _curves), = made
    keep_user_action(arm_obj)
    assign(arm_obj, action, slot)
    _retire_old_actions(arm_obj, [action])


def track_name(rig: Rig) -> str:
    """Our NLA track's name on this rig: one per bone chain of a user's armature (two arms bake side by
    side, each on its own bones), else the one track of our rig."""
    return TRACK_NAME if rig.chain is None else fit_name(f"{TRACK_NAME} {rig.chain.bones[0].name}")


def _same_track(track, name: str) -> bool:
    """``track`` is named ``name`` (or Blender's ``name.001`` while the old one was there)."""
    base, _dot, number = track.name.rpartition(".")
    return track.name == name or (base == name and number.isdigit())


def _bake_track(arm_obj, laid: Sequence[LaidFigure], made: Sequence, name: str = TRACK_NAME) -> None:
    """The figures' actions as strips of ONE new NLA track ``name``; the old track of that name and its
    actions go only once it is made (our tracks of other chains stay)."""
    had_animation = arm_obj.animation_data is not None
    animation = arm_obj.animation_data_create()
    track = None
    try:
        track = animation.nla_tracks.new()
        track.name = name  # "Armature RL.001" while the old track is there
        for i, ((action, slot, _curves), figure) in enumerate(zip(made, laid)):
            strip = track.strips.new(action.name, int(figure.first), action)
            if slot is not None and hasattr(strip, "action_slot"):
                strip.action_slot = slot
            strip.blend_type = 'REPLACE'
            # The first strip holds its start pose before it; later ones hold
            # their last pose through the gap (HOLD is only legal on the first).
            strip.extrapolation = 'HOLD' if i == 0 else 'HOLD_FORWARD'
    except RuntimeError as error:  # Blender refused a strip: put everything back as it was
        if track is not None:
            animation.nla_tracks.remove(track)
        for action, _slot, _curves in made:
            bpy.data.actions.remove(action)
        if not had_animation:
            arm_obj.animation_data_clear()
        raise ArmatureRLError(f"Blender refused the figures' NLA strips ({one_line(str(error))}); "
                              f"nothing was changed") from None
    for old in [t for t in animation.nla_tracks if t != track and is_our_track(t) and _same_track(t, name)]:
        animation.nla_tracks.remove(old)
    actions = [action for action, _slot, _curves in made]
    _retire_old_actions(arm_obj, actions)
    track.name = name
    for strip, action in zip(track.strips, actions):
        strip.name = action.name
    keep_user_action(arm_obj)
    animation.action = None  # an active action would play over the strips


def bake(scene, arm_obj, laid: Sequence[LaidFigure], options: BakeOptions = BakeOptions()) -> Baked:
    """The bake, for the panel, the command line and the tests: keys, then chalk traces, of the
    figures the engine laid out (`armature_rl.motion.timeline.lay_out`, at the scene's `scene_fps`).

    Traces of figures not baked now would grow while the arm draws
    something else, so they are removed; with ``options.traces`` False every
    trace of this rig goes (they would no longer match the new timing),
    otherwise each baked figure gets its trace anew, sampled from the keys
    just made.
    """
    laid = list(laid)
    if not laid:
        raise ArmatureRLError("no figures to bake")
    if options.active_action and len(laid) != 1:
        raise ArmatureRLError(f"an active action holds one figure, got {len(laid)}")
    look_bone = check_look_bone(arm_obj, laid, options)
    made = []
    try:
        for figure in laid:
            made.append(_make_action(arm_obj, figure, options))
    except BaseException:
        for action, _slot, _curves in made:
            bpy.data.actions.remove(action)
        raise
    if options.active_action:
        _bake_active(arm_obj, made)
    else:
        _bake_track(arm_obj, laid, made, track_name(laid[0].rig))
    _set_frame_range(arm_obj, laid)
    key_body(arm_obj, laid, options, look_bone)
    removed = remove_traces(arm_obj, keep=[figure.name for figure in laid] if options.traces else ())
    traces = []
    if options.traces:
        collection = traces_collection(scene)
        for index, (figure, (_action, _slot, curves)) in enumerate(zip(laid, made)):
            following = laid[index + 1].first if options.wipe and index + 1 < len(laid) else None
            traces.extend(build_trace(scene, arm_obj, figure, curves, collection, wiped_at=following))
    return Baked([action for action, _slot, _curves in made], [(figure.first, figure.last) for figure in laid],
                 traces, removed)
