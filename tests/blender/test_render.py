"""scene/render.py against real Blender: our camera frames the arm and its board, the still reads
as the character sees the board."""

from __future__ import annotations

import math

import bpy
import numpy as np
import pytest
from mathutils import Vector


def test_render_still_reads_unmirrored(ext, records, tmp_path):
    scene = bpy.context.scene
    rig = ext.engine.rig_file.load_rig("arm4")
    obj = ext.rig.build_rig(scene, rig)
    vline = records[1]  # its tip touches the board: there is chalk to see
    ext.board.build_board(scene, rig, obj, [(vline["figure"]["name"], vline["figure"]["vertices"])])
    assert ext.bake_records(scene, obj, rig, [vline]).traces
    engine, size = scene.render.engine, (scene.render.resolution_x, scene.render.resolution_y)
    path = ext.render.render_still(scene, tmp_path / "still.png", width=160, height=120, samples=4)
    assert (scene.render.engine, (scene.render.resolution_x, scene.render.resolution_y)) == (engine, size)
    image = bpy.data.images.load(str(path))
    try:
        assert tuple(image.size) == (160, 120)
        pixels = np.empty(160 * 120 * 4, dtype=np.float32)
        image.pixels.foreach_get(pixels)
    finally:
        bpy.data.images.remove(image)
    rgb = pixels.reshape(120, 160, 4)[..., :3]  # rows bottom to top
    assert rgb.std() > 0.02
    # Seen from behind the character, thesis x points to the viewer's left: the vertical
    # line at x = 55 is in the left half.
    bright = rgb.mean(axis=2) > 0.6
    assert bright.sum() > 5
    _rows, cols = np.nonzero(bright)
    assert cols.mean() < 80
    assert scene.camera is not None and scene.camera.get("armrl_made")
    with pytest.raises(ext.errors.ArmatureRLError, match="exists"):
        ext.render.render_still(scene, path, width=160, height=120)
    with pytest.raises(ext.errors.ArmatureRLError, match="too small"):
        ext.render.render_still(scene, tmp_path / "tiny.png", width=2, height=2)


def test_frame_camera_is_one_camera_looking_at_the_board(ext):
    scene = bpy.context.scene
    rig = ext.engine.rig_file.load_rig("arm4")
    obj = ext.rig.build_rig(scene, rig)
    board = ext.board.build_board(scene, rig, obj)
    camera = ext.render.frame_camera(scene, obj)
    assert ext.render.frame_camera(scene, obj, rig) == camera == scene.camera
    assert len([o for o in scene.objects if o.get("armrl_role") == "camera"]) == 1
    assert camera.parent == obj and camera.data.type == 'PERSP'
    # From behind the shoulder (the board is at -y), looking at the board's centre.
    assert camera.location.y > 0 > ext.board.drawing_local_y(rig)
    x0, x1, y0, y1 = board["armrl_bounds"]
    centre = Vector(((x0 + x1) / 2 * rig.unit, ext.board.drawing_local_y(rig), (y0 + y1) / 2 * rig.unit))
    looks = camera.rotation_quaternion @ Vector((0.0, 0.0, -1.0))
    assert looks.angle(centre - camera.location) < 1e-4
    # arm2 draws in its own plane: seen from the front, orthographic, looking along +Y.
    arm2 = ext.engine.rig_file.load_rig("arm2")
    flat = ext.rig.build_rig(scene, arm2, name="Arm2")
    ext.board.build_board(scene, arm2, flat)
    front = ext.render.frame_camera(scene, flat, arm2)
    assert front != camera and front.data.type == 'ORTHO'
    assert tuple(front.rotation_euler) == pytest.approx((math.pi / 2, 0, 0))


def test_the_camera_sees_the_arm_and_the_board(ext):
    """Over the shoulder, the arm drawing: every bone's head and tail, the head and the board's
    corners inside the picture and in front of the camera."""
    scene = bpy.context.scene
    rig = ext.engine.rig_file.load_rig("arm4")
    obj = ext.rig.build_rig(scene, rig)
    ext.board.build_board(scene, rig, obj, guides=[("circle", ext.engine.figures.load_figure("circle").outline())])
    scene.render.resolution_x, scene.render.resolution_y = 640, 480
    camera = ext.render.frame_camera(scene, obj, rig)
    world = ext.engine.world.GridWorld(rig)
    for point in ((0.0, -30.0, rig.board_z), (-60.0, 40.0, rig.board_z), (60.0, -90.0, rig.board_z)):
        ext.rig.set_pose(obj, rig, world.pose(world.nearest_state(point)[0]))
        check_in_view(scene, camera, obj)


def check_in_view(scene, camera, obj):
    from bpy_extras.object_utils import world_to_camera_view

    bpy.context.view_layer.update()
    points = [obj.matrix_world @ b.head for b in obj.pose.bones] + [obj.matrix_world @ b.tail for b in obj.pose.bones]
    board = next(o for o in bpy.data.objects if o.get("armrl_role") == "board")
    points += [board.matrix_world @ v.co for v in board.data.vertices]
    points += [o.matrix_world.translation for o in bpy.data.objects if o.name.endswith(" head")]
    for point in points:
        x, y, depth = world_to_camera_view(scene, camera, point)
        assert 0.0 <= x <= 1.0 and 0.0 <= y <= 1.0 and depth > 0, (tuple(point), (x, y, depth))


def test_a_denoised_still_and_the_workbench_aa_put_back(ext, records, tmp_path):
    """A few Cycles samples denoised by OpenImageDenoise (it ships in the bpy wheels) still show
    the chalk; Workbench's anti-aliasing, set for a render, is the scene's own again after."""
    scene = bpy.context.scene
    rig = ext.engine.rig_file.load_rig("arm4")
    obj = ext.rig.build_rig(scene, rig)
    vline = records[1]
    ext.board.build_board(scene, rig, obj, [(vline["figure"]["name"], vline["figure"]["vertices"])])
    ext.bake_records(scene, obj, rig, [vline])
    assert ext.render.can_denoise()
    path = ext.render.render_still(scene, tmp_path / "denoised.png", width=160, height=120, samples=2, denoise=True)
    assert scene.cycles.use_denoising and scene.cycles.denoiser == 'OPENIMAGEDENOISE'
    image = bpy.data.images.load(str(path))
    try:
        pixels = np.empty(160 * 120 * 4, dtype=np.float32)
        image.pixels.foreach_get(pixels)
    finally:
        bpy.data.images.remove(image)
    bright = pixels.reshape(120, 160, 4)[..., :3].mean(axis=2) > 0.6
    assert bright.sum() > 5 and np.nonzero(bright)[1].mean() < 80
    scene.display.render_aa = '8'
    with ext.render.RenderSettings(scene, obj, 40, 30, engine="WORKBENCH", workbench_aa='FXAA'):
        assert scene.display.render_aa == 'FXAA'
    assert scene.display.render_aa == '8'
    with pytest.raises(ext.errors.ArmatureRLError, match="anti-aliasing"):
        ext.render.RenderSettings(scene, obj, 40, 30, workbench_aa='4')


def test_the_launcher_keeps_what_a_user_reads():
    """tools/launcher.py passes a run's log on without the bpy module's EGL noise and Blender's
    chatter about files the command tells itself."""
    import _install

    shown = _install.load_launcher().shown
    assert not shown(b"EGL Error (0x3009): EGL_BAD_MATCH: Arguments are inconsistent (for example, ...).\n")
    assert not shown(b"Saved: '/tmp/armrl-sheet-x/tile0.png'\n") and not shown(b"\n")
    assert not shown(b"INFO Draco mesh compression is available, use library at /x/libextern_draco.so\n")
    assert shown(b"learning circle (0%)\n") and shown(b"wrote render: out/still.png (5.1 s)\n")
    assert shown(b"armature_rl: could not write the video: this Blender has no FFmpeg\n")
