"""armature_rl/motion/bezier_keys.py against Blender: the numpy evaluation of BEZIER keys is what an
F-curve plays, for the fit's aligned handles and for an animator's free ones that reach too far."""

from __future__ import annotations

import bpy
import numpy as np
import pytest
from _helpers import fcurves_of


def _played(keys, handle_type: str, at: np.ndarray) -> np.ndarray:
    """Blender's value of an F-curve holding ``keys`` (their handles set as they are) at frames ``at``."""
    obj = bpy.data.objects.new("probe", None)
    bpy.context.scene.collection.objects.link(obj)
    for frame, value in zip(keys.frames, keys.values):
        obj.location[0] = float(value)
        obj.keyframe_insert("location", index=0, frame=float(frame))
    curve = next(c for c in fcurves_of(obj.animation_data.action) if c.data_path == "location")
    for point, left, right in zip(curve.keyframe_points, keys.left, keys.right):
        point.interpolation = "BEZIER"
        point.handle_left_type = point.handle_right_type = handle_type
        point.handle_left, point.handle_right = tuple(left), tuple(right)
    return np.array([curve.evaluate(float(frame)) for frame in at])


@pytest.mark.parametrize("handle_type", ["ALIGNED", "FREE"])
def test_the_fits_keys_play_in_blender_as_in_numpy(ext, handle_type):
    bezier = ext.engine.bezier_keys
    keys = bezier.aligned_keys(np.array([1.0, 5.0, 11.0, 14.0]), np.array([0.2, 1.4, -0.6, -0.5]),
                               np.array([0.1, 0.0, -0.3, 0.05]))
    at = np.linspace(0.0, 15.0, 61)
    assert np.allclose(_played(keys, handle_type, at), bezier.evaluate(keys, at), atol=2e-5)


def test_handles_reaching_past_each_other_play_as_in_numpy(ext):
    bezier = ext.engine.bezier_keys
    keys = bezier.BezierKeys(np.array([1.0, 5.0]), np.array([0.0, 1.0]), np.array([[0.0, -0.5], [-2.0, 3.0]]),
                             np.array([[6.0, 2.0], [6.0, 1.0]]))
    at = np.linspace(1.0, 5.0, 33)
    numpy_values = bezier.evaluate(keys, at)
    assert numpy_values.max() > 1.0  # the long handles do pull the curve past its keys
    assert np.allclose(_played(keys, "FREE", at), numpy_values, atol=2e-5)
