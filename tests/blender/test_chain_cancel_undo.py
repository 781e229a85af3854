"""Issue 19's two never-tried uses of a user's chain: the panel's Train cancelled half way, and undo of
a chain bake.  In background a modal operator never runs, so Train's modal() is driven through
`modal_outcome`, the function it forwards to, with a real job on a Rigify metarig's arm."""

from __future__ import annotations

import bpy
import pytest
from _helpers import fcurves_of, is_training, props, scene_state

from .test_chain import metarig, rigify  # noqa: F401 - a fixture

CHAIN = ("upper_arm.L", "forearm.L", "hand.L")


def user_wave(obj):
    """The user's own action on the metarig: a key on a chain bone and one on a bone off the chain."""
    for name, frame, angle in (("forearm.L", 1, 0.1), ("forearm.L", 40, 0.6), ("spine", 1, 0.0), ("spine", 40, 0.2)):
        bone = obj.pose.bones[name]
        bone.rotation_mode = 'XYZ'
        bone.rotation_euler = (angle, 0.0, 0.0)
        bone.keyframe_insert("rotation_euler", index=0, frame=frame)
    action = obj.animation_data.action
    action.name = "User Wave"
    return action


def keys_of(action) -> dict:
    return {(c.data_path, c.array_index): [tuple(k.co) for k in c.keyframe_points] for c in fcurves_of(action)}


def chain_scene(ext, preset="tuned"):
    obj = metarig()
    wave = user_wave(obj)
    p = props()
    p.chain_armature, p.chain_first, p.chain_last = obj, CHAIN[0], CHAIN[-1]
    assert bpy.ops.armrl.apply_preset(preset=preset) == {'FINISHED'}
    assert bpy.ops.armrl.use_chain() == {'FINISHED'}
    assert p.armature == obj and [b.name for b in ext.rig.rig_of_object(obj).chain.bones] == list(CHAIN)
    return obj, wave


def everything(obj) -> dict:
    """What a cancelled training must not change: the scene as the panel shows it, every data-block's
    names, the armature's own properties and pose, the user's keys."""
    return {"scene": scene_state(), "meshes": sorted(bpy.data.meshes.keys()),
            "objects": sorted(bpy.data.objects.keys()), "materials": sorted(bpy.data.materials.keys()),
            "properties": {k: str(obj[k]) for k in obj.keys()},
            "pose": {b.name: (b.rotation_mode, tuple(round(v, 6) for v in b.rotation_quaternion),
                              tuple(round(v, 6) for v in b.rotation_euler)) for b in obj.pose.bones},
            "keys": keys_of(obj.animation_data.action), "status": props().status}


@pytest.mark.parametrize("preset,task", [("tuned", 'ALPHABET'), ("fine", 'FIGURE')])
def test_train_on_a_chain_cancelled_half_way_leaves_the_scene_as_it_was(rigify, ext, preset, task):
    T = ext.training
    obj, wave = chain_scene(ext, preset)
    p = props()
    p.task, p.figure, p.solver, p.episodes = task, "circle", 'qlearning', 3000
    before = everything(obj)
    session = T.start_session(bpy.context)  # what Train's invoke() does before the timer
    assert is_training(ext) and len(session.job.tasks) == (7 if task == 'ALPHABET' else 1)
    results = [T.modal_outcome(session, 'TIMER')[0] for _ in range(4)]
    assert results == [{'RUNNING_MODAL'}] * 4 and 0 < p.progress < 1
    assert bpy.ops.armrl.cancel_train() == {'FINISHED'}  # the panel's Cancel
    result, reports = T.modal_outcome(session, 'TIMER')
    assert result == {'CANCELLED'} and reports == [('WARNING', "Training cancelled: the alphabet was not changed")]
    assert not is_training(ext) and p.progress == 0 and len(p.alphabet) == 0
    after = everything(obj)
    assert after.pop("status") == "Training cancelled: the alphabet was not changed"
    before.pop("status")
    assert after == before
    assert obj.animation_data.action == wave and not [a for a in bpy.data.actions if a.get("armrl_role")]
    assert bpy.ops.armrl.train.poll()  # and Train is offered again


def test_undo_of_a_chain_bake_gives_the_user_action_back(rigify, ext):
    obj, wave = chain_scene(ext)
    p = props()
    p.task, p.figure, p.solver = 'FIGURE', "quartercircle", 'planner'
    assert bpy.ops.armrl.train() == {'FINISHED'}
    keys = keys_of(wave)
    ik = obj.pose.bones["forearm.L"].constraints.new('IK')  # the user's own IK: the bake mutes it
    ik.name, ik.chain_count = "User IK", 2
    name = obj.name
    # The pose as the user's action puts it at this frame (undo evaluates the animation again).
    bpy.context.scene.frame_set(bpy.context.scene.frame_current)
    bpy.ops.ed.undo_push(message="trained")
    before = everything(obj)
    assert bpy.ops.armrl.bake('EXEC_DEFAULT', True) == {'FINISHED'}
    obj = bpy.data.objects[name]
    baked = obj.animation_data.action
    assert baked.name != "User Wave" and baked.get("armrl_chain") is not None
    assert {c.data_path.split('"')[1] for c in fcurves_of(baked)} <= set(CHAIN)
    assert p.alphabet["quartercircle"].frame_end > 0
    assert obj.pose.bones["forearm.L"].constraints["User IK"].mute is True
    bpy.ops.ed.undo()
    obj = bpy.data.objects[name]  # undo reloads the file's data: the old Python objects are stale
    assert obj.animation_data.action is not None and obj.animation_data.action.name == "User Wave"
    assert keys_of(obj.animation_data.action) == keys
    assert not [a for a in bpy.data.actions if a.get("armrl_role")]
    assert [t.name for t in obj.animation_data.nla_tracks] == []
    assert props().alphabet["quartercircle"].frame_end == 0
    assert everything(obj) == before
    assert obj.pose.bones["forearm.L"].constraints["User IK"].mute is False  # the user's IK is live again
