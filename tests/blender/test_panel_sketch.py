"""The panel's Draw Object task: the object picker (curves, texts, Grease Pencil only), the fit settings,
Train and Bake: the object's strokes drawn with the pen up between them; bad choices refused, nothing
changed."""

from __future__ import annotations

import json

import bpy
import numpy as np
import pytest
from mathutils import Vector
from _helpers import create_rig, op_error, props, scene_state

from .test_sketch import grease_pencil, linked


def house_curve(rig, obj):
    """A square and a roof as two poly splines on the rig's board, 30 units below its shoulder."""
    curve = bpy.data.curves.new("House", "CURVE")
    for points, cyclic in (([(-10, -40), (10, -40), (10, -25), (-10, -25)], True), ([(-12, -27), (0, -17), (12, -27)],
                                                                                   False)):
        spline = curve.splines.new("POLY")
        spline.points.add(len(points) - 1)
        for point, (u, v) in zip(spline.points, points):
            point.co = (*(obj.matrix_world @ Vector((-u * rig.unit, -rig.board_z * rig.unit, v * rig.unit))), 1.0)
        spline.use_cyclic_u = cyclic
    return linked("House", curve)


def test_the_panel_draws_a_curve_object_pen_up_between_its_strokes(ext):
    obj = create_rig()
    rig = ext.rig.rig_of_object(obj)
    p = props()
    p.task, p.sketch_object = 'SKETCH', house_curve(rig, obj)
    assert bpy.ops.armrl.train() == {'FINISHED'}
    item = p.alphabet["House"]
    record = json.loads(item.record_json)
    assert record["figure"]["definition"]["kind"] == "sketch" and record["figure"]["definition"]["fitted"] is False
    assert len(record["letters"]) == 2 and any(record["pen"]) and not all(record["pen"])
    assert item.complete and 0 <= item.chalk_error <= 1.5
    assert bpy.ops.armrl.bake() == {'FINISHED'}
    traces = [o for o in bpy.context.scene.objects if o.get("armrl_role") == "trace"]
    assert len(traces) == 2  # a chalk stroke per stroke, none for the pen-up move
    ideal = np.concatenate([np.asarray(s, dtype=float)[:, :2] for letter in record["letters"] for s in letter["strokes"]])
    for trace in traces:
        world = [trace.matrix_world @ Vector(tuple(point.co)[:3]) for point in trace.data.splines[0].points]
        thesis = np.array([ext.rig.thesis_point(obj, rig, point) for point in world])
        assert np.min(np.linalg.norm(thesis[:, None, :2] - ideal[None], axis=2), axis=1).max() < 1.5


def test_the_picker_takes_curves_texts_and_grease_pencil_only(ext):
    poll = ext.properties._poll_sketch
    assert poll(None, linked("Sign", bpy.data.curves.new("Sign", "FONT")))
    assert poll(None, linked("Path", bpy.data.curves.new("Path", "CURVE")))
    assert not poll(None, linked("Cube", bpy.data.meshes.new("Cube")))
    assert not poll(None, linked("Point", None))


def test_no_object_or_one_edge_on_is_refused_before_any_work(ext):
    create_rig()
    p = props()
    p.task = 'SKETCH'
    assert "choose the Curve, Text or Grease Pencil object" in op_error(bpy.ops.armrl.train)
    text = bpy.data.curves.new("Sign", "FONT")
    text.body = "Hi"
    p.sketch_object = linked("Sign", text)  # lying in the XY plane: edge-on to the board (the XZ plane)
    before = scene_state()
    assert "edge-on to the board" in op_error(bpy.ops.armrl.train)
    assert scene_state() == before and len(p.alphabet) == 0


def empty_grease_pencil():
    """A Grease Pencil object with a layer and a frame but no strokes on it."""
    obj = grease_pencil([[(0.0, -0.63, -0.3), (0.1, -0.63, -0.3)]])
    if obj.type == 'GPENCIL':  # legacy (4.2)
        for stroke in list(obj.data.layers[0].frames[0].strokes):
            obj.data.layers[0].frames[0].strokes.remove(stroke)
    else:
        obj.data.layers[0].frames[0].drawing.remove_strokes()
    return obj


def bare_grease_pencil():
    """A Grease Pencil object with no layer at all."""
    obj = grease_pencil([[(0.0, -0.63, -0.3), (0.1, -0.63, -0.3)]])
    obj.data.layers.remove(obj.data.layers[0])
    return obj


SOURCES = {  # what is picked, and what the one line says
    "an empty curve": (lambda: linked("Empty", bpy.data.curves.new("Empty", "CURVE")), "'Empty' has no points"),
    "a curve with an empty spline": (lambda: _empty_spline(), "the drawing is empty"),
    "an empty text": (lambda: linked("Blank", _blank_text()), "'Blank' has no points"),
    "a mesh": (lambda: linked("Cube", bpy.data.meshes.new("Cube")), "'Cube' is a mesh object: draw a Curve"),
    "an empty": (lambda: linked("Point", None), "'Point' is an empty object: draw a Curve"),
    "Grease Pencil with no strokes": (empty_grease_pencil, "has no strokes on layer 'lines' at frame 1"),
    "Grease Pencil with no layer": (bare_grease_pencil, "has no active layer: make a layer active"),
}


def _empty_spline():
    curve = bpy.data.curves.new("Bare", "CURVE")
    curve.splines.new("POLY")
    return linked("Bare", curve)


def _blank_text():
    text = bpy.data.curves.new("Blank", "FONT")
    text.body = ""
    return text


@pytest.mark.parametrize("source", SOURCES, ids=list(SOURCES))
def test_a_sketch_with_nothing_to_draw_is_refused_on_the_panel_in_one_line(ext, source):
    """Issue 36's "no traceback on any path": each source the batch command refuses, picked on the
    panel (a script can set the picker past its filter), is refused by Train in one line, with the
    scene unchanged."""
    create_rig()
    p = props()
    p.task = 'SKETCH'
    make, expected = SOURCES[source]
    p.sketch_object = make()
    before = scene_state()
    message = op_error(bpy.ops.armrl.train)
    assert "Traceback" not in message and len(message.strip().splitlines()) == 1, message
    assert expected in message, message
    assert scene_state() == before and len(p.alphabet) == 0
