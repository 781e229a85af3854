"""A user's data survives every bake (issue 14): nothing this extension did not make is removed or
unlinked; what it replaces it finds by its own tags; a bad rig is refused before anything changes."""

from __future__ import annotations

import json

import bpy
import pytest


def make_rig(ext):
    scene = bpy.context.scene
    rig = ext.engine.rig_file.load_rig("arm4")
    return scene, rig, ext.rig.build_rig(scene, rig)


def user_action(obj, name="My wave"):
    """A hand-keyed action of the user's, active on ``obj``."""
    bone = obj.pose.bones[0]
    bone.rotation_euler = (0.0, 0.0, 0.3)
    bone.keyframe_insert("rotation_euler", index=2, frame=1)
    bone.rotation_euler = (0.0, 0.0, 0.6)
    bone.keyframe_insert("rotation_euler", index=2, frame=20)
    action = obj.animation_data.action
    action.name = name
    return action


def scene_state(obj):
    animation = obj.animation_data
    tracks = [] if animation is None else [(t.name, [s.action.name for s in t.strips if s.action])
                                           for t in animation.nla_tracks]
    scene = bpy.context.scene
    return (sorted(bpy.data.actions.keys()), tracks, None if animation is None or animation.action is None
            else animation.action.name, (scene.frame_start, scene.frame_end), sorted(bpy.data.objects.keys()))


@pytest.mark.parametrize("active", [True, False])
def test_a_users_active_action_is_kept_on_its_own_track_and_survives_reload(ext, records, tmp_path, active):
    scene, rig, obj = make_rig(ext)
    user_action(obj)
    options = ext.engine.timeline.BakeOptions(active_action=active)
    ext.bake_records(scene, obj, rig, records[:1] if active else records, options)
    kept = [t for t in obj.animation_data.nla_tracks if any(s.action and s.action.name == "My wave" for s in t.strips)]
    assert len(kept) == 1 and kept[0].mute
    path = tmp_path / "kept.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.open_mainfile(filepath=str(path))
    assert "My wave" in bpy.data.actions and bpy.data.actions["My wave"].users >= 1


def test_a_users_track_named_like_ours_is_kept(ext, records):
    scene, rig, obj = make_rig(ext)
    action = user_action(obj)
    animation = obj.animation_data
    animation.action = None
    track = animation.nla_tracks.new()
    track.name = "Armature RL"
    track.strips.new("mine", 1, action)
    ext.bake_records(scene, obj, rig, records)
    names = [(t.name, [s.action.name for s in t.strips]) for t in animation.nla_tracks]
    assert ("Armature RL", ["My wave"]) in names
    ours = [t for t in animation.nla_tracks if ext.bake.is_our_track(t)]
    assert len(ours) == 1 and len(ours[0].strips) == len(records)


def test_renaming_the_rig_and_baking_again_leaks_no_action(ext, records):
    scene, rig, obj = make_rig(ext)
    ext.bake_records(scene, obj, rig, records)
    before = len(bpy.data.actions)
    for name in ("Renamed", "Renamed again"):
        obj.name = name
        ext.bake_records(scene, obj, rig, records)
        assert len(bpy.data.actions) == before


@pytest.mark.parametrize("damage", ["rename bone", "delete bone", "no bones", "rig property", "rig not json"])
def test_a_damaged_rig_is_refused_before_anything_changes(ext, records, damage):
    scene, rig, obj = make_rig(ext)
    ext.bake_records(scene, obj, rig, records)
    if damage in ("rename bone", "delete bone", "no bones"):
        bpy.context.view_layer.objects.active = obj
        bpy.ops.object.mode_set(mode='EDIT')
        bones = obj.data.edit_bones
        if damage == "rename bone":
            bones["forearm"].name = "lower_arm"
        elif damage == "delete bone":
            bones.remove(bones["forearm"])
        else:
            for bone in list(bones):
                bones.remove(bone)
        bpy.ops.object.mode_set(mode='OBJECT')
    elif damage == "rig property":
        obj["armrl_rig"] = json.dumps({"id": "arm4", "joints": "not a list"})
    else:
        obj["armrl_rig"] = "{not json"
    before = scene_state(obj)
    with pytest.raises(ext.errors.ArmatureRLError) as refused:
        ext.bake_records(scene, obj, ext.rig.rig_of_object(obj), records)
    assert str(refused.value).count("\n") == 0
    assert scene_state(obj) == before
    # The operators report the same and change nothing either.
    scene.armrl.armature = obj
    ext.store.store_records(scene.armrl, records)
    for operator in (bpy.ops.armrl.bake, bpy.ops.armrl.preview):
        with pytest.raises(RuntimeError, match="Error"):
            operator()
        assert scene_state(obj) == before
