"""scene/chain_view.py: our camera on a user's scene sees the drawing, not the back of the
character's head.  The demo's character (tools/character.py) writes with its right arm; a drawing
placed on the board right behind its head as seen from the first camera place must make the camera
move further past the shoulder, still framing the board's corners and the chain."""

from __future__ import annotations

import importlib

import bpy
import pytest
from mathutils import Vector
from mathutils.geometry import intersect_line_plane

from .test_character_tool import load_tool
from .test_chain import rigify  # noqa: F401 - a fixture


def test_our_camera_moves_past_the_shoulder_until_the_head_does_not_hide_the_drawing(rigify, ext, tmp_path):  # noqa: F811
    from _helpers import props

    view = importlib.import_module(f"{ext.module}.scene.chain_view")
    path = tmp_path / "character.blend"
    load_tool().main(str(path))
    bpy.ops.wm.open_mainfile(filepath=str(path))
    scene = bpy.context.scene
    obj, board = bpy.data.objects["metarig"], bpy.data.objects["Board"]
    p = props()
    p.chain_armature, p.chain_first, p.chain_last, p.chain_board = obj, "upper_arm.R", "hand.R", board
    assert bpy.ops.armrl.use_chain() == {'FINISHED'}
    rig = ext.rig.rig_of_object(obj)
    framed = view.board_corners(board) + view.chain_points(obj, rig)
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(camera)

    # Where the first place's line of sight through the middle of the head meets the board.
    view.place_camera(scene, obj, rig, camera, framed)  # no drawing to keep in sight: the first place
    first = camera.location.copy()
    head = obj.pose.bones["spine.006"]
    middle = obj.matrix_world @ ((head.head + head.tail) / 2)
    normal = board.matrix_world.to_3x3() @ Vector((0, 0, 1))
    behind = intersect_line_plane(first, middle, board.matrix_world.translation, normal)
    across = board.matrix_world.to_3x3() @ Vector((1, 0, 0))
    up = board.matrix_world.to_3x3() @ Vector((0, 1, 0))
    drawing = [behind + 0.5 * normal.normalized() * 0.01 + a * 0.02 * across + b * 0.02 * up
               for a in (-1, 0, 1) for b in (-1, 0, 1)]
    assert view.hidden_share(scene, camera, drawing) > 0.5  # the head hides it from there

    view.place_camera(scene, obj, rig, camera, framed, drawing)
    assert (camera.location - first).length > 0.05
    assert view.hidden_share(scene, camera, drawing) <= view.HIDDEN_AT_MOST
    assert view.framed(scene, camera, framed + drawing)
