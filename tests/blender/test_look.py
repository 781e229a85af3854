"""The bake's look (scene/look.py, issue 34's "Beyond"): on our rig the head turns to the chalk with a
person's lag and the free arm sways a little, keyed sparsely in actions of ours that a second bake
replaces and ``look OFF`` removes; measured on what Blender plays (frame_set, world matrices)."""

from __future__ import annotations

import bpy
import numpy as np
from _helpers import fcurves_of
from mathutils import Vector

from .test_chain import metarig, rigify  # noqa: F401 - a fixture
from .test_chain_draw import CHAIN
from .test_played_bake import baked, hi  # noqa: F401 - a fixture


def _part(ext, obj, part):
    found = ext.look.body_part(obj, part)
    assert found is not None
    return found


def _look_actions() -> list:
    return [a for a in bpy.data.actions if a.get("armrl_role") == "look"]


def _angle(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.degrees(np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1.0, 1.0))))


def _gaze_and_arm(ext, scene, obj, frames):
    """Per frame: degrees between the head's nose and the chalk tip, the head's turn from its rest, and
    the free arm's swing from its rest; all in the world."""
    head, arm = _part(ext, obj, ext.look.HEAD), _part(ext, obj, ext.look.FREE_ARM)
    rig = ext.rig.rig_of_object(obj)
    rows = []
    for frame in frames:
        scene.frame_set(int(frame))
        tip = obj.matrix_world @ obj.pose.bones[rig.joints[-1].bone].tail
        nose = head.matrix_world.to_3x3() @ Vector((0.0, -1.0, 0.0))  # thesis +z, toward the board
        rest_nose = obj.matrix_world.to_3x3() @ Vector((0.0, -1.0, 0.0))
        hang = arm.matrix_world.to_3x3() @ Vector((0.0, 0.0, -1.0))
        rest_hang = obj.matrix_world.to_3x3() @ Vector((0.0, 0.0, -1.0))
        rows.append((_angle(nose, tip - head.matrix_world.translation), _angle(nose, rest_nose),
                     _angle(hang, rest_hang)))
    return np.array(rows)


def test_default_bake_turns_the_head_to_the_chalk_and_sways_the_free_arm(ext, hi):
    record, rig = hi
    scene, obj, laid, _result = baked(ext, record, rig)
    frames = np.arange(laid.first + 12, laid.last + 1, 3)
    pen = laid.pen_down_at(frames.astype(float))
    rows = _gaze_and_arm(ext, scene, obj, frames)
    gaze, turn, swing = rows.T
    assert np.median(gaze[pen]) < 6.0 and gaze[pen].max() < 15.0  # the chalk in front of its eyes
    assert turn.max() > 10.0  # it does turn (the chalk is not straight ahead)
    assert 0.3 < swing.max() < 6.0 and np.ptp(swing) > 0.2  # relaxed: a little, never frozen
    head = _part(ext, obj, ext.look.HEAD)
    seconds = (laid.last - laid.first) / (scene.render.fps / scene.render.fps_base)
    action = head.animation_data.action
    assert action.get("armrl_role") == "look"
    counts = [len(c.keyframe_points) for c in fcurves_of(action)]
    assert counts and max(counts) / seconds <= 5.0, counts  # sparse: a few a second




def test_a_second_bake_replaces_the_look_and_off_removes_it(ext, hi):
    record, rig = hi
    scene, obj, laid, _result = baked(ext, record, rig)
    options = ext.engine.timeline.BakeOptions()
    ext.bake.bake(scene, obj, [laid], options)
    mine = [a for a in _look_actions() if a.get("armrl_owner") == obj.get("armrl_uid")]
    assert sorted(a.get("armrl_part") for a in mine) == ["free arm", "head"]
    ext.bake.bake(scene, obj, [laid], ext.engine.timeline.BakeOptions(look="OFF"))
    assert not [a for a in _look_actions() if a.get("armrl_owner") == obj.get("armrl_uid")]
    head = _part(ext, obj, ext.look.HEAD)
    assert head.animation_data is None or head.animation_data.action is None
    assert tuple(head.rotation_euler) == (0.0, 0.0, 0.0)


def _draw_on_metarig(ext, tmp_path, *extra) -> tuple[int, object]:
    obj = metarig()
    name = obj.name
    scene_path, out = tmp_path / "metarig.blend", tmp_path / f"out{len(list(tmp_path.glob('out*.blend')))}.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(scene_path))
    code = ext.batch.main(["draw", "--open", str(scene_path), "--armature", name, "--chain", "upper_arm.L:hand.L",
                           "--figures", "quartercircle", "--preset", "tuned", "--seed", "1", "--blend", str(out),
                           *extra])
    if code == 0:
        bpy.ops.wm.open_mainfile(filepath=str(out))
    return code, bpy.data.objects[name]


def _keyed_bones(obj) -> set:
    """The bones any action playing on ``obj`` keys (its NLA strips' and its active action's)."""
    animation = obj.animation_data
    actions = [s.action for t in animation.nla_tracks for s in t.strips if s.action is not None]
    actions += [animation.action] if animation.action is not None else []
    return {c.data_path.split('"')[1] for a in actions for c in fcurves_of(a) if c.data_path.startswith("pose.bones")}


def test_a_users_chain_keys_no_bone_outside_it_unless_named(rigify, ext, tmp_path):  # noqa: F811
    code, obj = _draw_on_metarig(ext, tmp_path)
    assert code == 0 and _keyed_bones(obj) == set(CHAIN)
    assert not _look_actions()
    code, obj = _draw_on_metarig(ext, tmp_path, "--look-bone", "spine.006")
    assert code == 0 and _keyed_bones(obj) == {*CHAIN, "spine.006"}
    (action,) = _look_actions()
    assert action["armrl_bone"] == "spine.006"
    scene = bpy.context.scene
    head = obj.pose.bones["spine.006"]
    strip = obj.animation_data.nla_tracks["Armature RL look"].strips[0]
    first, last = int(strip.frame_start), int(strip.frame_end)
    turned = []
    for frame in range((first + last) // 2, last, 6):
        scene.frame_set(frame)
        tip = obj.matrix_world @ (obj.pose.bones["hand.L"].tail)
        eye = obj.matrix_world @ ((head.head + head.tail) / 2)
        rest = obj.matrix_world.to_3x3() @ (head.bone.matrix_local.to_3x3().inverted() @ Vector((0.0, -1.0, 0.0)))
        face = obj.matrix_world.to_3x3() @ (head.matrix.to_3x3() @ rest)
        turned.append(_angle(face, tip - eye))
    assert max(turned) < 20.0, turned  # it looks near the hand (the hand is not the chalk's very tip)


def test_a_mistyped_look_bone_is_refused_with_the_nearest(rigify, ext, tmp_path, capsys):  # noqa: F811
    code, _obj = _draw_on_metarig(ext, tmp_path, "--look-bone", "spine.06")
    assert code != 0
    message = capsys.readouterr().err
    assert "no bone 'spine.06'" in message and "spine.006" in message and "Traceback" not in message
