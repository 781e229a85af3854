"""scene/sketch.py against real Blender: a Curve (Bezier and poly), a Text, a Grease Pencil object (the
API of the running version: legacy on 4.2, v3 from 4.3) and an SVG file, each made here by script,
read as world strokes; every refusal (another object type, no points, no strokes on the active frame,
an SVG that fails, one with no paths)."""

from __future__ import annotations

import importlib
import math

import bpy
import numpy as np
import pytest

HEART = [((0, 0, 25), (0, 0, 35), (0, 0, 15)), ((-30, 0, 20), (-35, 0, 0), (-25, 0, 40)),
         ((0, 0, -35), (10, 0, -15), (-10, 0, -15)), ((30, 0, 20), (25, 0, 40), (35, 0, 0))]


@pytest.fixture
def sketch(ext):
    return importlib.import_module(f"{ext.module}.scene.sketch")


def linked(name, data):
    obj = bpy.data.objects.new(name, data)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def bezier_heart(scale=0.01):
    """A heart as one closed Bezier spline in the world's XZ plane (the board's, facing the arm)."""
    curve = bpy.data.curves.new("heart", "CURVE")
    curve.dimensions = "3D"
    spline = curve.splines.new("BEZIER")
    spline.bezier_points.add(len(HEART) - 1)
    for point, (co, right, left) in zip(spline.bezier_points, HEART):
        point.co, point.handle_right, point.handle_left = (Vector3(co, scale), Vector3(right, scale),
                                                          Vector3(left, scale))
    spline.use_cyclic_u = True
    spline.resolution_u = 12
    return linked("heart", curve)


def Vector3(co, scale):
    return tuple(scale * c for c in co)


def grease_pencil(points_of_strokes, frame=1):
    """A Grease Pencil object with one layer and one frame holding these strokes (local points)."""
    if hasattr(bpy.data, "grease_pencils_v3") or bpy.app.version >= (5, 0, 0):
        data = (bpy.data.grease_pencils_v3 if hasattr(bpy.data, "grease_pencils_v3") else bpy.data.grease_pencils).new("gp")
        layer = data.layers.new("lines")
        drawing = layer.frames.new(frame).drawing
        drawing.add_strokes([len(p) for p in points_of_strokes])
        for stroke, points in zip(drawing.strokes, points_of_strokes):
            for point, co in zip(stroke.points, points):
                point.position = co
    else:
        data = bpy.data.grease_pencils.new("gp")
        layer = data.layers.new("lines")
        made = layer.frames.new(frame)
        for points in points_of_strokes:
            stroke = made.strokes.new()
            stroke.points.add(len(points))
            for point, co in zip(stroke.points, points):
                point.co = co
    data.layers.active = layer
    return linked("gp", data)


def test_a_bezier_curve_is_sampled_at_its_resolution_through_the_world_matrix(sketch):
    obj = bezier_heart()
    obj.location = (0.5, 0.0, 0.0)
    bpy.context.view_layer.update()
    (points, closed), = sketch.object_strokes(obj, bpy.context.scene)
    assert closed and len(points) == 4 * 12  # four segments, the closing one too
    np.testing.assert_allclose(points[0], (0.5, 0.0, 0.25), atol=1e-6)  # the first knot, moved
    assert np.abs(points[:, 1]).max() < 1e-9  # the XZ plane
    assert points[:, 0].min() == pytest.approx(0.5 - 0.31, abs=0.01)


def test_a_poly_curve_gives_its_points(sketch):
    curve = bpy.data.curves.new("star", "CURVE")
    spline = curve.splines.new("POLY")
    star = [(30 * math.cos(math.pi / 2 + k * 4 * math.pi / 5), 0.0, 30 * math.sin(math.pi / 2 + k * 4 * math.pi / 5))
            for k in range(6)]
    spline.points.add(len(star) - 1)
    for point, co in zip(spline.points, star):
        point.co = (*co, 1.0)
    obj = linked("star", curve)
    obj.scale = (0.01, 0.01, 0.01)
    bpy.context.view_layer.update()
    (points, closed), = sketch.object_strokes(obj, bpy.context.scene)
    assert not closed
    np.testing.assert_allclose(points, np.array(star) * 0.01, atol=1e-6)


def test_a_text_object_gives_its_glyph_outlines(sketch):
    text = bpy.data.curves.new("sign", "FONT")
    text.body = "Hi"
    obj = linked("sign", text)
    obj.rotation_euler = (math.pi / 2, 0.0, 0.0)  # stood up to face the board
    bpy.context.view_layer.update()
    strokes = sketch.object_strokes(obj, bpy.context.scene)
    assert len(strokes) == 3 and all(closed for _, closed in strokes)  # H, i's stem, i's dot
    every = np.concatenate([p for p, _ in strokes])
    assert np.abs(every[:, 1]).max() < 1e-6 and np.ptp(every[:, 2]) > 0.5  # in the XZ plane, upright


def test_grease_pencil_gives_each_stroke_of_the_active_layer_and_frame(sketch):
    spiral = [(0.02 * t * math.cos(t), 0.0, 0.02 * t * math.sin(t)) for t in np.linspace(0, 6 * math.pi, 120)]
    line = [(-0.4, 0.0, -0.4), (0.4, 0.0, -0.4)]
    obj = grease_pencil([spiral, line])
    obj.location = (0.0, -0.63, 0.0)
    bpy.context.view_layer.update()
    strokes = sketch.object_strokes(obj, bpy.context.scene)
    assert [len(p) for p, _ in strokes] == [120, 2] and not any(c for _, c in strokes)
    np.testing.assert_allclose(strokes[1][0], [(-0.4, -0.63, -0.4), (0.4, -0.63, -0.4)], atol=1e-6)


def test_grease_pencil_with_no_strokes_on_the_frame_is_refused(ext, sketch):
    obj = grease_pencil([[(0, 0, 0), (1, 0, 0)]], frame=10)
    bpy.context.scene.frame_set(1)
    with pytest.raises(ext.errors.ArmatureRLError, match="has no strokes on layer 'lines' at frame 1"):
        sketch.object_strokes(obj, bpy.context.scene)


def test_other_objects_and_empty_curves_are_refused(ext, sketch):
    mesh = linked("cube", bpy.data.meshes.new("cube"))
    with pytest.raises(ext.errors.ArmatureRLError, match="'cube' is a mesh object: draw a Curve, Text or Grease"):
        sketch.object_strokes(mesh, bpy.context.scene)
    empty = linked("nothing", bpy.data.curves.new("nothing", "CURVE"))
    with pytest.raises(ext.errors.ArmatureRLError, match="Curve object 'nothing' has no points"):
        sketch.object_strokes(empty, bpy.context.scene)


def test_world_strokes_in_the_thesis_frame(ext, sketch):
    rig = ext.engine.rig_file.load_rig("arm4")
    world = [(np.array([[rig.unit * 3, -rig.unit * 63, rig.unit * 4]]), False)]
    (points, _), = sketch.strokes_in_thesis(world, rig)
    np.testing.assert_allclose(points, [[3.0, 4.0, 63.0]], atol=1e-9)  # local = unit * (x, -z, y)
    moved = np.eye(4)
    moved[0, 3] = rig.unit * 10
    (points, _), = sketch.strokes_in_thesis(world, rig, moved)
    np.testing.assert_allclose(points, [[-7.0, 4.0, 63.0]], atol=1e-9)


SVG = """<svg xmlns="http://www.w3.org/2000/svg" width="80mm" height="40mm" viewBox="0 0 80 40">
<path d="M 10 10 C 20 0 30 20 40 10" fill="none" stroke="black"/>
<path d="M 50 10 L 70 10 L 70 30 Z" fill="none" stroke="black"/>
</svg>"""


def test_an_svg_is_read_in_its_plane_and_removed(tmp_path, sketch):
    path = tmp_path / "logo.svg"
    path.write_text(SVG)
    objects, curves = len(bpy.data.objects), len(bpy.data.curves)
    collections, materials = len(bpy.data.collections), len(bpy.data.materials)
    strokes, kept = sketch.svg_strokes(path)
    assert kept == [] and len(strokes) == 2
    assert (len(bpy.data.objects), len(bpy.data.curves), len(bpy.data.collections), len(bpy.data.materials)) == \
        (objects, curves, collections, materials)
    (curve, open_), (triangle, closed) = sorted(strokes, key=lambda s: s[0][:, 0].min())
    assert curve.shape[1] == 2 and not open_ and closed
    np.testing.assert_allclose(curve[0], (0.01, 0.03), atol=1e-4)  # the notes' measured point: y up, in metres
    assert triangle[:, 1].max() > triangle[:, 1].min() + 0.015


def test_an_svg_kept_stays_in_the_scene(tmp_path, sketch):
    path = tmp_path / "logo.svg"
    path.write_text(SVG)
    strokes, kept = sketch.svg_strokes(path, keep=True)
    assert len(kept) == 2 and all(o.name in bpy.data.objects for o in kept)


def test_bad_svgs_are_refused(tmp_path, ext, sketch):
    with pytest.raises(ext.errors.ArmatureRLError, match="no such SVG file"):
        sketch.svg_strokes(tmp_path / "missing.svg")
    blank = tmp_path / "blank.svg"
    blank.write_text('<svg xmlns="http://www.w3.org/2000/svg" width="10mm" height="10mm"></svg>')
    objects = len(bpy.data.objects)
    with pytest.raises(ext.errors.ArmatureRLError, match="no paths Blender imports as curves"):
        sketch.svg_strokes(blank)
    assert len(bpy.data.objects) == objects


def test_an_svg_of_ten_thousand_points_is_read_knot_by_knot_and_simplified(tmp_path, ext, sketch):
    count = 10_000
    ring = " ".join(f"L {30 + 25 * math.cos(2 * math.pi * k / count):.4f} {30 + 25 * math.sin(2 * math.pi * k / count):.4f}"
                    for k in range(1, count))
    path = tmp_path / "ring.svg"
    path.write_text(f'<svg xmlns="http://www.w3.org/2000/svg" width="60mm" height="60mm" viewBox="0 0 60 60">'
                    f'<path d="M 55 30 {ring} Z" fill="none" stroke="black"/></svg>')
    (points, closed), = sketch.svg_strokes(path)[0]
    assert closed and len(points) == count  # straight segments: their knots, not 12 points each
    engine = ext.engine
    layout = engine.sketch.plan_sketch(engine.rig_file.load_rig("arm4"), "ring", [(points / 0.001, closed)])
    assert len(layout.letters) == 1 and layout.closed == (True,)
    assert len(layout.letters[0].strokes_uv[0]) < 2000  # simplified, then sampled every 0.25
