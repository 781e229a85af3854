"""Strokes from the scene for `armature_rl.writing.sketch`: a Curve, a Text or a Grease Pencil object's
strokes in world space, and an SVG file's paths in its own plane.

Each reader gives ``[(points (m, 3), closed), ...]``; `strokes_in_thesis` puts world points in a rig's
thesis frame.  Grease Pencil has three APIs: legacy on 4.2 (object type GPENCIL, ``stroke.points[i].co``),
v3 from 4.3 (type GREASEPENCIL, ``frame.drawing.strokes[i].points[j].position``), whose data is under
``bpy.data.grease_pencils_v3`` on 4.3 to 4.5 and ``bpy.data.grease_pencils`` from 5.0: the object's type
says which, not the version.
"""

from __future__ import annotations

from pathlib import Path

import bpy
import numpy as np
from mathutils.geometry import interpolate_bezier

from ..armature_rl.common.errors import ArmatureRLError
from ..armature_rl.core.rig import Rig
from .convention import remove_object, to_thesis

SKETCH_TYPES = ("CURVE", "FONT", "GPENCIL", "GREASEPENCIL")
SVG_ADDON = "io_curve_svg"
Strokes = list  # [(points (m, 3), closed), ...]


def _world(obj, points) -> np.ndarray:
    """Object-local points (m, 3) through the object's world matrix."""
    matrix = np.array(obj.matrix_world, dtype=float)
    local = np.asarray(points, dtype=float).reshape(-1, 3)
    return local @ matrix[:3, :3].T + matrix[:3, 3]


def _bezier_points(spline) -> np.ndarray:
    """A Bezier spline sampled at its resolution: ``resolution_u`` points per segment (the closing one too)."""
    knots = list(spline.bezier_points)
    pairs = list(zip(knots[:-1], knots[1:])) + ([(knots[-1], knots[0])] if spline.use_cyclic_u else [])
    steps = max(int(spline.resolution_u), 1)
    if not pairs:
        return np.array([tuple(k.co) for k in knots], dtype=float)
    points = []
    for a, b in pairs:
        if _straight(a.co, a.handle_right, b.handle_left, b.co):  # an SVG's L: its knots only, not 12 points
            points.append(tuple(a.co))
            continue
        segment = interpolate_bezier(a.co, a.handle_right, b.handle_left, b.co, steps + 1)
        points.extend(tuple(p) for p in segment[:-1])
    if not spline.use_cyclic_u:
        points.append(tuple(knots[-1].co))
    return np.array(points, dtype=float)


def _straight(start, right, left, end) -> bool:
    """Whether a Bezier segment is a straight line: both handles on the chord's line (within a
    thousandth of the chord, and Blender's float precision)."""
    chord = end - start
    length = chord.length
    if length == 0.0:
        return (right - start).length <= 1e-7 and (left - end).length <= 1e-7
    off = max(chord.cross(right - start).length, chord.cross(left - start).length) / length
    return off <= 1e-3 * length + 1e-7


def spline_strokes(obj, curve) -> Strokes:
    """The strokes of ``curve``'s splines (Bezier at their resolution; poly and NURBS through their
    points), through ``obj``'s world matrix."""
    strokes = []
    for spline in curve.splines:
        if spline.type == "BEZIER":
            local = _bezier_points(spline)
        else:
            local = np.array([tuple(p.co)[:3] for p in spline.points], dtype=float)
        if len(local):
            strokes.append((_world(obj, local), bool(spline.use_cyclic_u)))
    return strokes


def text_strokes(obj) -> Strokes:
    """A Text object's glyph outlines, as Blender evaluates it to curves."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    evaluated = obj.evaluated_get(depsgraph)
    try:
        return spline_strokes(obj, evaluated.to_curve(depsgraph))
    finally:
        evaluated.to_curve_clear()


def _frame_at(frames, current: int):
    """The frame shown at scene frame ``current``: the last one starting at or before it."""
    shown = [f for f in frames if f.frame_number <= current]
    return max(shown, key=lambda f: f.frame_number) if shown else None


def grease_pencil_strokes(obj, scene) -> Strokes:
    """Each stroke of a Grease Pencil object's active layer at the scene's frame."""
    data = obj.data
    layer = data.layers.active
    if layer is None:
        raise ArmatureRLError(f"Grease Pencil object {obj.name!r} has no active layer: make a layer active")
    frame = _frame_at(layer.frames, scene.frame_current)
    if obj.type == "GPENCIL":  # legacy (4.2)
        strokes = [] if frame is None else [([tuple(p.co) for p in s.points], bool(s.use_cyclic))
                                            for s in frame.strokes]
    else:  # v3 (4.3 on)
        strokes = [] if frame is None or frame.drawing is None else [
            ([tuple(p.position) for p in s.points], bool(s.cyclic)) for s in frame.drawing.strokes]
    strokes = [(_world(obj, points), closed) for points, closed in strokes if points]
    if not strokes:
        raise ArmatureRLError(f"Grease Pencil object {obj.name!r} has no strokes on layer {_layer_name(layer)!r} at frame "
                              f"{scene.frame_current}: draw on that layer's frame, or go to a frame with strokes")
    return strokes


def _layer_name(layer) -> str:
    """A Grease Pencil layer's name: ``info`` on the legacy API, ``name`` on v3."""
    return layer.name if hasattr(layer, "name") else layer.info


def object_strokes(obj, scene) -> Strokes:
    """The strokes of a Curve, Text or Grease Pencil object in world space (refused: other objects,
    and one with nothing to draw)."""
    if obj is None or obj.type not in SKETCH_TYPES:
        kind = obj.type.lower().replace("_", " ") if obj is not None else ""
        kind = "nothing" if obj is None else f"{'an' if kind[:1] in 'aeiou' else 'a'} {kind} object"
        raise ArmatureRLError(f"{'the object' if obj is None else repr(obj.name)} is {kind}: draw a Curve, Text or "
                              f"Grease Pencil object")
    if obj.type == "CURVE":
        strokes = spline_strokes(obj, obj.data)
    elif obj.type == "FONT":
        strokes = text_strokes(obj)
    else:
        return grease_pencil_strokes(obj, scene)
    if not strokes:
        raise ArmatureRLError(f"{obj.type.title()} object {obj.name!r} has no points: nothing to draw")
    return strokes


def strokes_in_frame(strokes: Strokes, matrix) -> Strokes:
    """World points through a 4x4 ``matrix`` (world to a rig's frame)."""
    matrix = np.asarray(matrix, dtype=float)
    return [(points @ matrix[:3, :3].T + matrix[:3, 3], closed) for points, closed in strokes]


def strokes_in_thesis(strokes: Strokes, rig: Rig, arm_matrix=None) -> Strokes:
    """World points as ``rig``'s thesis points, the rig's object at ``arm_matrix`` (the identity: where
    `rig.build_rig` puts a new one)."""
    inverse = np.linalg.inv(np.eye(4) if arm_matrix is None else np.array(arm_matrix, dtype=float))
    return [(to_thesis(points, rig.unit), closed) for points, closed in strokes_in_frame(strokes, inverse)]


def svg_strokes(path: str | Path, keep: bool = False) -> tuple[Strokes, list]:
    """An SVG file's paths, imported by Blender's own importer (io_curve_svg), as strokes in the SVG's
    plane: ``(u, v)`` points (m, 2) in metres, u to the right and v up as the SVG reads.  The imported
    objects are removed after reading unless ``keep``; returned are the strokes and the objects kept."""
    import addon_utils

    path = Path(path)
    if not path.is_file():
        raise ArmatureRLError(f"{path}: no such SVG file")
    _check_xml(path)
    if addon_utils.enable(SVG_ADDON, default_set=True) is None:
        raise ArmatureRLError(f"Blender's SVG importer ({SVG_ADDON}) could not be enabled: enable it in the "
                              f"preferences' add-ons")
    before, collections, materials = set(bpy.data.objects), set(bpy.data.collections), set(bpy.data.materials)

    def made_blocks():
        return (set(bpy.data.objects) - before, set(bpy.data.collections) - collections,
                set(bpy.data.materials) - materials)

    try:
        result = bpy.ops.import_curve.svg(filepath=str(path))
    except RuntimeError as error:
        _remove(*made_blocks())
        raise ArmatureRLError(f"{path}: Blender's SVG importer failed: {str(error).strip().splitlines()[-1]}") from None
    made = [o for o in bpy.data.objects if o not in before]
    strokes = [(points[:, :2], closed) for o in made if o.type == "CURVE" for points, closed in spline_strokes(o, o.data)]
    if not keep:
        _remove(*made_blocks())
        made = []
    if "FINISHED" not in result:
        raise ArmatureRLError(f"{path}: Blender's SVG importer could not read it (see the lines above)")
    if not strokes:
        raise ArmatureRLError(f"{path}: the SVG has no paths Blender imports as curves: nothing to draw")
    return strokes, made


def _check_xml(path: Path) -> None:
    """Refuse a file that is not XML before the importer sees it (it prints a traceback and cancels)."""
    from xml.parsers.expat import ExpatError, ParserCreate

    try:
        with open(path, "rb") as stream:
            ParserCreate().ParseFile(stream)
    except ExpatError as error:
        raise ArmatureRLError(f"{path}: not an SVG file ({error}): save it again as SVG") from None


def _remove(objects, collections, materials) -> None:
    """The importer's objects, their curves, the collection and the materials it made for them, gone."""
    for obj in list(objects):
        remove_object(obj)  # its curve too, used by nothing else
    for collection in collections:
        if not collection.objects:
            bpy.data.collections.remove(collection)
    for block in materials:
        if block.users == 0:
            bpy.data.materials.remove(block)
