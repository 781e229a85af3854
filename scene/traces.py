"""Chalk traces: the line the hand draws, growing with the animation."""

from __future__ import annotations

from typing import Iterable

import bpy
import numpy as np

from ..armature_rl.rig import Rig
from .board import drawing_local_y
from .convention import (chalk_material, is_ours, link, mark, our_children, parent_local, poly_curve,
                         remove_object, to_local)
from .keys import assign, fill, interpolation_value, new_channels
from .rig import evaluated_hand
from .timeline import LaidFigure

TRACES_COLLECTION = "Armature RL traces"
CHALK_WIDTH = 1.2  # thesis units


def traces_collection(scene):
    collection = next((c for c in bpy.data.collections
                       if is_ours(c, "traces") and c.get("armrl_name") == TRACES_COLLECTION), None)
    if collection is None:
        collection = bpy.data.collections.new(TRACES_COLLECTION)
        mark(collection, "traces", armrl_name=TRACES_COLLECTION)
    if collection.name not in scene.collection.children:
        scene.collection.children.link(collection)
    return collection


def build_trace(scene, arm_obj, rig: Rig, figure: LaidFigure, collection=None,
                chalk_width: float = CHALK_WIDTH) -> bpy.types.Object:
    """The chalk line of one laid-out figure, growing with the animation.

    The hand is sampled every frame from Blender's own evaluation (so the
    line follows the interpolated joints, not straight segments) and laid
    on the drawing plane in front of the board.  ``bevel_factor_end`` is
    keyed LINEAR from 0 at the figure's first frame to 1 at its last, with
    'RESOLUTION' mapping: the factor is then a fraction of the points, one
    per frame, so the line ends at the hand's point of the current frame.
    ('SPLINE' maps it to arc length, which the hand does not cover at a
    steady speed.)
    """
    name_of_figure, first, last = figure.name, figure.first, figure.last
    collection = collection if collection is not None else traces_collection(scene)
    for old in our_children(arm_obj, "trace"):
        if old.get("armrl_figure") == name_of_figure:
            remove_object(old)
    _remove_trace_actions(name_of_figure, arm_obj.name)

    previous = scene.frame_current
    hands = []
    try:
        for frame in range(first, last + 1):
            scene.frame_set(frame)
            hands.append(evaluated_hand(arm_obj))
    finally:
        scene.frame_set(previous)
    points = to_local(np.asarray(hands), rig.unit)
    points[:, 1] = drawing_local_y(rig)
    if np.ptp(points, axis=0).max() < 1e-9:  # a hand that never moves still shows a dot
        points[-1] += [1e-4 * rig.unit, 0, 0]

    name = f"{arm_obj.name} trace {name_of_figure}"
    curve = poly_curve(name, points, 0.5 * chalk_width * rig.unit)
    curve.bevel_factor_mapping_end = 'RESOLUTION'
    curve.bevel_factor_start = 0.0
    curve.bevel_factor_end = 1.0
    curve.materials.append(chalk_material())
    mark(curve, "trace", armrl_figure=name_of_figure)
    obj = bpy.data.objects.new(name, curve)
    mark(obj, "trace", armrl_figure=name_of_figure, armrl_first_frame=first, armrl_last_frame=last)
    parent_local(obj, arm_obj)
    obj.hide_select = True
    link(obj, collection)

    action = bpy.data.actions.new(f"ArmRL trace {name_of_figure}")
    mark(action, "trace_action", armrl_figure=name_of_figure, armrl_object=arm_obj.name)
    slot, (fcurve,) = new_channels(action, curve, 'CURVE', [("bevel_factor_end", 0, "")])
    fill(fcurve, np.array([first, last], dtype=float), np.array([0.0, 1.0]), interpolation_value('LINEAR'))
    assign(curve, action, slot)
    return obj


def _remove_trace_actions(figure: str, owner_name: str) -> None:
    for action in list(bpy.data.actions):
        if (is_ours(action, "trace_action") and action.get("armrl_figure") == figure
                and action.get("armrl_object") == owner_name):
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
            _remove_trace_actions(figure, arm_obj.name)
            removed.append(str(figure))
    return removed
