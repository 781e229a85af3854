"""Issue 19's defects on a user's own chain, each test failing on the code before its fix: the elbow's
range from anatomy (never from where the board is), hints that name the panel's own fields and button
(the flag on the command line), the rig written without --board, the scene's frame range never cut
below a user's animation, a clap point behind the back, and names cut at Blender's 63 bytes."""

from __future__ import annotations

import json
import math

import bpy
import numpy as np
import pytest
from _helpers import op_error, props

from .test_chain import board_in_front, chain_module, hand_built, metarig, posing_module, rigify  # noqa: F401 - a fixture


def board_behind(obj, bone: str, distance: float, drop: float):
    head = obj.matrix_world @ obj.pose.bones[bone].head
    bpy.ops.mesh.primitive_plane_add(size=0.6, location=(head.x, head.y + distance, head.z - drop),
                                     rotation=(math.radians(90), 0, 0))
    board = bpy.context.active_object
    board.name = "Behind"
    return board


def ranges(rig) -> dict:
    return {j.name: (j.minimum, j.maximum) for j in rig.joints}


def test_the_elbow_bends_forward_wherever_the_board_is_and_a_board_behind_is_refused(rigify, ext, tmp_path, capsys):
    obj = metarig()
    read = chain_module(ext).read_chain
    plain = read(obj, "upper_arm.L:hand.L", board_z=63.0)
    in_front = read(obj, "upper_arm.L:hand.L", board=board_in_front(obj, "upper_arm.L", 0.25, 0.1))
    assert ranges(plain)["forearm.L.x"] == ranges(in_front)["forearm.L.x"] == (0.0, 150.0)
    behind = board_behind(obj, "upper_arm.L", 0.25, 0.1)
    with pytest.raises(ext.errors.ArmatureRLError, match="--board 'Behind' is behind the character"):
        read(obj, "upper_arm.L:hand.L", board=behind)
    scene_path, out = tmp_path / "metarig.blend", tmp_path / "arm.json"
    bpy.ops.wm.save_as_mainfile(filepath=str(scene_path))
    assert ext.batch.main(["rig", "--open", str(scene_path), "--armature", obj.name, "--chain",
                           "upper_arm.L:hand.L", "--board", "Behind", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "is behind the character" in err and "put the board in front" in err and "Traceback" not in err
    assert not out.exists()


def test_an_elbow_whose_positive_axis_bends_backwards_gets_the_negated_range_printed_without_minus_zero(
        rigify, ext, tmp_path, capsys):
    obj = metarig()
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode='EDIT')
    obj.data.edit_bones["forearm.L"].roll += math.pi  # its local X turned round: +X now bends backwards
    bpy.ops.object.mode_set(mode='OBJECT')
    rig = chain_module(ext).read_chain(obj, "upper_arm.L:hand.L", board_z=63.0)
    assert ranges(rig)["forearm.L.x"] == (-150.0, 0.0)
    assert math.copysign(1.0, ranges(rig)["forearm.L.x"][1]) == 1.0  # not -0
    scene_path, out = tmp_path / "metarig.blend", tmp_path / "arm.json"
    bpy.ops.wm.save_as_mainfile(filepath=str(scene_path))
    assert ext.batch.main(["rig", "--open", str(scene_path), "--armature", obj.name, "--chain",
                           "upper_arm.L:hand.L", "--out", str(out)]) == 0
    # Only the rig's own line: the output path holds pytest's numbered folder ("pytest-0" on a fresh machine).
    said, = [line for line in capsys.readouterr().out.splitlines() if line.startswith("rig '")]
    assert "forearm.L.x -150..0," in said and "-0" not in said.replace("-0.", "")


def test_rig_without_board_records_the_board_draw_makes(rigify, ext, tmp_path):
    obj = metarig()
    scene_path, out = tmp_path / "metarig.blend", tmp_path / "arm.json"
    bpy.ops.wm.save_as_mainfile(filepath=str(scene_path))
    assert ext.batch.main(["rig", "--open", str(scene_path), "--armature", obj.name, "--chain",
                           "upper_arm.L:hand.L", "--out", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["board_z"] == 63.0  # draw --chain's own board: `learn --rig` learns figures on it
    rig = ext.engine.rig_file.rig_from_dict(data)
    job = ext.engine.job.LearningJob(ext.engine.world.GridWorld(rig), [ext.engine.tasks.Task(
        ext.engine.figures.figure_from_dict({"name": "dash", "kind": "polyline", "points": [[0, -40], [10, -40]]}))],
        ext.engine.params.LearningParams(solver="planner"), seed=0)
    job.run()
    assert job.results[0].segments


def use_chain(obj, first="upper_arm.L", last="hand.L"):
    p = props()
    p.chain_armature, p.chain_first, p.chain_last = obj, first, last
    return bpy.ops.armrl.use_chain()


def test_the_panels_messages_on_a_chain_name_its_own_fields_and_button(rigify, ext):
    obj = metarig()
    error = op_error(use_chain, obj=obj, last="nope")
    assert "Last Bone 'nope'" in error and "--chain" not in error, error
    props().chain_end_effector = "Nope"
    error = op_error(use_chain, obj=obj)
    assert "End Effector 'Nope' is neither a bone" in error and "--end-effector" not in error, error
    props().chain_end_effector = ""
    error = op_error(use_chain, obj=obj, first="hand.L", last="upper_arm.L")
    assert "First Bone 'hand.L' is not 'upper_arm.L' or one of its parents" in error, error
    assert use_chain(obj) == {'FINISHED'}
    p = props()
    p.task, p.figure, p.solver = 'FIGURE', "quartercircle", 'planner'
    obj.data.bones["forearm.L"].name = "elbow.L"
    error = op_error(bpy.ops.armrl.train)
    assert "has no bone 'forearm.L'" in error and "Use Bone Chain" in error and "Create Rig" not in error, error
    obj.data.bones["elbow.L"].name = "forearm.L"
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode='EDIT')
    obj.data.edit_bones.remove(obj.data.edit_bones["hand.L"])
    bpy.ops.object.mode_set(mode='OBJECT')
    error = op_error(bpy.ops.armrl.train)
    assert error.count("hand.L") == 1 and "Use Bone Chain" in error, error


def test_a_bake_never_cuts_a_users_animation_out_of_the_frame_range(ext, records):
    """The user's cube runs to frame 300; our bake is shorter: the range holds both."""
    from _helpers import create_rig

    bpy.ops.mesh.primitive_cube_add()
    cube = bpy.context.active_object
    for frame, x in ((20, 0.0), (300, 2.0)):
        cube.location.x = x
        cube.keyframe_insert("location", index=0, frame=frame)
    obj = create_rig()
    scene = bpy.context.scene
    baked = ext.bake_records(scene, obj, ext.rig.rig_of_object(obj), records[:1], ext.engine.timeline.BakeOptions())
    first, last = baked.frames[0]
    assert last < 300
    assert (scene.frame_start, scene.frame_end) == (min(first, 20), 300)
    # On a muted NLA track the user's animation does not play: the range is the bake's own; unmuted it plays.
    track = cube.animation_data.nla_tracks.new()
    track.strips.new("moves", 20, cube.animation_data.action)
    cube.animation_data.action = None
    track.mute = True
    ext.bake_records(scene, obj, ext.rig.rig_of_object(obj), records[:1], ext.engine.timeline.BakeOptions())
    assert (scene.frame_start, scene.frame_end) == (first, last)
    track.mute = False
    ext.bake_records(scene, obj, ext.rig.rig_of_object(obj), records[:1], ext.engine.timeline.BakeOptions())
    assert (scene.frame_start, scene.frame_end) == (min(first, 20), 300)


def test_a_clap_behind_the_back_is_refused(rigify, ext, tmp_path, capsys):
    obj = metarig()
    spine = obj.matrix_world @ obj.pose.bones["spine.003"].head
    scene_path = tmp_path / "metarig.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(scene_path))
    point = f"{spine.x:.4f},{spine.y + 0.33:.4f},{spine.z:.4f}"  # 33 cm behind the spine
    assert ext.batch.main(["clap", "--open", str(scene_path), "--armature", obj.name,
                           "--chains", "upper_arm.L:hand.L,upper_arm.R:hand.R", "--point", point,
                           "--blend", str(tmp_path / "clap.blend")]) == 2
    err = capsys.readouterr().err
    assert "behind the chest's plane" in err and " cm behind" in err and "Traceback" not in err
    assert not (tmp_path / "clap.blend").exists()


def test_a_non_ascii_chain_track_name_is_cut_at_63_bytes(ext):
    obj, _chalk = hand_built(bpy.context.scene)
    long_name = "Schulterblatt_\u00e4\u00f6\u00fc" * 3 + ".L"  # 53 characters, 62 bytes
    obj.data.bones["mixamorig:LeftArm"].name = long_name
    rig = chain_module(ext).read_chain(obj, f"{long_name}:mixamorig:LeftHand", board_z=63.0)
    bake = __import__(f"{ext.module}.scene.bake", fromlist=["track_name"])
    name = bake.track_name(rig)
    assert len(name.encode("utf-8")) <= 63 and name.startswith("Armature RL Schulterblatt")
    track = obj.animation_data_create().nla_tracks.new()
    track.name = name
    assert track.name == name  # Blender keeps it whole: the track is found again by its name
    convention = __import__(f"{ext.module}.scene.convention", fromlist=["fit_name"])
    assert convention.fit_name("clap " + "\u00e4" * 40) == "clap " + "\u00e4" * 29


def test_a_posed_location_a_held_scale_and_an_ambiguous_split_are_read_or_refused(ext):
    """A pose bone's location is folded into its rest (Blender's hand equals the engine's); a bone posed
    with a scale and a FIRST:LAST that splits two ways are refused."""
    from .test_chain import LENGTH_TOLERANCE, fk_errors, random_poses

    obj, _chalk = hand_built(bpy.context.scene)
    obj.pose.bones["mixamorig:LeftForeArm"].location = (1.5, -2.0, 3.0)
    bpy.context.view_layer.update()
    rig = chain_module(ext).read_chain(obj, "mixamorig:LeftArm:mixamorig:LeftHand")
    assert fk_errors(ext, obj, rig, random_poses(rig, 10, 3)).max() < LENGTH_TOLERANCE
    obj.pose.bones["mixamorig:LeftHand"].scale = (1.0, 1.2, 1.0)
    with pytest.raises(ext.errors.ArmatureRLError, match="is posed with scale"):
        chain_module(ext).read_chain(obj, "mixamorig:LeftArm:mixamorig:LeftHand")
    obj.pose.bones["mixamorig:LeftHand"].scale = (1.0, 1.0, 1.0)
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode='EDIT')
    for name in ("a:b", "a", "b:c", "c"):
        bone = obj.data.edit_bones.new(name)
        bone.head, bone.tail = (0, 0, 0), (0, 1, 0)
    bpy.ops.object.mode_set(mode='OBJECT')
    with pytest.raises(ext.errors.ArmatureRLError, match="more than one way"):
        chain_module(ext).read_chain(obj, "a:b:c")


def test_quaternion_keys_keep_their_sign_across_180_degrees(ext):
    """A quaternion bone swept through 180 degrees: each key within 90 degrees of the last in 4D
    (dot >= 0), so Blender interpolates the short way, and each is the pose's own rotation."""
    from mathutils import Euler, Quaternion

    obj, _chalk = hand_built(bpy.context.scene, ("XYZ", "QUATERNION", "XYZ"))
    rig = chain_module(ext).read_chain(obj, "mixamorig:LeftArm:mixamorig:LeftHand")
    joint = next(k for k, j in enumerate(rig.joints) if j.bone == "mixamorig:LeftForeArm")
    poses = np.zeros((7, len(rig.joints)))
    poses[:, joint] = (120, 150, 170, 180, 190, 210, 240)
    bone = rig.chain.bones[rig.chain.dofs[joint][0]]
    path, _indices, values = posing_module(ext).bone_values(rig, poses)[bone.name]
    assert path == "rotation_quaternion"
    assert all(np.dot(a, b) >= 0 for a, b in zip(values, values[1:]))
    for pose, value in zip(poses, values):
        angles = np.radians(np.asarray(bone.fixed, dtype=float))
        angles[rig.chain.dofs[joint][1]] = math.radians(pose[joint])
        assert Quaternion(value).rotation_difference(Euler(angles, 'XYZ').to_quaternion()).angle < 1e-6


def chain_drawn(ext, tmp_path, *extra) -> tuple:
    """The hand-built armature (scaled 0.01, turned) draws a quarter circle on a plane in front of it with
    the exact planner (quick); the output file opened, and the record."""
    obj, _chalk = hand_built(bpy.context.scene, ("ZXY", "XYZ", "YZX"))
    board_in_front(obj, "mixamorig:LeftArm", 0.25, 0.1)
    scene_path, out, alphabet = tmp_path / "hand.blend", tmp_path / "out.blend", tmp_path / "a.json"
    bpy.ops.wm.save_as_mainfile(filepath=str(scene_path))
    assert ext.batch.main(["draw", "--open", str(scene_path), "--armature", "Character", "--chain",
                           "mixamorig:LeftArm:mixamorig:LeftHand", "--end-effector", "Chalk", "--board", "Board",
                           "--figures", "quartercircle", "--preset", "tuned", "--solver", "planner",
                           "--blend", str(out), "--save-alphabet", str(alphabet), *extra]) == 0
    bpy.ops.wm.open_mainfile(filepath=str(out))
    record, = json.loads(alphabet.read_text())["figures"]
    return bpy.data.objects["Character"], record


def test_a_size_on_a_scaled_armature_is_in_world_metres(ext, tmp_path):
    """--size 0.12 on an armature at scale 0.01: the quarter circle's diameter is 0.12 m in the world (its
    guide spans its radius, 0.06 m, each way), not 0.12 m of the armature's own units."""
    _obj, _record = chain_drawn(ext, tmp_path, "--size", "0.12")
    guide, = [o for o in bpy.data.objects if o.get("armrl_role") == "guide"]
    points = np.array([(guide.matrix_world @ p.co.to_3d())[:] for s in guide.data.splines for p in s.points]
                      + [(guide.matrix_world @ p.co)[:] for s in guide.data.splines for p in s.bezier_points])
    assert np.ptp(points, axis=0).max() == pytest.approx(0.06, rel=0.02)
