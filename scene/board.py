"""The blackboard: a plane behind the drawing plane z = c, with faint guides of the figures."""

from __future__ import annotations

from typing import Iterable

import bpy
import numpy as np

from ..armature_rl.common.errors import ArmatureRLError
from ..armature_rl.core.rig import Rig
from .chain_posing import task_to_local
from .convention import link, mark, material, our_children, parent_local, poly_curve, remove_object, to_local

# Sizes in thesis units, chosen for arms of about the presets' size (links of 85 and 55).
BOARD_SIZE = (360.0, 300.0)
BOARD_MARGIN = 30.0
# The board's surface is this far beyond the drawing plane z = c, seen from the shoulder:
# the contact distance, so the chalk, drawn within it of the plane, lies on the
# board and the tip never goes through it.  arm2 draws in the plane of its own
# body, so its board stands behind the arm, away from a camera in front.
BOARD_GAP_BOARD = 1.0
BOARD_GAP_PLANAR = 12.0


def board_local_y(rig: Rig) -> float:
    """Armature-local y of the board's surface (local y = -unit * z)."""
    if rig.board_z is None:
        return rig.unit * BOARD_GAP_PLANAR
    return -rig.unit * (rig.board_z + BOARD_GAP_BOARD)


def drawing_local_y(rig: Rig) -> float:
    """Armature-local y of the drawing plane z = c (local y = -unit * z)."""
    board_z = rig.board_z if rig.board_z is not None else 0.0
    return -rig.unit * board_z


def build_board(scene, rig: Rig, arm_obj, guides: Iterable = ()) -> bpy.types.Object:
    """The blackboard behind the drawing plane, with faint guides of the figures.

    ``guides`` is a list of (name, points (m, 2) on the board), e.g. the ideal
    figures' outlines; the board is 360x300 thesis units centred on the
    shoulder, grown to hold the guides plus a margin.  Every earlier guide goes.
    """
    guides = [(str(n), np.atleast_2d(np.asarray(v, dtype=float))[:, :2]) for n, v in guides]
    drawn = [points for _, points in guides if len(points)]
    if drawn:  # the figures and a margin around them
        every = np.concatenate(drawn)
        (x0, y0), (x1, y1) = every.min(axis=0) - BOARD_MARGIN, every.max(axis=0) + BOARD_MARGIN
    else:
        x0, x1, y0, y1 = -BOARD_SIZE[0] / 2, BOARD_SIZE[0] / 2, -BOARD_SIZE[1] / 2, BOARD_SIZE[1] / 2
    u, y = rig.unit, board_local_y(rig)
    # The face's normal points at the arm (+y) on a board in front of it, at a camera in front (-y) for arm2.
    corners = [(x0 * u, y, y0 * u), (x1 * u, y, y0 * u), (x1 * u, y, y1 * u), (x0 * u, y, y1 * u)]
    if rig.board_z is not None:
        corners.reverse()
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
    add_guides(scene, rig, arm_obj, guides)
    return board


def add_guides(scene, rig: Rig, arm_obj, guides: Iterable) -> list:
    """A faint guide on the board for each (name, points (m, 2)); a guide of the same name is replaced,
    the others stay."""
    made = []
    guide_material = material("ArmRL guide", (0.25, 0.4, 0.3), roughness=1.0)
    u = rig.unit
    for name, points in guides:
        points = np.atleast_2d(np.asarray(points, dtype=float))[:, :2]
        if len(points) < 2:
            continue
        for old in our_children(arm_obj, "guide"):
            if old.get("armrl_figure") == name:
                remove_object(old)
        if rig.chain is not None:  # between the board and the chalk, in a user's chain's task frame
            local = task_to_local(rig, np.column_stack([points, np.full(len(points), rig.board_z + BOARD_GAP_BOARD / 2)]))
        else:
            local = to_local(np.column_stack([points, np.zeros(len(points))]), u)
            local[:, 1] = (board_local_y(rig) + drawing_local_y(rig)) / 2  # between the board and the chalk
        curve = poly_curve(f"{arm_obj.name} guide {name}", local, 0.25 * u)
        curve.materials.append(guide_material)
        mark(curve, "guide")
        guide = bpy.data.objects.new(f"{arm_obj.name} guide {name}", curve)
        mark(guide, "guide", armrl_figure=name)
        parent_local(guide, arm_obj)
        guide.hide_select = True
        link(guide, scene.collection)
        made.append(guide)
    return made


def build_chain_board(scene, rig: Rig, arm_obj, centre, guides: Iterable = ()) -> bpy.types.Object:
    """The board of a user's bone chain when the user names none: our tagged plane at z = board_z +
    the contact gap in the chain's task frame, `BOARD_SIZE` about ``centre`` grown to hold the guides
    plus a margin, its face toward the shoulder; with the figures' guides (every earlier one goes)."""
    guides = [(str(n), np.atleast_2d(np.asarray(v, dtype=float))[:, :2]) for n, v in guides]
    drawn = [points for _, points in guides if len(points)]
    half = np.array(BOARD_SIZE) / 2
    every = np.concatenate(drawn + [np.asarray(centre, dtype=float)[None] + [-half, half]])
    (x0, y0), (x1, y1) = every.min(axis=0) - BOARD_MARGIN, every.max(axis=0) + BOARD_MARGIN
    z = rig.board_z + BOARD_GAP_BOARD
    corners = task_to_local(rig, [(x0, y0, z), (x0, y1, z), (x1, y1, z), (x1, y0, z)])
    for old in our_children(arm_obj, "board") + our_children(arm_obj, "guide"):
        remove_object(old)
    mesh = bpy.data.meshes.new(f"{arm_obj.name} board")
    mesh.from_pydata([tuple(c) for c in corners], [], [(0, 1, 2, 3)])
    mesh.update()
    mesh.materials.append(material("ArmRL board", (0.015, 0.06, 0.035), roughness=0.95))
    mark(mesh, "board")
    board = bpy.data.objects.new(f"{arm_obj.name} board", mesh)
    mark(board, "board", armrl_bounds=[float(x0), float(x1), float(y0), float(y1)])
    parent_local(board, arm_obj)
    link(board, scene.collection)
    add_guides(scene, rig, arm_obj, guides)
    return board
