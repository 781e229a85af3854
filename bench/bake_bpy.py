"""Bulk keyframe baking in the bpy module, standalone (not the extension).

Run by bench/run.py in its own process with BLENDER_USER_RESOURCES set to a
temporary folder.  Usage: python bench/bake_bpy.py KEYS REPEATS; prints one
JSON object on its last line of stdout.

Per repeat, timed: a new action, its channels (layered Action API on
Blender >= 4.4: slot, layer, keyframe strip, channelbag; legacy
``action.fcurves`` before), 3 F-curves (the bone's rotation_euler X, Y, Z)
of KEYS keys each written with ``keyframe_points.add`` + ``foreach_set('co')``
+ ``foreach_set('interpolation')`` + ``update()``, and the assignment to the
armature object.  Then, untimed, the keys are checked by evaluating the
curves and the posed bone at a few frames.
"""

from __future__ import annotations

import json
import math
import statistics
import sys
import time


DATA_PATH = 'pose.bones["bone"].rotation_euler'


def armature_object():
    """A fresh file's one-bone armature object, its bone's rotation in XYZ Euler angles."""
    import bpy

    bpy.ops.wm.read_homefile(use_empty=True)
    data = bpy.data.armatures.new("BenchArmature")
    obj = bpy.data.objects.new("BenchArmature", data)
    bpy.context.scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode='EDIT')
    bone = data.edit_bones.new("bone")
    bone.head = (0.0, 0.0, 0.0)
    bone.tail = (0.0, 1.0, 0.0)
    bpy.ops.object.mode_set(mode='OBJECT')
    obj.pose.bones["bone"].rotation_mode = 'XYZ'
    return obj


def bake(obj, name: str, co: list, interpolation, layered: bool):
    """A new action of 3 F-curves, ``co``'s keys each, assigned to ``obj`` (the part that is timed)."""
    import bpy

    action = bpy.data.actions.new(name)
    if layered:
        slot = action.slots.new(id_type='OBJECT', name=obj.name)
        strip = action.layers.new("Layer").strips.new(type='KEYFRAME')
        bag = strip.channelbag(slot, ensure=True)
        curves = [bag.fcurves.new(DATA_PATH, index=i) for i in range(3)]
    else:
        slot = None
        curves = [action.fcurves.new(DATA_PATH, index=i) for i in range(3)]
    for curve, points in zip(curves, co):
        curve.keyframe_points.add(len(interpolation))
        curve.keyframe_points.foreach_set("co", points)
        curve.keyframe_points.foreach_set("interpolation", interpolation)
        curve.update()
    animation = obj.animation_data or obj.animation_data_create()
    animation.action = action
    if slot is not None:
        animation.action_slot = slot
    return action, curves


def playback_error(obj, curves: list, keys: int) -> float:
    """The last bake checked: its key counts, and the largest difference of the curves' values and of
    the evaluated pose from the sines the keys were made of."""
    import bpy

    worst = 0.0
    probe = sorted({1, keys // 3 + 1, keys // 2 + 1, keys})
    for i, curve in enumerate(curves):
        if len(curve.keyframe_points) != keys:
            raise SystemExit(f"curve {i} has {len(curve.keyframe_points)} keys, expected {keys}")
        for frame in probe:
            expected = math.sin(frame * 0.01 * (i + 1))
            worst = max(worst, abs(curve.evaluate(frame) - expected))
    for frame in probe:
        bpy.context.scene.frame_set(frame)
        angles = obj.pose.bones["bone"].rotation_euler
        for i in range(3):
            worst = max(worst, abs(angles[i] - math.sin(frame * 0.01 * (i + 1))))
    if worst > 1e-5:
        raise SystemExit(f"baked keys do not play back: worst difference {worst}")
    return worst


def main(argv) -> int:
    keys = int(argv[1]) if len(argv) > 1 else 10_000
    repeats = int(argv[2]) if len(argv) > 2 else 5
    began = time.perf_counter()
    try:
        import bpy
    except Exception as error:  # no module, or a missing system library (X11, GL)
        print(json.dumps({"skipped": f"bpy does not import: {type(error).__name__}: {error}"}))
        return 0
    import numpy as np
    import_seconds = time.perf_counter() - began

    version = tuple(bpy.app.version)
    layered = version >= (4, 4)
    obj = armature_object()
    linear = bpy.types.Keyframe.bl_rna.properties["interpolation"].enum_items["LINEAR"].value
    frames = np.arange(1, keys + 1, dtype=np.float64)
    values = [np.sin(frames * 0.01 * (i + 1)) for i in range(3)]
    co = [np.column_stack([frames, v]).astype(np.float32).ravel() for v in values]
    interpolation = np.full(keys, linear, dtype=np.int32)

    seconds = []
    for k in range(repeats):
        previous = obj.animation_data.action if obj.animation_data else None
        began = time.perf_counter()
        action, curves = bake(obj, f"bench_{k}", co, interpolation, layered)
        seconds.append(time.perf_counter() - began)
        if previous is not None:
            bpy.data.actions.remove(previous)
    worst = playback_error(obj, curves, keys)

    print(json.dumps({
        "bpy_version": ".".join(map(str, version)),
        "api": "layered (slot/layer/strip/channelbag)" if layered else "legacy (action.fcurves)",
        "curves": 3,
        "keys_per_curve": keys,
        "repeats": repeats,
        "seconds_runs": seconds,
        "seconds_median": statistics.median(seconds),
        "import_seconds": import_seconds,
        "playback_max_error": worst,
    }))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
