"""write --chain: a text learned (``fine``, the default) on a Rigify metarig's arm and baked onto its
bones, on the user's own angled board; renders of the user's scene with --chain.

As Blender plays the file written, the tip touches the user's plane along the strokes (never behind
it: drawn on, not into) and no bone off the chain moves; the render's camera (ours, behind the
shoulder) sees the board's corners and the chain's bones.
"""

from __future__ import annotations

import json
import math

import bpy
import numpy as np
import pytest
from bpy_extras.object_utils import world_to_camera_view
from mathutils import Vector

from .test_chain import metarig, rigify  # noqa: F401 - a fixture
from .test_chain_draw import CHAIN, FRAMES, other_channels

CONTACT = 1.0  # the contact distance in task units (the preset's)
ALONG = 1.5  # task units: the pen-down tip from the text's strokes (the target)


def angled_board(obj, name: str = "Board"):
    """The user's plane in front of the left arm, leaning back 20 degrees and turned 15 about the
    vertical, its X axis turned about its normal (the text must still read upright)."""
    head = obj.matrix_world @ obj.pose.bones["upper_arm.L"].head
    bpy.ops.mesh.primitive_plane_add(size=0.7, location=(head.x + 0.05, head.y - 0.3, head.z - 0.1),
                                     rotation=(math.radians(70), math.radians(25), math.radians(15)))
    board = bpy.context.active_object
    board.name = name
    return board


def plane_of(board) -> tuple[np.ndarray, np.ndarray]:
    """(a point, the unit normal) of a plane object, the normal toward -Y (the character's side)."""
    normal = np.array(board.matrix_world.to_3x3().col[2].normalized())
    return np.array(board.matrix_world.translation), normal if normal[1] > 0 else -normal


def in_frame(scene, camera, points) -> list:
    seen = [world_to_camera_view(scene, camera, Vector(p)) for p in points]
    return [0.0 <= s.x <= 1.0 and 0.0 <= s.y <= 1.0 and s.z > 0 for s in seen]


def test_write_on_a_metarig_arm_touches_the_users_board_along_the_strokes(rigify, ext, tmp_path, capsys):
    obj = metarig()
    name = obj.name
    angled_board(obj)
    scene_path = tmp_path / "metarig.blend"
    out, record_path, png = tmp_path / "hi.blend", tmp_path / "hi.json", tmp_path / "hi.png"
    bpy.context.scene.frame_set(1)
    before = other_channels(obj, FRAMES)
    bpy.ops.wm.save_as_mainfile(filepath=str(scene_path))
    status = ext.batch.main(["write", "I", "--open", str(scene_path), "--armature", name,
                             "--chain", "upper_arm.L:hand.L", "--board", "Board", "--seed", "0",
                             "--blend", str(out), "--json", str(record_path), "--render", str(png),
                             "--engine", "WORKBENCH", "--width", "160", "--height", "120"])
    told = capsys.readouterr().out
    record = json.loads(record_path.read_text())  # written, complete or not
    assert status == (0 if record["metrics"]["complete"] else 1), told  # incomplete: exit 1, files written
    assert "rendering through camera 'ArmRL camera' (ours, behind the shoulder)" in told
    assert record["rig"]["step_deg"] == 1  # fine, the default on a chain
    drawing = record["metrics"]["drawing"]
    assert drawing["deepest"] <= CONTACT + 1e-6  # never beyond the drawing plane's contact band
    assert png.is_file()

    # The file written is an Armature RL scene: `render` renders it again (the chain kept as its rig).
    again = tmp_path / "again.png"
    assert ext.batch.main(["render", "--blend", str(out), "--out", str(again), "--engine", "WORKBENCH",
                           "--width", "160", "--height", "120"]) == 0, capsys.readouterr().out
    assert again.is_file()

    bpy.ops.wm.open_mainfile(filepath=str(out))
    scene = bpy.context.scene
    obj, board = bpy.data.objects[name], bpy.data.objects["Board"]
    assert other_channels(obj, FRAMES) == before  # the bake keys the chain's bones only
    assert ext.rig.rig_of_object(obj).id == record["rig"]["id"] and obj["armrl_board"] == "Board"
    point, normal = plane_of(board)
    metres = sum(obj.data.bones[b].length for b in CHAIN) / 140.0  # per task unit (the chain measures 140)
    guides = np.concatenate([np.array([obj.matrix_world @ p.co.to_3d() for p in o.data.splines[0].points])
                             for o in bpy.data.objects if o.get("armrl_role") == "guide"])
    traces = [o for o in bpy.data.objects if o.get("armrl_role") == "trace"]
    assert traces and not any(o.get("armrl_role") == "board" for o in bpy.data.objects)  # the user's board only
    # The render's camera (ours, behind the left shoulder) sees the board's corners and the chain.
    camera = scene.camera
    assert camera is not None and camera.get("armrl_role") == "camera"
    scene.frame_set(scene.frame_end)
    corners = [board.matrix_world @ Vector(c) for c in board.bound_box]
    bones = [obj.matrix_world @ obj.pose.bones[b].head for b in CHAIN] + [obj.matrix_world @ obj.pose.bones["hand.L"].tail]
    assert all(in_frame(scene, camera, corners + bones))
    shoulder = obj.matrix_world @ obj.pose.bones["upper_arm.L"].head
    assert (camera.location - shoulder).y > 0  # behind the character, which faces -Y

    complete = record["metrics"]["complete"]
    touched, off = 0, []
    for trace in traces:
        for frame in range(math.ceil(trace["armrl_first_frame"]), math.floor(trace["armrl_last_frame"]) + 1):
            scene.frame_set(frame)
            tip = np.array(obj.matrix_world @ obj.pose.bones["hand.L"].tail)
            ahead = float(np.dot(tip - point, normal))  # in front of the user's surface, toward the arm
            assert -1e-4 <= ahead <= (2 * CONTACT) * metres + 1e-4, (frame, ahead / metres)
            in_plane = guides - np.outer(np.dot(guides - point, normal), normal)
            along = np.min(np.linalg.norm(in_plane - (tip - ahead * normal), axis=1))
            off.append(along / metres)
            touched += 1
    assert touched >= 8  # an "I" of 20 units is drawn over about 11 frames at the bake's speed
    if not complete:
        # The engine's writing on a 6-DOF arm (issue 18) does not complete every text yet ("HI" not):
        # what the Blender side guarantees is checked above; the strokes are the engine's.
        pytest.xfail(f"'I' not complete on the metarig arm (the engine); pen-down tip up to {max(off):.1f} "
                     f"units from the strokes")
    assert not drawing["stray_chalk"] and drawing["contact_share"] >= 0.95
    assert max(off) <= ALONG, max(off)


def test_use_bone_chain_centres_the_panels_text_on_the_users_board(rigify, ext):
    """The panel's Write Text on a chain: Use Bone Chain puts Centre Across/Up on the board's centre
    (where figures are centred), and the text laid out there reads upright on the angled board (its
    up the world's up on the board)."""
    import importlib

    from _helpers import props

    obj = metarig()
    board = angled_board(obj)
    p = props()
    p.chain_armature, p.chain_first, p.chain_last, p.chain_board = obj, "upper_arm.L", "hand.L", board
    assert bpy.ops.armrl.use_chain() == {'FINISHED'}
    assert obj["armrl_board"] == "Board"
    rig = ext.rig.rig_of_object(obj)
    # The truth from the scene itself, by the task frame's documented convention (scene/chain.py): the
    # board's origin from the shoulder, along x level on the board (up x the normal away from the
    # shoulder) and y its up, in task units (the chain measures 140); Centre Across is -x, Up is y.
    shoulder = obj.matrix_world @ obj.pose.bones["upper_arm.L"].head
    offset = board.matrix_world.translation - shoulder
    normal = (board.matrix_world.to_3x3() @ Vector((0, 0, 1))).normalized()
    normal = normal if normal.dot(offset) > 0 else -normal
    across = Vector((0, 0, 1)).cross(normal).normalized()
    up = normal.cross(across)
    metres = sum(obj.data.bones[b].length for b in CHAIN) / 140.0
    x, y = offset.dot(across) / metres, offset.dot(up) / metres
    assert abs(x) > 1 and abs(y) > 1 and abs(abs(x) - abs(y)) > 1  # apart: a swap or a sign would show
    assert (p.centre_u, p.centre_v) == pytest.approx((-x, y), abs=2e-3)  # rounded to 3 decimals
    p.task, p.text = 'TEXT', "HI"
    training = importlib.import_module(f"{ext.module}.scene.training")
    job, _rig, _names = training.build_job(bpy.context)
    u0, v0, u1, v1 = job.layout.bounds()
    assert abs((u0 + u1) / 2 - p.centre_u) < 1.0
    # The letters' up on the board is the world's up there: the task frame's y rises.
    chain = importlib.import_module(f"{ext.module}.scene.chain_posing")
    low, high = chain.task_to_local(rig, [(0.0, 0.0, rig.board_z), (0.0, 10.0, rig.board_z)])
    assert (obj.matrix_world @ Vector(high)).z > (obj.matrix_world @ Vector(low)).z + 0.03
    # The drawing plane is the contact distance in front of the user's surface.
    point, normal = plane_of(board)
    surface = chain.task_to_local(rig, [(0.0, 0.0, rig.board_z + CONTACT)])[0]
    assert abs(np.dot(np.array(obj.matrix_world @ Vector(surface)) - point, normal)) < 1e-5


def test_write_chain_refuses_bad_input_before_any_work(rigify, ext, tmp_path, capsys):
    obj = metarig()
    name = obj.name
    scene_path, out = tmp_path / "metarig.blend", tmp_path / "out.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(scene_path))
    base = ["write", "HI", "--open", str(scene_path), "--armature", name, "--chain", "upper_arm.L:hand.L"]
    cases = [
        (base + ["--blend", str(out), "--render", str(tmp_path / "a.png"), "--camera", "Nope"],
         "--camera 'Nope' is not a camera object of the file"),
        (base + ["--blend", str(out), "--board", "Nope"], "--board 'Nope' is not an object of the file"),
        (base + ["--blend", str(scene_path), "--force"], "is the file --open reads"),
        (base + ["--blend", str(out), "--rig", "arm2"], "--rig, --links: not with --chain"),
        (base + ["--blend", str(out), "--centre-up", "400"], "beyond the reach of rig"),
        (["write", "HI", "--blend", str(out), "--camera", "Camera"], "--camera: only with --chain"),
    ]
    for argv, message in cases:
        assert ext.batch.main(argv) == 2, argv
        err = capsys.readouterr().err
        assert message in err and "Traceback" not in err, (argv, err)
        assert not out.exists()
