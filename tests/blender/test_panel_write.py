"""The panel's Write Text task: the text field, its layout settings, Write (the Train operator) and Bake."""

from __future__ import annotations

import json

import bpy
import numpy as np
from mathutils import Vector
from _helpers import create_rig, op_error, props, scene_state


def test_the_panel_writes_a_text_and_bakes_it_pen_up_between_strokes(ext):
    create_rig()
    p = props()
    p.task, p.text, p.letter_height = 'TEXT', "IT", 24.0
    assert bpy.ops.armrl.train() == {'FINISHED'}
    item = p.alphabet["IT"]
    record = json.loads(item.record_json)
    assert record["text"] == "IT" and [letter["char"] for letter in record["letters"]] == ["I", "T"]
    assert len(record["pen"]) == len(record["actions"]) + 1 and not all(record["pen"]) and any(record["pen"])
    assert record["figure"]["definition"]["options"]["letter_height"] == 24.0
    assert item.complete and 0 <= item.chalk_error <= 1.5
    assert bpy.ops.armrl.bake() == {'FINISHED'}
    strokes = [o for o in bpy.context.scene.objects if o.get("armrl_role") == "trace"]
    # I is one stroke, T two: a stroke of chalk each, none for the pen-up moves between them.
    assert len(strokes) == 3
    ideal = np.concatenate([np.asarray(s, dtype=float)[:, :2] for letter in record["letters"]
                            for s in letter["strokes"]])
    rig = ext.rig.rig_of_object(p.armature)
    for obj in strokes:
        world = [obj.matrix_world @ Vector(tuple(point.co)[:3]) for point in obj.data.splines[0].points]
        thesis = np.array([ext.rig.thesis_point(p.armature, rig, point) for point in world])
        nearest = np.min(np.linalg.norm(thesis[:, None, :2] - ideal[None], axis=2), axis=1)
        assert nearest.max() < 1.5, obj.name


def test_text_out_of_reach_is_refused_before_any_work(ext):
    create_rig()
    p = props()
    p.task, p.text, p.letter_height = 'TEXT', "HELLO", 30.0
    p.max_width = 1000.0
    p.centre_v = 200.0
    before = scene_state()
    message = op_error(bpy.ops.armrl.train)
    assert "beyond the reach" in message and "needs" in message
    assert scene_state() == before and len(p.alphabet) == 0
