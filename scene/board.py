"""The blackboard: a plane behind the drawing plane z = c, with faint guides of the figures."""

from __future__ import annotations

from typing import Iterable

import bpy
import numpy as np

from ..armature_rl.rig import Rig
from .convention import link, mark, material, our_children, parent_local, poly_curve, remove_object, to_local

# Sizes in thesis units, chosen for arms of about the presets' size (links of 85 and 55).
BOARD_SIZE = (360.0, 300.0)
BOARD_MARGIN = 20.0
# The board sits this far behind the drawing plane (away from the camera) so
# the trace in front of it is never inside it.  arm2 draws in the plane of
# its own body, so its board goes behind the arm's meshes.
BOARD_GAP_BOARD = 1.0
BOARD_GAP_PLANAR = 12.0


def board_local_y(rig: Rig) -> float:
    board_z = rig.board_z if rig.board_z is not None else 0.0
    gap = BOARD_GAP_BOARD if rig.board_z is not None else BOARD_GAP_PLANAR
    # Local y = -unit * z; the camera looks from -y, so "behind" is +y.
    return rig.unit * (-board_z + gap)


def drawing_local_y(rig: Rig) -> float:
    """Armature-local y of the drawing plane z = c (local y = -unit * z)."""
    board_z = rig.board_z if rig.board_z is not None else 0.0
    return -rig.unit * board_z


def build_board(scene, rig: Rig, arm_obj, guides: Iterable = ()) -> bpy.types.Object:
    """The blackboard behind the drawing plane, with optional faint guides.

    ``guides`` is a list of (name, vertices (n,3) in the thesis frame), e.g.
    the ideal figures; the board is 360x300 thesis units centred on the
    shoulder, grown to hold the guides plus a margin.
    """
    guides = [(str(n), np.atleast_2d(np.asarray(v, dtype=float))) for n, v in guides]
    half_w, half_h = BOARD_SIZE[0] / 2, BOARD_SIZE[1] / 2
    x0, x1, y0, y1 = -half_w, half_w, -half_h, half_h
    for _, vertices in guides:
        if len(vertices):
            x0 = min(x0, vertices[:, 0].min() - BOARD_MARGIN)
            x1 = max(x1, vertices[:, 0].max() + BOARD_MARGIN)
            y0 = min(y0, vertices[:, 1].min() - BOARD_MARGIN)
            y1 = max(y1, vertices[:, 1].max() + BOARD_MARGIN)
    u, y = rig.unit, board_local_y(rig)
    # Counter-clockwise seen from -y, so the face normal points at the camera.
    corners = [(x0 * u, y, y0 * u), (x1 * u, y, y0 * u), (x1 * u, y, y1 * u), (x0 * u, y, y1 * u)]
    mesh = bpy.data.meshes.new(f"{arm_obj.name} board")
    mesh.from_pydata(corners, [], [(0, 1, 2, 3)])
    mesh.update()
    mesh.materials.append(material("ArmRL board", (0.015, 0.06, 0.035), roughness=0.95))
    mark(mesh, "board")

    old = our_children(arm_obj, "board")
    if old:
        board = old[0]
        previous = board.data
        board.data = mesh
        if previous.users == 0:
            bpy.data.meshes.remove(previous)
        for extra in old[1:]:
            remove_object(extra)
    else:
        board = bpy.data.objects.new(f"{arm_obj.name} board", mesh)
    mark(board, "board", armrl_bounds=[x0, x1, y0, y1])
    parent_local(board, arm_obj)
    link(board, scene.collection)

    for child in our_children(arm_obj, "guide"):
        remove_object(child)
    guide_material = material("ArmRL guide", (0.25, 0.4, 0.3), roughness=1.0)
    for name, vertices in guides:
        if len(vertices) < 2:
            continue
        points = to_local(vertices, u)
        points[:, 1] = (y + drawing_local_y(rig)) / 2  # between board and chalk
        curve = poly_curve(f"{arm_obj.name} guide {name}", points, 0.25 * u)
        curve.materials.append(guide_material)
        mark(curve, "guide")
        guide = bpy.data.objects.new(f"{arm_obj.name} guide {name}", curve)
        mark(guide, "guide", armrl_figure=name)
        parent_local(guide, arm_obj)
        guide.hide_select = True
        link(guide, scene.collection)
    return board

