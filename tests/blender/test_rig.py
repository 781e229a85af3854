"""scene/rig.py and the lookups of scene/convention.py against real Blender, no mocks.

Numbers are compared in the thesis frame: Blender's evaluated pose must be
the engine's forward kinematics.
"""

from __future__ import annotations

import bpy
import mathutils
import numpy as np
import pytest
from _helpers import TOL


@pytest.mark.parametrize("rig_id", ["arm4", "arm2"])
def test_evaluated_hand_matches_forward_kinematics(ext, rig_id):
    R = ext.rig
    rig = ext.engine.rig_file.load_rig(rig_id)
    obj = R.build_rig(bpy.context.scene, rig)
    assert obj.type == 'ARMATURE' and obj.name in bpy.context.scene.objects
    assert [b.name for b in obj.data.bones] == [j.bone for j in rig.joints]
    assert R.rig_of_object(obj).to_dict() == rig.to_dict()
    assert "armrl_unit" not in obj  # the unit is the stored rig's, one source
    rng = np.random.default_rng(7)
    poses = [[j.minimum + j.step * rng.integers(0, j.count) for j in rig.joints] for _ in range(30)]
    if rig_id == "arm4":
        # shPitch past 180: Limit Rotation must not fold these back.
        poses += [[40, 90, pitch, 30] for pitch in (180, 190, 200, 220, 240)]
    for pose in poses:
        R.set_pose(obj, rig, pose)
        expected = rig.forward_kinematics([pose])[0]
        np.testing.assert_allclose(R.evaluated_hand(obj), expected, atol=TOL, err_msg=str(pose))
    depsgraph = bpy.context.evaluated_depsgraph_get()
    np.testing.assert_allclose(R.evaluated_hand(obj, depsgraph), expected, atol=TOL)
    for bone in obj.pose.bones:
        assert bone.rotation_mode == 'XYZ' and tuple(bone.lock_rotation) == (True, True, False)
        assert any(c.type == 'LIMIT_ROTATION' for c in bone.constraints)
    body = [o for o in bpy.data.objects if o.parent == obj]
    on_bones = {o.parent_bone for o in body if o.parent_type == 'BONE'}
    assert on_bones >= {j.bone for j, link in zip(rig.joints, rig.dh) if link.a > 1e-9}  # the arm's links
    assert all(o.get("armrl_made") and o.get("armrl_role") == "body" for o in body)


def test_limit_rotation_clamps_outside_the_range(ext):
    rig = ext.engine.rig_file.load_rig("arm4")
    obj = ext.rig.build_rig(bpy.context.scene, rig)
    for asked, kept in ((250, 240), (-20, 0)):
        ext.rig.set_pose(obj, rig, [0, 90, asked, 0])
        np.testing.assert_allclose(ext.rig.evaluated_hand(obj), rig.forward_kinematics([[0, 90, kept, 0]])[0],
                                   atol=TOL)


def test_rebuild_reuses_ours_and_spares_users(ext):
    scene = bpy.context.scene
    rig = ext.engine.rig_file.load_rig("arm4")
    user = bpy.data.objects.new("ArmatureRL", bpy.data.meshes.new("user mesh"))
    scene.collection.objects.link(user)
    first = ext.rig.build_rig(scene, rig)
    assert first != user and first.name != "ArmatureRL"
    count = len(bpy.data.objects)
    again = ext.rig.build_rig(scene, rig)
    assert again == first and len(bpy.data.objects) == count
    assert bpy.data.objects["ArmatureRL"] == user and user.type == 'MESH'
    with pytest.raises(ext.errors.ArmatureRLError):
        ext.rig.rig_of_object(user)
    with pytest.raises(ext.errors.ArmatureRLError):
        ext.rig.set_pose(first, rig, [0, 0])


def test_current_pose_snaps_to_the_grid_and_thesis_point_inverts_the_convention(ext):
    scene = bpy.context.scene
    rig = ext.engine.rig_file.load_rig("arm4")
    obj = ext.rig.build_rig(scene, rig)
    obj.location = (0.3, -0.2, 1.0)  # thesis points are armature-local, not world
    pose = [j.minimum + j.step * (j.count // 3) for j in rig.joints]
    ext.rig.set_pose(obj, rig, [a + 0.4 * j.step for a, j in zip(pose, rig.joints)])
    assert ext.rig.current_pose(obj, rig) == pose
    ext.rig.set_pose(obj, rig, [j.maximum + 50 for j in rig.joints])  # off the range: the last grid angle
    assert ext.rig.current_pose(obj, rig) == [j.minimum + j.step * (j.count - 1) for j in rig.joints]
    point = (12.0, -40.0, 63.0)
    local = ext.convention.to_local([point], rig.unit)[0]
    bpy.context.view_layer.update()
    world = obj.matrix_world @ mathutils.Vector(local)
    np.testing.assert_allclose(ext.rig.thesis_point(obj, rig, world), point, atol=1e-4)
    np.testing.assert_allclose(ext.convention.to_thesis([local], rig.unit)[0], point, atol=1e-9)


def test_require_rig_names_what_is_wrong(ext):
    scene = bpy.context.scene
    error = ext.errors.ArmatureRLError
    with pytest.raises(error, match="press Create Rig"):
        ext.rig.require_rig(scene)
    rig = ext.engine.rig_file.load_rig("arm4")
    obj = ext.rig.build_rig(scene, rig)
    scene.armrl.armature = obj
    found, found_rig = ext.rig.require_rig(scene)
    assert found == obj and found_rig.to_dict() == rig.to_dict()
    scene.collection.objects.unlink(obj)
    with pytest.raises(error, match="no longer in scene"):
        ext.rig.require_rig(scene)


def test_one_rig_finder(ext):
    C = ext.convention
    scene = bpy.context.scene
    error = ext.errors.ArmatureRLError
    with pytest.raises(error, match="holds no Armature RL rig"):
        C.find_rig_object(scene)
    first = ext.rig.build_rig(scene, ext.engine.rig_file.load_rig("arm4"), name="First")
    assert C.find_rig_object(scene) == first == C.find_rig_object(None)
    second = ext.rig.build_rig(scene, ext.engine.rig_file.load_rig("arm2"), name="Second")
    with pytest.raises(error, match="several rigs.*choose"):
        C.find_rig_object(None, hint="choose one")
    assert C.find_rig_object(scene, several="first") in (first, second)
    assert C.find_rig_object(None, "Second") == second
    with pytest.raises(error, match="no Armature RL rig named 'Third'"):
        C.find_rig_object(scene, "Third")
    assert C.scene_of(second) == scene
    assert C.object_in_scene(second, scene)
    C.remove_object(second)
    assert not C.object_in_scene(second, scene) and "Second" not in bpy.data.armatures
