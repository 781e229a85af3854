"""The panel on a user's own armature: Use Bone Chain, then Train, Bake and Preview as on our rig."""

from __future__ import annotations

import importlib
import json

import bpy
import numpy as np
from mathutils import Vector
from _helpers import op_error, props

from .test_chain import metarig, rigify  # noqa: F401 - a fixture
from .test_chain_draw import curves_of

CHAIN = ("upper_arm.L", "forearm.L", "hand.L")


def test_the_panel_learns_and_bakes_on_a_metarig_arm(rigify, ext):
    obj = metarig()
    p = props()
    assert "Choose your armature" in op_error(bpy.ops.armrl.use_chain)
    p.chain_armature = obj
    p.chain_first, p.chain_last = "upper_arm.L", "hand.L"
    assert bpy.ops.armrl.apply_preset(preset="tuned") == {'FINISHED'}
    assert bpy.ops.armrl.use_chain() == {'FINISHED'}
    assert p.armature == obj and "armrl_rig" in obj
    rig = ext.rig.rig_of_object(obj)
    assert [b.name for b in rig.chain.bones] == list(CHAIN)
    assert any(o.get("armrl_role") == "board" for o in bpy.data.objects)
    p.task, p.figure = 'FIGURE', "quartercircle"
    assert bpy.ops.armrl.train() == {'FINISHED'}
    item = p.alphabet["quartercircle"]
    record = json.loads(item.record_json)
    assert item.complete and record["rig"]["id"] == rig.id
    before = {b.name: tuple(b.rotation_quaternion) for b in obj.pose.bones if b.name not in CHAIN}
    assert bpy.ops.armrl.bake() == {'FINISHED'}
    action = obj.animation_data.action
    assert action.get("armrl_chain") is not None and list(action["armrl_chain"]) == list(CHAIN)
    keyed = {path.split('"')[1] for path, _index in curves_of(action)}
    assert keyed and keyed <= set(CHAIN)
    # Blender plays the bake (the smooth motion by default): the hand ends on the figure's last vertex,
    # on the board, not where the learned string left it (within the goal region of it).
    bpy.context.scene.frame_set(item.frame_end)
    hand = importlib.import_module(f"{ext.module}.scene.chain_posing").evaluated_end(obj, rig)
    vertex = np.asarray(record["figure"]["vertices"][-1])
    assert np.linalg.norm(hand - vertex) < 0.25 < np.linalg.norm(np.asarray(record["hand"][-1]) - vertex)
    assert abs(hand[2] - rig.board_z) < 0.05
    assert bpy.ops.armrl.preview(at='START') == {'FINISHED'}
    assert {b.name: tuple(b.rotation_quaternion) for b in obj.pose.bones if b.name not in CHAIN} == before


def test_the_panel_reaches_the_3d_cursor_with_a_metarig_arm(rigify, ext):
    """A reach on a chain is learned in its corridor from the arm's pose now; Blender's hand then ends
    on the cursor within the goal region. A cursor out of reach is refused before any work."""
    obj = metarig()
    p = props()
    p.chain_armature = obj
    p.chain_first, p.chain_last = "upper_arm.L", "hand.L"
    assert bpy.ops.armrl.use_chain() == {'FINISHED'}
    rig = ext.rig.rig_of_object(obj)
    shoulder = obj.matrix_world @ obj.pose.bones["upper_arm.L"].head
    bpy.context.scene.cursor.location = shoulder + Vector((0.05, -0.35, -0.2))
    p.task = 'CURSOR'
    assert bpy.ops.armrl.train() == {'FINISHED'}
    item = p.alphabet["reach_cursor"]
    record = json.loads(item.record_json)
    assert item.complete
    assert bpy.ops.armrl.bake() == {'FINISHED'}
    bpy.context.scene.frame_set(item.frame_end)
    chain = importlib.import_module(f"{ext.module}.scene.chain_posing")
    two_arms = importlib.import_module(f"{ext.module}.scene.two_arms")
    hand = two_arms.to_world(obj, rig, chain.evaluated_end(obj, rig))
    radius = record["segments"][0]["goal_radius"] * two_arms.metres_per_unit(obj, rig)
    assert np.linalg.norm(hand - np.array(bpy.context.scene.cursor.location)) <= radius + 1e-4
    bpy.context.scene.cursor.location = shoulder + Vector((0.0, -5.0, 0.0))
    assert "out of reach" in op_error(bpy.ops.armrl.train)
