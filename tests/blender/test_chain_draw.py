"""draw --chain: figures learned on a user's bone chain and baked onto the user's own armature.

A Rigify human metarig's left arm (upper_arm.L to hand.L: shoulder 3 DOF, elbow 1, wrist 2, all
quaternion bones) draws a quarter circle with ``--preset tuned`` (fast; ``fine``, the default, is
tested by `test_chain_write`) on a board we make in front of it;
a hand-built armature of Euler bones (scaled 0.01, turned) draws it on the user's own plane.
"""

from __future__ import annotations

import json
import math

import bpy
import numpy as np

from .test_chain import board_in_front, chain_module, hand_built, metarig, posing_module, rigify  # noqa: F401 - a fixture

CHAIN = ("upper_arm.L", "forearm.L", "hand.L")
VERTEX_SLACK = 1e-3  # of the chain's length, beyond the record's own vertex error
FRAMES = (1, 9, 20, 33, 47)


def user_action(obj):
    """An action of the user's keying bones off the chain (the other arm, a leg) and one on it."""
    action = bpy.data.actions.new("Wave")
    obj.animation_data_create().action = action
    for name, values in (("forearm.R", ((1, 0.3), (40, -0.4))), ("shin.L", ((1, 0.0), (40, 0.5))),
                         ("forearm.L", ((1, 0.2), (40, 0.6)))):
        bone = obj.pose.bones[name]
        bone.rotation_mode = 'QUATERNION'
        for frame, angle in values:
            bone.rotation_quaternion = (math.cos(angle / 2), math.sin(angle / 2), 0.0, 0.0)
            bone.keyframe_insert("rotation_quaternion", frame=frame)
    return action


def curves_of(action) -> dict:
    """Every F-curve of an action (legacy or layered) by (data path, index): its keys."""
    if hasattr(action, "layers"):
        curves = [c for layer in action.layers for strip in layer.strips for bag in strip.channelbags
                  for c in bag.fcurves]
    else:
        curves = list(action.fcurves)
    return {(c.data_path, c.array_index): [tuple(k.co) for k in c.keyframe_points] for c in curves}


def other_channels(obj, frames) -> dict:
    """Each bone's channels but the chain's, as Blender plays the file at ``frames``."""
    scene = bpy.context.scene
    seen = {}
    for frame in frames:
        scene.frame_set(frame)
        for bone in obj.pose.bones:
            if bone.name not in CHAIN:
                seen[(frame, bone.name)] = np.round([*bone.location, *bone.rotation_quaternion,
                                                     *bone.rotation_euler, *bone.scale], 6).tolist()
    return seen


def test_metarig_arm_draws_a_quarter_circle_onto_its_own_bones(rigify, ext, tmp_path, capsys):
    obj = metarig()
    name = obj.name
    wave = user_action(obj)
    ik = obj.pose.bones["hand.L"].constraints.new('IK')
    ik.chain_count = 2
    ik_name = ik.name  # the command opens the file again: this reference goes
    before = other_channels(obj, FRAMES)
    wave_keys = curves_of(wave)
    scene_path, out, alphabet = tmp_path / "metarig.blend", tmp_path / "out.blend", tmp_path / "arm.json"
    bpy.context.scene.frame_set(1)
    bpy.ops.wm.save_as_mainfile(filepath=str(scene_path))
    # the rig the command reads: the same file, the same grid and board
    rig = chain_module(ext).read_chain(bpy.data.objects[name], "upper_arm.L:hand.L", step=10.0, board_z=63.0)

    # The user may stop instead: refused before any learning, the constraint named, nothing written.
    assert ext.batch.main(["draw", "--open", str(scene_path), "--armature", name, "--chain", "upper_arm.L:hand.L",
                           "--figures", "quartercircle", "--blend", str(out), "--constraints", "stop"]) == 2
    refused = capsys.readouterr()
    assert f"would override the bake's keys: hand.L: {ik_name} (IK" in refused.err and "learning" not in refused.err
    assert not out.exists()
    status = ext.batch.main(["draw", "--open", str(scene_path), "--armature", name, "--chain", "upper_arm.L:hand.L",
                             "--figures", "quartercircle", "--preset", "tuned", "--motion", "learned", "--seed", "1",
                             "--blend", str(out),
                             "--save-alphabet", str(alphabet)])
    told = capsys.readouterr().out
    assert status == 0, told
    assert f"muted for the bake (they would override its keys): hand.L: {ik_name} (IK)" in told
    assert "your action 'Wave' plays on" in told
    record, = json.loads(alphabet.read_text())["figures"]
    assert record["rig"]["id"] == f"{name}:upper_arm.L:hand.L" and record["rig"]["step_deg"] == 10

    bpy.ops.wm.open_mainfile(filepath=str(out))
    obj = bpy.data.objects[name]
    ours = [a for a in bpy.data.actions if a.get("armrl_role") == "action"]
    assert [a.name for a in ours] == ["ArmRL quartercircle"]
    assert list(ours[0]["armrl_chain"]) == list(CHAIN) and ours[0]["armrl_end_effector"] == "hand.L tail"
    keyed = curves_of(ours[0])
    assert {path for path, _index in keyed} == {f'pose.bones["{b}"].rotation_quaternion' for b in CHAIN}
    assert curves_of(bpy.data.actions["Wave"]) == wave_keys
    assert obj.pose.bones["hand.L"].constraints[ik_name].mute
    assert other_channels(obj, FRAMES) == before  # no other bone changes; the user's action still plays them
    assert any(o.get("armrl_role") == "board" and o.parent == obj for o in bpy.data.objects)
    assert any(o.get("armrl_role") == "trace" for o in bpy.data.objects)

    assert max(vertex_misses(ext, obj, rig, record)) <= VERTEX_SLACK * rig.chain.length()


def vertex_misses(ext, obj, rig, record) -> list:
    """Per vertex, how much farther than the record's vertex error the end effector is from it as Blender
    plays the bake (frame_set at the vertex poses' frames)."""
    scene = bpy.context.scene
    laid, = ext.lay_out(rig, [record], ext.engine.timeline.BakeOptions(motion="LEARNED"),  # the learned vertices
                                 fps=scene.render.fps / scene.render.fps_base)
    errors = record["metrics"]["vertex_errors"]
    assert len(laid.vertex_poses) == len(record["figure"]["vertices"]) == len(errors)
    misses = []
    for k, pose_index in enumerate(laid.vertex_poses):
        frame = float(laid.frames[pose_index])
        scene.frame_set(int(math.floor(frame)), subframe=frame - math.floor(frame))
        hand = posing_module(ext).evaluated_end(obj, rig)
        misses.append(float(np.linalg.norm(hand - record["figure"]["vertices"][k]) - errors[k]))
    return misses


def test_euler_bones_and_a_chalk_draw_on_the_users_board(ext, tmp_path):
    """Euler bones of three orders keyed on their DOF axes only; the user's plane as the board (no board
    of ours); the chalk object held in the hand passes the vertices."""
    obj, _chalk = hand_built(bpy.context.scene, ("ZXY", "XYZ", "YZX"))
    board_in_front(obj, "mixamorig:LeftArm", 0.25, 0.1)
    scene_path, out, alphabet = tmp_path / "hand.blend", tmp_path / "out.blend", tmp_path / "a.json"
    bpy.ops.wm.save_as_mainfile(filepath=str(scene_path))
    chain = "mixamorig:LeftArm:mixamorig:LeftHand"
    rig = chain_module(ext).read_chain(obj, chain, "Chalk", step=10.0, board=bpy.data.objects["Board"])
    # The exact planner: this checks the Euler keys and the chalk, not the learner (the metarig test above
    # learns a chain with Q-learning through the same command); Q-learning here took 7 of its 8 s.
    assert ext.batch.main(["draw", "--open", str(scene_path), "--armature", "Character", "--chain", chain,
                           "--end-effector", "Chalk", "--board", "Board", "--figures", "quartercircle", "--preset", "tuned",
                           "--motion", "learned", "--solver", "planner", "--blend", str(out), "--save-alphabet", str(alphabet)]) == 0
    record, = json.loads(alphabet.read_text())["figures"]
    bpy.ops.wm.open_mainfile(filepath=str(out))
    obj = bpy.data.objects["Character"]
    action, = [a for a in bpy.data.actions if a.get("armrl_role") == "action"]
    assert action["armrl_end_effector"] == "Chalk"
    axes = {(j.bone, "XYZ"[axis]) for j, (_b, axis) in zip(rig.joints, rig.chain.dofs)}
    keyed = {(path.split('"')[1], "XYZ"[index]) for path, index in curves_of(action)}
    assert keyed == axes and all(path.endswith(".rotation_euler") for path, _index in curves_of(action))
    assert not any(o.get("armrl_role") == "board" for o in bpy.data.objects)
    assert [o.get("armrl_figure") for o in bpy.data.objects if o.get("armrl_role") == "guide"] == ["quartercircle"]
    assert max(vertex_misses(ext, obj, rig, record)) <= VERTEX_SLACK * rig.chain.length()


def test_a_figure_out_of_reach_is_refused_before_learning(rigify, ext, tmp_path, capsys):
    name = metarig().name
    scene_path = tmp_path / "metarig.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(scene_path))
    status = ext.batch.main(["draw", "--open", str(scene_path), "--armature", name, "--chain", "upper_arm.L:hand.L",
                             "--figures", "circle", "--size", "3", "--blend", str(tmp_path / "out.blend")])
    err = capsys.readouterr().err
    assert status == 2
    assert "figure 'circle' at 3 m on the board is out of reach of the chain" in err
    assert " m over the tolerance 5" in err and "learning" not in err
    assert not (tmp_path / "out.blend").exists()
    assert ext.batch.main(["draw", "--open", str(scene_path), "--armature", name, "--chain", "upper_arm.L:hand.L",
                           "--figures", "circle", "--blend", str(scene_path), "--force"]) == 2
    assert "is the file --open reads" in capsys.readouterr().err
    assert ext.batch.main(["draw", "--armature", name, "--figures", "circle", "--blend", str(tmp_path / "x.blend")]) == 2
    assert "--armature: only with --chain" in capsys.readouterr().err


def skinned_sleeve(obj):
    """A user's mesh deformed by the armature (an Armature modifier), as a character's body is."""
    mesh = bpy.data.meshes.new("Sleeve")
    mesh.from_pydata([(0, 0, 0), (0.01, 0, 0), (0, 0.01, 0)], [], [(0, 1, 2)])
    sleeve = bpy.data.objects.new("Sleeve", mesh)
    bpy.context.scene.collection.objects.link(sleeve)
    sleeve.modifiers.new("Armature", 'ARMATURE').object = obj
    sleeve.vertex_groups.new(name="mixamorig:LeftForeArm").add([0, 1, 2], 1.0, 'REPLACE')
    return sleeve


def test_draw_on_a_chain_exports_fbx_glb_svg_and_a_report(ext, tmp_path):
    """With --chain, draw writes the exports and the reports as on our rig: the armature with the bake
    and the user's mesh it deforms, what the chalk drew, the records."""
    obj, _chalk = hand_built(bpy.context.scene, ("ZXY", "XYZ", "YZX"))
    skinned_sleeve(obj)
    scene_path = tmp_path / "hand.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(scene_path))
    out = {key: tmp_path / name for key, name in (("blend", "out.blend"), ("fbx", "out.fbx"), ("glb", "out.glb"),
                                                  ("svg", "out.svg"), ("report", "report.json"))}
    # The exact planner, as in the test above: the exports are checked here, not the learner.
    assert ext.batch.main(["draw", "--open", str(scene_path), "--armature", "Character",
                           "--chain", "mixamorig:LeftArm:mixamorig:LeftHand", "--figures", "quartercircle", "--preset", "tuned",
                           "--solver", "planner",
                           *[a for key, path in out.items() for a in (f"--{key}", str(path))]]) == 0
    report = json.loads(out["report"].read_text())
    assert [r["figure"]["name"] for r in report["figures"]] == ["quartercircle"]
    # The report lists the files before it, the learned records kept beside the .blend first (issue 36, 2).
    assert set(report["outputs"]) == {"alphabet", "blend", "fbx", "glb", "svg"}
    assert report["outputs"]["alphabet"] == str(tmp_path / "out.learned.json")
    assert "<polyline" in out["svg"].read_text()
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=str(out["glb"]))
    imported = {o.type for o in bpy.data.objects}
    assert {'ARMATURE', 'MESH'} <= imported
    assert any(o.name.startswith("Sleeve") for o in bpy.data.objects)
    armature = next(o for o in bpy.data.objects if o.type == 'ARMATURE')
    assert armature.animation_data is not None and bpy.data.actions
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.import_scene.fbx(filepath=str(out["fbx"]))
    assert any(o.type == 'ARMATURE' for o in bpy.data.objects) and bpy.data.actions
