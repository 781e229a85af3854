"""Chalk traces: the line the hand draws, growing with the animation."""

from __future__ import annotations

from typing import Iterable, Sequence

import bpy
import numpy as np

from ..armature_rl.drawing.chalk import contact_runs, pen_mask
from ..armature_rl.motion.timeline import LaidFigure
from .convention import (belongs_to, chalk_material, is_ours, link, mark, our_children, owner_key, parent_local,
                         poly_curve, remove_object, to_local)
from .board import BOARD_GAP_BOARD
from .chain_posing import channels_of_curves, rotations_of_channels, task_to_local
from .keys import assign, fill, interpolation_value, new_channels

TRACES_COLLECTION = "Armature RL traces"
CHALK_WIDTH = 2.0  # thesis units (1 cm at the presets' scale)
SAMPLES_PER_FRAME = 4


def traces_collection(scene):
    collection = next((c for c in bpy.data.collections
                       if is_ours(c, "traces") and c.get("armrl_name") == TRACES_COLLECTION), None)
    if collection is None:
        collection = bpy.data.collections.new(TRACES_COLLECTION)
        mark(collection, "traces", armrl_name=TRACES_COLLECTION)
    if collection.name not in scene.collection.children:
        scene.collection.children.link(collection)
    return collection


def sample_tip(figure: LaidFigure, curves: Sequence, samples_per_frame: int = SAMPLES_PER_FRAME) -> tuple:
    """The tip from the figure's first frame to its last as Blender plays the keys: (frames, hand (m, 3)).

    The joint angles are the F-curves' values between their keys (thinned
    keys included) and the hand their forward kinematics, which equals
    Blender's evaluated bone tail (tested); sampled ``samples_per_frame``
    times per frame.  LINEAR and CONSTANT curves are interpolated here as
    Blender does, in one numpy call per curve, so a long bake stays linear in
    its length; BEZIER ones are evaluated by Blender key by key.
    """
    count = max(int(round((figure.last - figure.first) * samples_per_frame)), 1) + 1
    frames = np.linspace(figure.first, figure.last, count)
    # And at every key: the played path's corners are there, so the chalk passes through each of them
    # whatever the timing (samples evenly in time alone cut them where the hand is fast).
    keyed = np.concatenate([key_frames(curve) for curve in curves]) if len(curves) else np.zeros(0)
    frames = np.unique(np.concatenate([frames, keyed[(keyed > figure.first) & (keyed < figure.last)]]))
    count = len(frames)
    if figure.rig.chain is not None:  # a user's bone chain: its bones' channels, as Blender plays them
        channels = channels_of_curves(curves, count, lambda curve: curve_values(curve, frames))
        return frames, figure.rig.chain.end_of_rotations(rotations_of_channels(figure.rig, channels))
    angles = np.column_stack([curve_values(curve, frames) for curve in curves])
    return frames, figure.rig.forward_kinematics(np.degrees(angles))


def key_frames(curve) -> np.ndarray:
    """The frames of one F-curve's keys."""
    keys = np.empty(2 * len(curve.keyframe_points), dtype=np.float32)
    curve.keyframe_points.foreach_get("co", keys)
    return keys[0::2].astype(float)


def curve_values(curve, frames: np.ndarray) -> np.ndarray:
    """One F-curve's values at ``frames``, as Blender plays it (see `sample_tip`)."""
    points = curve.keyframe_points
    keys = np.empty(2 * len(points), dtype=np.float32)
    points.foreach_get("co", keys)
    times, values = keys[0::2].astype(float), keys[1::2].astype(float)
    modes = np.empty(len(points), dtype=np.int32)
    points.foreach_get("interpolation", modes)
    kinds = set(np.unique(modes).tolist())
    if kinds == {interpolation_value('LINEAR')}:
        return np.interp(frames, times, values)
    if kinds == {interpolation_value('CONSTANT')}:
        return values[np.clip(np.searchsorted(times, frames, side="right") - 1, 0, len(values) - 1)]
    return np.array([curve.evaluate(frame) for frame in frames])


def build_trace(scene, arm_obj, figure: LaidFigure, curves: Sequence, collection=None,
                wiped_at: float | None = None, chalk_width: float = CHALK_WIDTH) -> list:
    """The chalk of one baked figure: a stroke where the tip touches the board, growing as it draws.

    The tip draws only while it is within the record's contact distance of
    the board plane (``params.contact``, 1 unit by default) and, for a written
    text, while its pen is down (the record's ``pen``, a flag per pose); each run of
    contact is one stroke, a curve through the tip's real positions, not a
    projection.  A stroke's ``bevel_factor_end`` is keyed LINEAR from 0 at
    its first frame to 1 at its last, with 'RESOLUTION' mapping: the factor
    is then a fraction of the points, sampled evenly in time, so the stroke
    ends where the tip is.  ('SPLINE' maps it to arc length, which the hand
    does not cover at a steady speed.)  With ``wiped_at``, the chalk is wiped
    off at that frame (``bevel_factor_start`` keyed to 1), so the next figure
    starts on a clean board.
    """
    rig = figure.rig
    collection = collection if collection is not None else traces_collection(scene)
    for old in our_children(arm_obj, "trace"):
        if old.get("armrl_figure") == figure.name:
            remove_object(old)
    _remove_trace_actions(figure.name, arm_obj)
    frames, hand = sample_tip(figure, curves)
    strokes = []
    touching = pen_mask(hand, rig.board_z, figure.contact)
    if figure.played is not None:
        touching = _between_frames(frames, touching)
    down = figure.pen_down_at(frames)  # a written text: pen up between strokes
    if down is not None:
        touching &= down
    for number, (begin, end) in enumerate(contact_runs(touching)):
        # Where the hand rests (a human timing's dwell) the samples repeat: one point each, the
        # reveal keyed at the points' own frames (Blender's bevel counts distinct points only).
        kept = np.flatnonzero(np.concatenate([[True], np.any(np.diff(hand[begin:end + 1], axis=0) != 0, axis=1)]))
        times = frames[begin:end + 1][kept]
        if rig.chain is None:
            points = to_local(hand[begin:end + 1][kept], rig.unit)
        else:
            # On a user's chain the chalk lies on the board's surface (the tip touches anywhere
            # within the contact distance in front of it): the tip's place in the plane, the
            # chalk's radius in front of the surface, so it is not drawn floating over a board
            # seen at an angle.
            on_board = hand[begin:end + 1][kept].copy()
            on_board[:, 2] = rig.board_z + BOARD_GAP_BOARD - 0.5 * chalk_width
            points = task_to_local(rig, on_board)
        if len(points) == 1 or np.ptp(points, axis=0).max() < 1e-9:  # a touch still shows a dot
            points = np.vstack([points[:1], points[:1] + [1e-4 * rig.unit, 0, 0]])
        name = f"{arm_obj.name} trace {figure.name} {number + 1}"
        curve = poly_curve(name, points, 0.5 * chalk_width * rig.unit)
        curve.bevel_factor_mapping_end = 'RESOLUTION'
        curve.bevel_factor_start = 0.0
        curve.bevel_factor_end = 1.0
        curve.materials.append(chalk_material())
        mark(curve, "trace", armrl_figure=figure.name)
        obj = bpy.data.objects.new(name, curve)
        first, last = float(frames[begin]), float(frames[end])
        mark(obj, "trace", armrl_figure=figure.name, armrl_stroke=number, armrl_first_frame=first,
             armrl_last_frame=last)
        parent_local(obj, arm_obj)
        obj.hide_select = True
        link(obj, collection)
        action = bpy.data.actions.new(f"ArmRL trace {figure.name} {number + 1}")
        mark(action, "trace_action", armrl_figure=figure.name, armrl_owner=owner_key(arm_obj))
        channels = [("bevel_factor_end", 0, "")] + ([("bevel_factor_start", 0, "")] if wiped_at else [])
        slot, fcurves = new_channels(action, curve, 'CURVE', channels)
        if last > first and len(times) > 1:
            fill(fcurves[0], *_reveal_keys(times, last), interpolation_value('LINEAR'))
        elif last > first:
            fill(fcurves[0], np.array([first, last]), np.array([0.0, 1.0]), interpolation_value('LINEAR'))
        else:
            fill(fcurves[0], np.array([first - 1.0, first]), np.array([0.0, 1.0]), interpolation_value('CONSTANT'))
        if wiped_at:
            fill(fcurves[1], np.array([first, float(wiped_at)]), np.array([0.0, 1.0]),
                 interpolation_value('CONSTANT'))
        assign(curve, action, slot)
        strokes.append(obj)
    return strokes


def _between_frames(frames: np.ndarray, touching: np.ndarray) -> np.ndarray:
    """Contact between whole frames as at the frames on either side (both touching): the played motion
    keeps the tip on the board frame by frame, which is what is seen; between two frames a very fast hand
    may leave it, and the chalk would break where the film shows none."""
    whole = np.isclose(frames, np.round(frames))
    at = np.round(frames[whole]).astype(np.int64)
    touch = np.zeros(int(at.max() - at.min()) + 1, dtype=bool)
    touch[at - at.min()] = touching[whole]
    low = np.clip(np.floor(frames).astype(np.int64) - at.min(), 0, len(touch) - 1)
    high = np.clip(np.ceil(frames).astype(np.int64) - at.min(), 0, len(touch) - 1)
    return touch[low] & touch[high]


def _reveal_keys(times: np.ndarray, last: float) -> tuple[np.ndarray, np.ndarray]:
    """Keys of a stroke's ``bevel_factor_end`` (the share of its points revealed) at the frames its
    points are drawn, ``last`` the end of the stroke: only where the pace changes (a rest), so a
    stroke drawn at an even pace keeps its two keys."""
    share = np.arange(len(times)) / (len(times) - 1)
    steps = np.diff(times)
    change = np.flatnonzero(~np.isclose(steps[1:], steps[:-1], rtol=1e-6, atol=1e-9)) + 1
    index = np.unique(np.concatenate([[0, len(times) - 1], change, change + 1]))
    index = index[index < len(times)]
    frames, values = times[index].astype(float), share[index]
    frames[-1] = max(frames[-1], last)
    return frames, values


def _remove_trace_actions(figure: str, arm_obj) -> None:
    for action in list(bpy.data.actions):
        if is_ours(action, "trace_action") and action.get("armrl_figure") == figure and belongs_to(action, arm_obj):
            bpy.data.actions.remove(action)


def remove_traces(arm_obj, keep: Iterable[str] = ()) -> list[str]:
    """Delete this rig's traces (with their actions) but those of the figures in ``keep``.

    Returns the figures whose traces went.
    """
    keep = {str(name) for name in keep}
    removed = []
    for obj in our_children(arm_obj, "trace"):
        figure = obj.get("armrl_figure")
        if figure not in keep:
            remove_object(obj)
            _remove_trace_actions(figure, arm_obj)
            removed.append(str(figure))
    return removed
