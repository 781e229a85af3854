"""The default bake plays the smooth motion (scene/played_keys.py, issue 34): measured on what Blender
plays, one sample a frame through its own evaluation (frame_set, the hand's bone tail), "HI" on arm4 is
smooth, on the board pen down and on its strokes, keyed sparsely with Bezier keys Blender keeps as
written; ``motion LEARNED`` bakes the learned poses' keys as before; the exports carry the new keys; a
user's quaternion chain plays the motion the engine laid out.
"""

from __future__ import annotations

import copy
import json
import math

import bpy
import numpy as np
import pytest
from _helpers import fcurves_of

from .test_chain import chain_module, metarig, posing_module, rigify  # noqa: F401 - a fixture
from .test_chain_draw import CHAIN, FRAMES, other_channels
from .test_export import hand_path

MILLIMETRE = 1e-3


_WRITTEN: dict = {}  # "HI", written once for the module (about a second)


@pytest.fixture
def hi(ext):
    """"HI" written with ``fine`` (seed 0): (a copy of its record, the rig it was written on)."""
    if not _WRITTEN:
        engine = ext.engine
        params = engine.params.load_params("fine")
        rig = engine.rig_file.load_rig("arm4").with_step(params.grid_step)
        writing = engine.text_job
        result = writing.write_text(engine.world.GridWorld(rig), writing.plan_text(rig, "HI"), params, 0,
                                    writing.TextOptions())
        _WRITTEN.update(record=engine.text_record.writing_record(result), rig=rig)
    return copy.deepcopy(_WRITTEN["record"]), _WRITTEN["rig"]


def baked(ext, record, rig, **options):
    scene = bpy.context.scene
    obj = ext.rig.build_rig(scene, rig)
    timeline = ext.engine.timeline
    options = timeline.BakeOptions(**options)
    (laid,) = ext.lay_out(rig, [record], options, fps=scene.render.fps / scene.render.fps_base)
    result = ext.bake.bake(scene, obj, [laid], options)
    return scene, obj, laid, result


def tips(ext, scene, obj, frames) -> np.ndarray:
    tip = []
    for frame in frames:
        scene.frame_set(int(frame))
        tip.append(ext.rig.evaluated_hand(obj))
    return np.array(tip)


def key_frames(curve) -> np.ndarray:
    return np.array([point.co[0] for point in curve.keyframe_points])


def test_the_default_bake_plays_smooth_on_the_board(ext, hi):
    record, rig = hi
    scene, obj, laid, result = baked(ext, record, rig)
    (action,) = result.actions
    assert action["armrl_motion"] == "SMOOTH" and laid.played is not None
    assert scene.frame_start == laid.first and scene.frame_end == laid.last
    bones = [j.bone for j in rig.joints]
    curves = sorted(fcurves_of(action), key=lambda c: bones.index(c.data_path.split('"')[1]))
    for curve, keys in zip(curves, laid.played.keys):  # the engine's keys, as written, kept as written
        points = curve.keyframe_points
        assert {p.interpolation for p in points} == {"BEZIER"}
        assert {p.handle_left_type for p in points} == {p.handle_right_type for p in points} == {"ALIGNED"}
        np.testing.assert_allclose([p.co[1] for p in points], np.radians(keys.values), atol=1e-6)
        np.testing.assert_allclose([p.handle_right[1] for p in points], np.radians(keys.right[:, 1]), atol=1e-5)
        np.testing.assert_allclose(key_frames(curve), keys.frames)
    frames = np.arange(laid.first, laid.last + 1)
    tip = tips(ext, scene, obj, frames)
    # Blender plays what the engine laid out (its angles, within float32 bones).
    assert np.abs(tip - rig.forward_kinematics(laid.played.angles)).max() < 1e-3
    pen = laid.pen_down_at(frames.astype(float))
    measured = ext.engine.played.played_metrics(tip, pen, laid.ideal, float(rig.board_z), rig.unit, laid.contact,
                                                24.0, [key_frames(c) for c in curves])
    assert measured.zigzag <= 1.04 and measured.stutter <= 0.05 and measured.within_1mm >= 0.95, measured
    assert measured.keys_per_second <= 8 and measured.chalk_to_strokes <= 0.6 and measured.strokes_to_chalk <= 0.6
    # Chalk only with the pen down: every trace is drawn on frames the pen is down.
    traces = [o for o in bpy.data.objects if o.get("armrl_role") == "trace"]
    assert len(traces) == 4  # H's three strokes, I's one: each unbroken
    for trace in traces:
        drawn = np.arange(math.ceil(trace["armrl_first_frame"]), math.floor(trace["armrl_last_frame"]) + 1)
        assert laid.pen_down_at(drawn.astype(float)).all()
    # And the pen-up moves clear the board's contact distance.
    up = ~laid.pen_down_at(frames.astype(float))
    lifted = np.abs(tip[up, 2] - rig.board_z) > laid.contact
    touching_up = tip[up][~lifted]
    if len(touching_up):  # a lift's first frame or a landing's last may still touch, on the stroke's end
        starts = np.concatenate([s[:-1] for s in laid.ideal])
        ends = np.concatenate([s[1:] for s in laid.ideal])
        assert ext.engine.chalk.distances_to_segments(touching_up[:, :2], starts, ends).max() <= 0.1


def test_motion_learned_bakes_the_learned_keys(ext, hi):
    record, rig = hi
    scene, obj, laid, result = baked(ext, record, rig, motion="LEARNED", active_action=True, traces=False)
    (action,) = result.actions
    assert action["armrl_motion"] == "LEARNED" and laid.played is None
    frames, index = laid.keys()
    bones = [j.bone for j in rig.joints]
    for curve in fcurves_of(action):
        k = bones.index(curve.data_path.split('"')[1])
        points = curve.keyframe_points
        assert {p.interpolation for p in points} == {"LINEAR"}
        at = np.abs(frames[None, :] - key_frames(curve)[:, None]).argmin(axis=1)
        np.testing.assert_allclose(frames[at], key_frames(curve), atol=1e-4)  # every key a learned pose's,
        np.testing.assert_allclose([p.co[1] for p in points], np.radians(laid.poses[index[at], k]), atol=1e-5)
    assert scene.frame_end == laid.last


@pytest.mark.parametrize("kind", ["fbx", "glb", "bvh"])
def test_the_exports_carry_the_smooth_keys(ext, hi, tmp_path, kind):
    record, rig = hi
    scene, obj, laid, _result = baked(ext, record, rig, traces=False)
    keyed = set(laid.played.key_frames.tolist())
    frames = [f for f in range(laid.first + 1, laid.last) if f not in keyed][::9]  # between keys
    bones = [j.bone for j in rig.joints]
    hand = hand_path(scene, obj, frames)
    turns = np.array([bone_turns(scene, obj, bone, frames) for bone in bones])
    assert np.ptp(hand, axis=0).max() > 0.02 and turns.max() > 5  # the hand moves between these frames
    path = tmp_path / f"hi.{kind}"
    getattr(ext.export, f"export_{kind}")(path, obj)
    bpy.ops.wm.read_homefile(use_empty=True)
    if kind == "bvh":
        bpy.ops.import_anim.bvh(filepath=str(path), axis_forward='Y', axis_up='Z', global_scale=1.0,
                                frame_start=laid.first, use_fps_scale=False, rotate_mode='NATIVE')
    elif kind == "fbx":
        bpy.ops.import_scene.fbx(filepath=str(path), anim_offset=0.0)  # the importer shifts by 1 by default
    else:
        bpy.ops.import_scene.gltf(filepath=str(path))
    (imported,) = [o for o in bpy.data.objects if o.type == 'ARMATURE']
    if kind == "bvh":  # the armature's own space, as it was
        assert np.abs(hand_path(bpy.context.scene, imported, frames) - hand).max() < 0.2 * MILLIMETRE
    # FBX and glTF read bones back in their own orientations and the armature in its own space: each
    # bone's turn since the first frame, an angle no change of axes alters, is what must come back.
    again = np.array([bone_turns(bpy.context.scene, imported, bone, frames) for bone in bones])
    assert np.abs(again - turns).max() < 0.01, kind  # degrees


def bone_turns(scene, obj, bone: str, frames) -> np.ndarray:
    """How far ``bone`` has turned (degrees, in the armature's space) at each of ``frames`` since the first."""
    rotations = []
    for frame in frames:
        scene.frame_set(frame)
        rotations.append(np.array(obj.pose.bones[bone].matrix.to_3x3().normalized()))
    relative = [r @ rotations[0].T for r in rotations]
    return np.degrees([math.acos(np.clip((np.trace(r) - 1) / 2, -1, 1)) for r in relative])


def test_a_quaternion_chain_plays_the_laid_out_motion_on_its_bones_only(rigify, ext, tmp_path):
    """A Rigify metarig's left arm (quaternion bones) draws a quarter circle (``tuned``, fast): each
    bone's four channels through the channel values at the thirds of each segment play the engine's
    motion within a millimetre, on the board, keyed on the chain's bones only."""
    obj = metarig()
    name = obj.name
    bpy.context.scene.frame_set(1)
    before = other_channels(obj, FRAMES)
    scene_path, out, alphabet = tmp_path / "metarig.blend", tmp_path / "out.blend", tmp_path / "arm.json"
    bpy.ops.wm.save_as_mainfile(filepath=str(scene_path))
    assert ext.batch.main(["draw", "--open", str(scene_path), "--armature", name, "--chain", "upper_arm.L:hand.L",
                           "--figures", "quartercircle", "--preset", "tuned", "--seed", "1", "--blend", str(out),
                           "--save-alphabet", str(alphabet)]) == 0
    record, = json.loads(alphabet.read_text())["figures"]
    bpy.ops.wm.open_mainfile(filepath=str(out))
    obj = bpy.data.objects[name]
    scene = bpy.context.scene
    rig = chain_module(ext).read_chain(obj, "upper_arm.L:hand.L", step=10.0, board_z=63.0)
    (laid,) = ext.lay_out(rig, [record], fps=scene.render.fps / scene.render.fps_base)
    (action,) = [a for a in bpy.data.actions if a.get("armrl_role") == "action"]
    assert action["armrl_motion"] == "SMOOTH"
    paths = {c.data_path for c in fcurves_of(action)}
    assert paths == {f'pose.bones["{b}"].rotation_quaternion' for b in CHAIN}
    assert {p.handle_left_type for c in fcurves_of(action) for p in c.keyframe_points} == {"FREE"}
    assert other_channels(obj, FRAMES) == before
    frames = np.arange(laid.first, laid.last + 1)
    tip = []
    for frame in frames:
        scene.frame_set(int(frame))
        tip.append(posing_module(ext).evaluated_end(obj, rig))
    tip = np.array(tip)
    wanted = rig.forward_kinematics(laid.played.angles)
    assert np.linalg.norm(tip - wanted, axis=1).max() * rig.unit < MILLIMETRE
    measured = ext.engine.played.played_metrics(tip, np.ones(len(frames), dtype=bool), laid.ideal,
                                                float(rig.board_z), rig.unit, laid.contact, 24.0)
    assert measured.within_1mm >= 0.95 and measured.stutter <= 0.05 and measured.zigzag <= 1.04, measured
