"""A chain whose armature object is scaled 0.01 (FBX and Mixamo imports: bones in centimetres): what is
placed or written in metres goes through the armature's world matrix (issue 36: our camera stood about
450 m away, a BVH came back 100 times too big)."""

from __future__ import annotations

import json

import bpy
import numpy as np
from mathutils import Vector

from .test_chain import chain_module, hand_built

CHAIN = "mixamorig:LeftArm:mixamorig:LeftHand"
BONES = ("mixamorig:LeftArm", "mixamorig:LeftForeArm", "mixamorig:LeftHand")


def drawn(ext, tmp_path, *extra) -> tuple:
    """A quarter circle drawn on the scaled hand-built chain, on a board of ours (the planner: quick)."""
    obj, _chalk = hand_built(bpy.context.scene)
    scene_path, out = tmp_path / "scaled.blend", tmp_path / "out.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(scene_path))
    status = ext.batch.main(["draw", "--open", str(scene_path), "--armature", "Character", "--chain", CHAIN,
                             "--figures", "quartercircle", "--preset", "tuned", "--solver", "planner",
                             "--blend", str(out), *map(str, extra)])
    return status, out


def test_our_camera_frames_a_scaled_chain_from_metres_away_not_hundreds(ext, tmp_path, capsys):
    png = tmp_path / "scaled.png"
    status, out = drawn(ext, tmp_path, "--render", png, "--engine", "WORKBENCH", "--width", 160, "--height", 120)
    assert status == 0, capsys.readouterr()
    bpy.ops.wm.open_mainfile(filepath=str(out))
    scene, obj = bpy.context.scene, bpy.data.objects["Character"]
    camera = scene.camera
    assert camera is not None and camera.get("armrl_role") == "camera"
    shoulder = obj.matrix_world @ obj.pose.bones[BONES[0]].head
    metres = sum(obj.data.bones[b].length for b in BONES) * obj.matrix_world.to_scale()[0]  # the arm, in metres
    assert (camera.location - shoulder).length < 10 * metres, ((camera.location - shoulder).length, metres)
    image = bpy.data.images.load(str(png))
    pixels = np.array(image.pixels[:]).reshape(-1, 4)[:, :3]
    assert pixels.std(axis=0).max() > 0.02  # not one flat grey


def local_hand_path(obj, frames) -> np.ndarray:
    """The hand's tail in the armature's own space at each frame, as Blender evaluates it."""
    scene, points = bpy.context.scene, []
    for frame in frames:
        scene.frame_set(frame)
        bpy.context.view_layer.update()
        points.append(tuple(obj.pose.bones[BONES[-1]].tail))
    return np.array(points)


def test_bvh_of_a_scaled_armature_is_in_metres(ext, tmp_path, capsys):
    bvh = tmp_path / "scaled.bvh"
    status, out = drawn(ext, tmp_path, "--bvh", bvh)
    assert status == 0, capsys.readouterr()
    bpy.ops.wm.open_mainfile(filepath=str(out))
    scene, obj = bpy.context.scene, bpy.data.objects["Character"]
    frames = range(scene.frame_start, scene.frame_end + 1)
    scale = obj.matrix_world.to_scale()[0]
    metres = local_hand_path(obj, frames) * scale  # the armature's centimetres as metres
    assert np.ptp(metres, axis=0).max() > 0.05  # the hand moves
    start = scene.frame_start
    bpy.ops.wm.read_homefile(use_empty=True)
    assert bpy.ops.import_anim.bvh(filepath=str(bvh), axis_forward='Y', axis_up='Z', global_scale=1.0,
                                   frame_start=start, use_fps_scale=False, rotate_mode='NATIVE') == {'FINISHED'}
    (imported,) = [o for o in bpy.data.objects if o.type == 'ARMATURE']
    assert tuple(imported.scale) == (1.0, 1.0, 1.0)
    again = local_hand_path(imported, frames)
    # As test_export's round trip: BVH's 6 decimals and float32 bones are good to about 1e-7 m.
    assert np.abs(again - metres).max() < 1e-5, np.abs(again - metres).max()
