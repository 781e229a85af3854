"""scene/board.py against real Blender: the blackboard just beyond the drawing plane and its guides."""

from __future__ import annotations

import bpy
import numpy as np
import pytest


def test_board_and_guides(ext, records):
    scene = bpy.context.scene
    rig = ext.engine.rig_file.load_rig("arm4")
    obj = ext.rig.build_rig(scene, rig)
    guides = [(r["figure"]["name"], np.array(r["figure"]["vertices"])) for r in records]
    board = ext.board.build_board(scene, rig, obj, guides)
    ext.board.build_board(scene, rig, obj, guides)  # again: replaced, not doubled
    boards = [o for o in bpy.data.objects if o.get("armrl_role") == "board"]
    guide_objs = [o for o in bpy.data.objects if o.get("armrl_role") == "guide"]
    assert boards == [board] and len(guide_objs) == 2
    assert sorted(g["armrl_figure"] for g in guide_objs) == ["quartercircle", "vline"]
    assert all(g.parent == obj for g in guide_objs + boards)
    # The surface is the contact distance beyond the drawing plane z = c, seen from the shoulder.
    ys = {round(v.co.y / rig.unit, 4) for v in board.data.vertices}
    assert ys == {-(rig.board_z + ext.board.BOARD_GAP_BOARD)}
    assert ext.board.board_local_y(rig) < ext.board.drawing_local_y(rig) == -rig.unit * rig.board_z
    assert board.data.polygons[0].normal.y > 0  # it faces the arm
    # Sized to the figures: their outlines and a margin.
    x0, x1, y0, y1 = board["armrl_bounds"]
    outlines = np.concatenate([ext.engine.timeline.figure_outline(ext.engine.records.FigureRecord(r))[1] for r in records])
    margin = ext.board.BOARD_MARGIN
    assert (x0, y0) == pytest.approx(tuple(outlines.min(axis=0) - margin))
    assert (x1, y1) == pytest.approx(tuple(outlines.max(axis=0) + margin))
    # Guides lie between the board and the drawing plane, so the chalk covers them.
    for guide in guide_objs:
        y = {round(p.co[1], 6) for p in guide.data.splines[0].points}
        assert len(y) == 1 and ext.board.board_local_y(rig) < y.pop() < ext.board.drawing_local_y(rig)
    # arm2 draws in its own plane (no board_z): its board goes behind the body, the default size.
    arm2 = ext.engine.rig_file.load_rig("arm2")
    flat = ext.board.build_board(scene, arm2, ext.rig.build_rig(scene, arm2, name="Arm2"))
    assert all(v.co.y > 0 for v in flat.data.vertices) and flat != board
    assert list(flat["armrl_bounds"]) == [-180.0, 180.0, -150.0, 150.0]


def test_the_board_is_sized_to_the_guides(ext):
    scene = bpy.context.scene
    rig = ext.engine.rig_file.load_rig("arm4")
    obj = ext.rig.build_rig(scene, rig)
    wide = np.array([[-300.0, 0.0, rig.board_z], [300.0, 200.0, rig.board_z]])
    board = ext.board.build_board(scene, rig, obj, [("wide", wide)])
    margin = ext.board.BOARD_MARGIN
    assert list(board["armrl_bounds"]) == [-300 - margin, 300 + margin, -margin, 200 + margin]
    # Rebuilt without guides: the old guide goes, the board takes its default size.
    board = ext.board.build_board(scene, rig, obj)
    assert not [o for o in bpy.data.objects if o.get("armrl_role") == "guide"]
    assert list(board["armrl_bounds"]) == [-180.0, 180.0, -150.0, 150.0]
