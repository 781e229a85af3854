"""scene/chain.py against Blender's own evaluation: a user's bone chain read as an engine rig.

Blender's evaluated end effector must be the engine's FK to 1e-4 of the chain's
length (140 task units, so 0.014) on random poses, whatever the object's
transform, bone rolls, offsets and rotation modes.
"""

from __future__ import annotations

import importlib
import math

from pathlib import Path

import addon_utils
import bpy
import numpy as np
import pytest
from mathutils import Matrix

LENGTH_TOLERANCE = 1e-4  # of the chain's length


def chain_module(ext):
    """The installed copy's scene/chain.py (reading a chain)."""
    return importlib.import_module(f"{ext.module}.scene.chain")


def posing_module(ext):
    """The installed copy's scene/chain_posing.py (posing a chain, its evaluated end)."""
    return importlib.import_module(f"{ext.module}.scene.chain_posing")


def user_chain_module(ext):
    """The installed copy's scene/user_chain.py (the constraints that fight the keys)."""
    return importlib.import_module(f"{ext.module}.scene.user_chain")


@pytest.fixture
def rigify(ext):
    addon_utils.enable("rigify", default_set=True)
    yield
    addon_utils.disable("rigify", default_set=True)


def metarig():
    bpy.ops.object.armature_human_metarig_add()
    return bpy.context.active_object


def hand_built(scene, modes=("ZXY", "QUATERNION", "YZX")):
    """Three bones with rolls, an offset (not connected) forearm, mixed rotation modes, under a root bone,
    in an object scaled 0.01 and turned 90 degrees about X (a Mixamo-style import), and a chalk
    object held in the hand."""
    armature = bpy.data.armatures.new("Character")
    obj = bpy.data.objects.new("Character", armature)
    scene.collection.objects.link(obj)
    obj.rotation_euler = (math.radians(90), 0, math.radians(15))
    obj.scale = (0.01, 0.01, 0.01)
    obj.location = (0.4, -0.3, 0.1)
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode='EDIT')
    bones = armature.edit_bones
    root = bones.new("mixamorig:Spine")
    root.head, root.tail, root.roll = (0, 140, 0), (0, 150, 0), 0.3
    upper = bones.new("mixamorig:LeftArm")
    upper.head, upper.tail, upper.roll = (18, 145, 2), (45, 140, 5), math.radians(40)
    upper.parent = root
    lower = bones.new("mixamorig:LeftForeArm")
    lower.head, lower.tail, lower.roll = (46, 139, 6), (70, 137, 14), math.radians(-70)
    lower.parent = upper
    lower.use_connect = False
    hand = bones.new("mixamorig:LeftHand")
    hand.head, hand.tail, hand.roll = (70, 137, 14), (78, 136, 16), math.radians(120)
    hand.parent = lower
    hand.use_connect = True
    bpy.ops.object.mode_set(mode='OBJECT')
    for name, mode in zip(("mixamorig:LeftArm", "mixamorig:LeftForeArm", "mixamorig:LeftHand"), modes):
        obj.pose.bones[name].rotation_mode = mode
    obj.pose.bones["mixamorig:Spine"].rotation_euler = (0.2, -0.1, 0.3)
    obj.pose.bones["mixamorig:LeftForeArm"].rotation_quaternion = (0.98, 0.0, 0.2, 0.0)  # a held twist
    chalk = bpy.data.objects.new("Chalk", None)
    scene.collection.objects.link(chalk)
    chalk.parent, chalk.parent_type, chalk.parent_bone = obj, 'BONE', "mixamorig:LeftHand"
    chalk.matrix_parent_inverse = Matrix.Identity(4)
    chalk.location = (1.5, 4.0, -0.5)  # from the hand bone's tail, in its frame
    bpy.context.view_layer.update()
    return obj, chalk


def random_poses(rig, count, seed):
    rng = np.random.default_rng(seed)
    lo = np.array([j.minimum for j in rig.joints])
    hi = np.array([j.maximum for j in rig.joints])
    return lo + (hi - lo) * rng.random((count, len(lo)))


def fk_errors(ext, obj, rig, poses, world_point=None) -> np.ndarray:
    """|Blender's end effector - the engine's| per pose, as a share of the chain's length; with
    ``world_point`` the end effector is read in world space (an object) and mapped to the task frame."""
    errors = []
    frame = np.asarray(rig.chain.frame)
    for pose in poses:
        posing_module(ext).set_chain_pose(obj, rig, pose)
        if world_point is None:
            blender = posing_module(ext).evaluated_end(obj, rig)
        else:
            local = obj.matrix_world.inverted() @ world_point()
            blender = (np.linalg.inv(frame) @ np.append(np.array(local), 1.0))[:3]
        errors.append(np.linalg.norm(blender - rig.forward_kinematics([pose])[0]) / rig.chain.length())
    return np.array(errors)


def test_rigify_metarig_arm_matches_blender(rigify, ext):
    obj = metarig()
    rig = chain_module(ext).read_chain(obj, "upper_arm.L:forearm.L")
    assert [b.name for b in rig.chain.bones] == ["upper_arm.L", "forearm.L"]
    assert [(j.bone, "XYZ"[axis]) for j, (_b, axis) in zip(rig.joints, rig.chain.dofs)] == [
        ("upper_arm.L", "X"), ("upper_arm.L", "Y"), ("upper_arm.L", "Z"), ("forearm.L", "X")]
    assert rig.chain.length() == pytest.approx(140.0)
    assert rig.chain.end_name == "forearm.L tail"
    # the shoulder is the origin; the forearm's tail hangs below it, to the character's left (+x)
    rest = rig.forward_kinematics([[0, 0, 0, 0]])[0]
    assert rest[0] > 0 and rest[1] < 0
    errors = fk_errors(ext, obj, rig, random_poses(rig, 25, 1))
    assert errors.max() < LENGTH_TOLERANCE, errors.max()
    tail = obj.pose.bones["forearm.L"].tail  # the evaluated tail itself, not our reading of it
    np.testing.assert_allclose(
        (np.linalg.inv(rig.chain.frame) @ np.append(np.array(tail), 1))[:3],
        rig.forward_kinematics([random_poses(rig, 25, 1)[-1]])[0], atol=LENGTH_TOLERANCE * 140)
    hand = chain_module(ext).read_chain(obj, "upper_arm.L:hand.L")
    assert [b.name for b in hand.chain.bones] == ["upper_arm.L", "forearm.L", "hand.L"]
    assert fk_errors(ext, obj, hand, random_poses(hand, 15, 2)).max() < LENGTH_TOLERANCE


@pytest.mark.parametrize("modes", [("ZXY", "QUATERNION", "YZX"), ("XYZ", "AXIS_ANGLE", "QUATERNION"),
                                   ("ZYX", "XZY", "YXZ")])
def test_hand_built_scaled_rotated_armature_matches_blender(ext, modes):
    obj, chalk = hand_built(bpy.context.scene, modes)
    rig = chain_module(ext).read_chain(obj, "mixamorig:LeftArm:mixamorig:LeftHand", end_effector="Chalk")
    assert [b.name for b in rig.chain.bones] == ["mixamorig:LeftArm", "mixamorig:LeftForeArm", "mixamorig:LeftHand"]
    assert rig.chain.unit == pytest.approx(rig.unit)
    errors = fk_errors(ext, obj, rig, random_poses(rig, 25, 5), lambda: chalk.matrix_world.translation)
    assert errors.max() < LENGTH_TOLERANCE, errors.max()
    # The rig JSON alone (plain data) gives the same hands.
    again = ext.engine.rig_file.rig_from_dict(rig.to_dict())
    poses = random_poses(rig, 5, 6)
    np.testing.assert_allclose(again.forward_kinematics(poses), rig.forward_kinematics(poses), atol=1e-9)


def test_chain_errors_and_fighting_constraints(ext):
    obj, _chalk = hand_built(bpy.context.scene)
    errors = ext.errors.ArmatureRLError
    with pytest.raises(errors, match="is not .* one of its parents"):
        chain_module(ext).read_chain(obj, "mixamorig:LeftHand:mixamorig:LeftArm")
    with pytest.raises(errors, match="has no bone 'nothing' .it has 4 bones, none of a near name"):
        chain_module(ext).read_chain(obj, "mixamorig:LeftArm:nothing")
    with pytest.raises(errors, match="expected FIRST:LAST"):
        chain_module(ext).read_chain(obj, "mixamorig:LeftArm")
    with pytest.raises(errors, match="neither a bone"):
        chain_module(ext).read_chain(obj, "mixamorig:LeftArm:mixamorig:LeftHand", end_effector="Nope")
    hand = obj.pose.bones["mixamorig:LeftHand"]
    ik = hand.constraints.new('IK')
    ik.chain_count = 2
    found = user_chain_module(ext).fighting_constraints(obj, ["mixamorig:LeftArm", "mixamorig:LeftForeArm"])
    assert [str(c) for c in found] == [f"mixamorig:LeftHand: {ik.name} (IK, reaching mixamorig:LeftForeArm)"]
    assert [str(c) for c in user_chain_module(ext).fighting_constraints(obj, ["mixamorig:LeftHand"])] == \
        [f"mixamorig:LeftHand: {ik.name} (IK)"]
    user_chain_module(ext).mute_constraints(obj, found)
    assert ik.mute and user_chain_module(ext).fighting_constraints(obj, ["mixamorig:LeftArm", "mixamorig:LeftForeArm"]) == []


def test_a_constraint_named_with_a_colon_and_a_bracket_is_muted(ext):
    """A constraint's name may hold ": " and " (" (the text that names it): muting finds it by its
    bone and name, not by reading that text back (on bone mixamorig:LeftHand, itself with a colon)."""
    obj, _chalk = hand_built(bpy.context.scene)
    hand = obj.pose.bones["mixamorig:LeftHand"]
    copy = hand.constraints.new('COPY_ROTATION')
    copy.name = "rig: copy (from the mocap)"
    other = hand.constraints.new('COPY_LOCATION')
    other.name = "rig"  # the first part of the name above: the one a split on ": " would have muted
    module = user_chain_module(ext)
    found = module.fighting_constraints(obj, ["mixamorig:LeftHand"])
    assert [(c.bone, c.name, c.kind) for c in found] == [("mixamorig:LeftHand", "rig: copy (from the mocap)",
                                                          "COPY_ROTATION"), ("mixamorig:LeftHand", "rig", "COPY_LOCATION")]
    assert str(found[0]) == "mixamorig:LeftHand: rig: copy (from the mocap) (COPY_ROTATION)"
    module.mute_constraints(obj, found[:1])
    assert copy.mute and not other.mute
    assert [c.name for c in module.fighting_constraints(obj, ["mixamorig:LeftHand"])] == ["rig"]


def test_dof_defaults_from_limit_rotation_then_ik_then_human(ext):
    obj, _chalk = hand_built(bpy.context.scene)
    upper, lower = obj.pose.bones["mixamorig:LeftArm"], obj.pose.bones["mixamorig:LeftForeArm"]
    limit = upper.constraints.new('LIMIT_ROTATION')
    limit.owner_space = 'LOCAL'
    limit.use_limit_x, limit.min_x, limit.max_x = True, math.radians(-43), math.radians(71)
    limit.use_limit_y, limit.min_y, limit.max_y = True, 0.0, 0.0
    limit.use_limit_z, limit.min_z, limit.max_z = True, math.radians(-20), math.radians(20)
    lower.lock_ik_y = lower.lock_ik_z = True
    lower.use_ik_limit_x, lower.ik_min_x, lower.ik_max_x = True, math.radians(-35), math.radians(140)  # ik_min is at most 0
    rig = chain_module(ext).read_chain(obj, "mixamorig:LeftArm:mixamorig:LeftHand")
    ranges = [(j.name, j.minimum, j.maximum) for j in rig.joints]
    assert ranges == [("mixamorig:LeftArm.x", -40, 70), ("mixamorig:LeftArm.z", -20, 20),
                      ("mixamorig:LeftForeArm.x", -30, 140),
                      ("mixamorig:LeftHand.x", -60, 60), ("mixamorig:LeftHand.z", -30, 30)]
    assert user_chain_module(ext).fighting_constraints(obj, [b.name for b in rig.chain.bones]) == []


LEARN_SCRIPT = """
import json, sys
from armature_rl.drawing.figures import figure_from_dict
from armature_rl.drawing.job import LearningJob
from armature_rl.drawing.tasks import Task
from armature_rl.core.params import load_params
from armature_rl.core.rig_file import rig_from_dict
from armature_rl.core.world import GridWorld
assert "bpy" not in sys.modules
rig = rig_from_dict(json.load(open(sys.argv[1])))
job = LearningJob(GridWorld(rig), [Task(figure_from_dict(json.loads(sys.argv[2])))], load_params("tuned"), seed=4)
job.run()
print(json.dumps([s.actions for s in job.results[0].segments]))
"""
FIGURE = {"name": "corner", "kind": "polyline", "points": [[-10, -30], [15, -30], [15, -55]]}


def board_in_front(obj, bone: str, distance: float, drop: float):
    """A plane facing the character (normal along world Y), ``distance`` m in front of ``bone``'s head."""
    head = obj.matrix_world @ obj.pose.bones[bone].head
    bpy.ops.mesh.primitive_plane_add(size=0.6, location=(head.x, head.y - distance, head.z - drop),
                                     rotation=(math.radians(90), 0, 0))
    board = bpy.context.active_object
    board.name = "Board"
    return board


def test_rig_command_writes_a_preset_that_learns_the_same_strings_without_blender(rigify, ext, tmp_path):
    import json
    import subprocess
    import sys

    name = metarig().name
    # The drawing plane lies the contact distance (1 unit, 0.551 / 140 m) in front of the user's plane.
    board_in_front(bpy.data.objects[name], "upper_arm.L", 0.25 + 0.551 / 140, 0.1)
    scene_path, rig_path = tmp_path / "metarig.blend", tmp_path / "arm.json"
    bpy.ops.wm.save_as_mainfile(filepath=str(scene_path))
    status = ext.batch.main(["rig", "--open", str(scene_path), "--armature", name, "--chain",
                             "upper_arm.L:forearm.L", "--board", "Board", "--out", str(rig_path)])
    assert status == 0
    data = json.loads(rig_path.read_text())
    assert data["kinematics"] == "chain" and data["board_z"] == pytest.approx(0.25 / (0.551 / 140), rel=0.005)
    obj = bpy.data.objects[name]  # the file was opened again
    rig = chain_module(ext).read_chain(obj, "upper_arm.L:forearm.L", board=bpy.data.objects["Board"])
    engine = ext.engine
    job = engine.job.LearningJob(engine.world.GridWorld(rig), [engine.tasks.Task(engine.figures.figure_from_dict(FIGURE))],
                                 engine.params.load_params("tuned"), seed=4)
    job.run()
    in_blender = [s.actions for s in job.results[0].segments]
    assert job.results[0].complete and all(in_blender)
    root = Path(__file__).resolve().parents[2]
    plain = subprocess.run([sys.executable, "-c", LEARN_SCRIPT, str(rig_path), json.dumps(FIGURE)], cwd=root,
                           capture_output=True, text=True, timeout=300)
    assert plain.returncode == 0, plain.stderr
    assert json.loads(plain.stdout) == in_blender
    assert ext.batch.main(["rig", "--open", str(scene_path), "--armature", "Nope", "--chain", "a:b",
                           "--out", str(tmp_path / "x.json")]) == 2
