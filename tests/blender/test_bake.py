"""scene/bake.py, scene/timeline.py and scene/keys.py against real Blender, no mocks.

`bake` is the one way keys get onto a rig: the only figure as the active
action (``BakeOptions(active_action=True)``) or every figure as strips of
one NLA track.  It checks and replays every record before the scene changes.
"""

from __future__ import annotations

import dataclasses
import functools
import json

import bpy
import numpy as np
import pytest
from _helpers import TOL, fcurves_of, hand_at


def per_action(ext, **options):
    """Options giving every action the same frames and keeping every key (what these tests count)."""
    return ext.engine.timeline.BakeOptions(motion="LEARNED", timing="FRAMES", thinning=0.0, **options)


def arm4(ext):
    scene = bpy.context.scene
    rig = ext.engine.rig_file.load_rig("arm4")
    return scene, rig, ext.rig.build_rig(scene, rig)


def track_state(obj):
    animation = obj.animation_data
    tracks = [] if animation is None else [(t.name, [(s.name, s.action.name if s.action else None,
                                                      s.frame_start, s.frame_end) for s in t.strips])
                                           for t in animation.nla_tracks]
    active = None if animation is None or animation.action is None else animation.action.name
    return tracks, active, sorted(bpy.data.actions.keys()), sorted(o.name for o in bpy.data.objects)


def test_an_active_action_keys_every_pose(ext, records):
    scene, rig, obj = arm4(ext)
    record = records[0]
    options = per_action(ext, start_frame=5, frames_per_action=4, active_action=True, traces=False)
    baked = ext.bake_records(scene, obj, rig, [record], options)
    (action,) = baked.actions
    assert action.name == "ArmRL quartercircle" and action.use_fake_user and action["armrl_made"]
    assert action["armrl_actions"] == record["actions"] and action["armrl_frames_per_action"] == 4
    assert action["armrl_start_frame"] == 5 and action["armrl_interpolation"] == "LINEAR"
    assert obj.animation_data.action == action and len(obj.animation_data.nla_tracks) == 0
    if bpy.app.version >= (4, 4):
        assert obj.animation_data.action_slot is not None
    curves = fcurves_of(action)
    assert len(curves) == len(rig.joints)
    frames = 5 + 4 * np.arange(len(record["poses"]))
    bones = [j.bone for j in rig.joints]
    for k, curve in enumerate(sorted(curves, key=lambda c: bones.index(c.data_path.split('"')[1]))):
        assert curve.array_index == 2 and len(curve.keyframe_points) == len(record["poses"])
        assert curve.group is not None and curve.group.name == bones[k]
        keys = np.array([p.co[:] for p in curve.keyframe_points])
        np.testing.assert_allclose(keys[:, 0], frames)
        np.testing.assert_allclose(np.degrees(keys[:, 1]), np.array(record["poses"])[:, k], atol=1e-4)
    for frame, hand in zip(frames, record["hand"]):
        np.testing.assert_allclose(hand_at(ext, scene, obj, int(frame)), hand, atol=TOL)
    assert baked.frames == [(5, int(frames[-1]))] and baked.traces == []
    assert (scene.frame_start, scene.frame_end) == (5, frames[-1])


def test_rebake_replaces_ours_only(ext, records):
    scene, rig, obj = arm4(ext)
    Options = functools.partial(per_action, ext)
    user = bpy.data.actions.new("ArmRL quartercircle")
    user.use_fake_user = True
    ext.bake_records(scene, obj, rig, records[:1], Options(interpolation='CONSTANT', active_action=True))
    (second,) = ext.bake_records(scene, obj, rig, records[:1], Options(interpolation='BEZIER', active_action=True)).actions
    ours = [a for a in bpy.data.actions if a.get("armrl_figure") == "quartercircle" and a.get("armrl_role") == "action"]
    assert ours == [second] and second.name != "ArmRL quartercircle"
    assert bpy.data.actions["ArmRL quartercircle"] == user and not user.get("armrl_made")
    assert {p.interpolation for c in fcurves_of(second) for p in c.keyframe_points} == {'BEZIER'}
    with pytest.raises(ext.errors.ArmatureRLError, match="interpolation = 'SMOOTH' is out of range"):
        ext.bake_records(scene, obj, rig, records[:1], Options(interpolation='SMOOTH', active_action=True))
    with pytest.raises(ext.errors.ArmatureRLError, match="one figure, got 2"):
        ext.bake_records(scene, obj, rig, records, Options(active_action=True))
    assert obj.animation_data.action == second


def test_figures_play_one_after_another_on_one_track(ext, records):
    scene, rig, obj = arm4(ext)
    Options = functools.partial(per_action, ext)
    ext.bake_records(scene, obj, rig, records[:1], Options(active_action=True))  # an active action the track clears
    options = Options(start_frame=1, frames_per_action=3, gap_frames=10, traces=False)
    for _ in range(2):  # re-baking replaces our track and actions
        baked = ext.bake_records(scene, obj, rig, records, options)
    ad = obj.animation_data
    assert ad.action is None
    (track,) = ad.nla_tracks
    assert track.name == "Armature RL"
    assert [s.action for s in track.strips] == baked.actions
    assert [s.name for s in track.strips] == ["ArmRL quartercircle", "ArmRL vline"]
    assert len([a for a in bpy.data.actions if a.get("armrl_role") == "action"]) == 2
    starts = [first for first, _last in baked.frames]
    assert starts[1] == 1 + 3 * (len(records[0]["poses"]) - 1) + 10
    for record, start in zip(records, starts):  # figure 2 included: its strip is not covered
        for k, hand in enumerate(record["hand"]):
            np.testing.assert_allclose(hand_at(ext, scene, obj, start + 3 * k), hand, atol=TOL)
    assert scene.frame_end == starts[1] + 3 * (len(records[1]["poses"]) - 1) == baked.frames[-1][1]


def test_the_bake_replays_the_strings_and_ignores_the_records_poses(ext, records):
    scene, rig, obj = arm4(ext)
    missing, wrong = (json.loads(json.dumps(r)) for r in records)
    del missing["poses"]
    wrong["poses"] = [wrong["poses"][0]] * len(wrong["poses"])  # contradicts its actions
    options = per_action(ext, frames_per_action=3, gap_frames=4)
    baked = ext.bake_records(scene, obj, rig, [missing, wrong], options)
    for record, (first, _last) in zip(records, baked.frames):
        for k, hand in enumerate(record["hand"]):
            np.testing.assert_allclose(hand_at(ext, scene, obj, first + 3 * k), hand, atol=TOL)
    chalk = [[p.co[:] for p in t.data.splines[0].points] for t in baked.traces]
    again = ext.bake_records(scene, obj, rig, records, options)  # the records as learned: the same chalk
    assert [[p.co[:] for p in t.data.splines[0].points] for t in again.traces] == chalk
    np.testing.assert_allclose(ext.engine.timeline.replay_record(rig, ext.engine.records.FigureRecord(wrong)), records[1]["poses"], atol=1e-9)


@pytest.mark.parametrize("flaw", ["start off the grid", "no actions", "bad digit", "same name"])
def test_a_bad_record_changes_nothing(ext, records, flaw):
    scene, rig, obj = arm4(ext)
    Options = ext.engine.timeline.BakeOptions
    ext.bake_records(scene, obj, rig, records, Options(gap_frames=4))
    before = track_state(obj), (scene.frame_start, scene.frame_end)
    bad = json.loads(json.dumps(records[1]))
    if flaw == "start off the grid":
        bad["start_pose"][0] += 1.234
    elif flaw == "no actions":
        del bad["actions"]
    elif flaw == "bad digit":
        bad["actions"] += "Z"
    else:
        bad["figure"]["name"] = records[0]["figure"]["name"]
    attempts = [([records[0], bad], Options()), ([records[0], bad], Options(traces=False)),
                ([bad, records[0]], Options()) if flaw == "same name" else ([bad], Options(active_action=True))]
    for figures, options in attempts:
        with pytest.raises(ext.errors.ArmatureRLError):
            ext.bake_records(scene, obj, rig, figures, options)
        assert (track_state(obj), (scene.frame_start, scene.frame_end)) == before, flaw


def test_a_figure_of_no_action_lasts_one_frame(ext, records):
    """Gap 0 after a figure of no action: Blender gives its strip one frame, the next starts after it."""
    scene, rig, obj = arm4(ext)
    still = json.loads(json.dumps(records[0]))
    still["figure"]["name"], still["actions"] = "still", ""
    again = json.loads(json.dumps(still))
    again["figure"]["name"] = "again"
    baked = ext.bake_records(scene, obj, rig, [still, records[1], again],
                          per_action(ext, frames_per_action=3, gap_frames=0))
    assert baked.frames[0] == (1, 2) and baked.frames[1][0] == 2 and baked.frames[2][0] == baked.frames[1][1]
    (track,) = obj.animation_data.nla_tracks
    assert [(s.frame_start, s.frame_end) for s in track.strips] == [tuple(map(float, f)) for f in baked.frames]
    np.testing.assert_allclose(hand_at(ext, scene, obj, 1), records[0]["hand"][0], atol=TOL)
    # (at frame 2 both strips touch and the first one's end shows: gap 0 means that)
    for k, hand in list(enumerate(records[1]["hand"]))[1:]:
        np.testing.assert_allclose(hand_at(ext, scene, obj, 2 + 3 * k), hand, atol=TOL)
    assert scene.frame_end == baked.frames[-1][1]


def test_a_strip_blender_refuses_is_a_message_and_leaves_the_scene(ext, records):
    scene, rig, obj = arm4(ext)
    T = ext.engine.timeline
    options = T.BakeOptions(motion="LEARNED", gap_frames=4)
    ext.bake_records(scene, obj, rig, records, options)
    before = track_state(obj)
    laid = ext.lay_out(rig, records, T.BakeOptions(motion="LEARNED", gap_frames=0))
    start = laid[0].last - 2  # the second strip would begin inside the first
    overlapping = [laid[0], dataclasses.replace(laid[1], first=start, last=start + laid[1].last - laid[1].first,
                                                frames=laid[1].frames - laid[1].first + start)]
    made = [ext.bake._make_action(obj, figure, options) for figure in overlapping]
    with pytest.raises(ext.errors.ArmatureRLError, match="nothing was changed"):
        ext.bake._bake_track(obj, overlapping, made)
    assert track_state(obj) == before


def test_the_speed_timing_follows_the_hand(ext, records):
    """Each action lasts the time the hand needs at the speed (at least a quarter frame);
    thinned keys keep every vertex's pose, and the figure ends at its last pose."""
    scene, rig, obj = arm4(ext)
    T = ext.engine.timeline
    fps = scene.render.fps / scene.render.fps_base
    options = T.BakeOptions(motion="LEARNED", timing="SPEED", speed=40.0, active_action=True, traces=False, key_tolerance=0.0)
    (laid,) = ext.lay_out(rig, records[:1], options, fps=fps)
    hand = np.asarray(records[0]["hand"])
    moves = np.linalg.norm(np.diff(hand, axis=0), axis=1) / 40.0 * fps
    np.testing.assert_allclose(np.diff(laid.frames), np.maximum(moves, T.LEAST_FRAMES_PER_ACTION), rtol=1e-6)
    assert laid.first == 1 and laid.last == int(np.ceil(laid.frames[-1] - 1e-9))
    faster = ext.lay_out(rig, records[:1], dataclasses.replace(options, speed=80.0), fps=fps)[0]
    assert faster.last < laid.last
    (action,) = ext.bake_records(scene, obj, rig, records[:1], options).actions
    assert action["armrl_timing"] == "SPEED" and action["armrl_speed"] == 40.0
    for curve in fcurves_of(action):
        keyed = {round(p.co[0], 3) for p in curve.keyframe_points}
        assert {round(float(laid.frames[v]), 3) for v in laid.vertex_poses} <= keyed
    np.testing.assert_allclose(hand_at(ext, scene, obj, laid.last), hand[-1], atol=TOL)


@pytest.fixture(scope="module")
def written_lt(addon):
    """"LT" written finely (two letters, three strokes: pen-up moves, landings and the L's corner)."""
    from conftest import Installed

    engine = Installed(addon).engine
    params = engine.params.load_params("fine")
    rig = engine.rig_file.load_rig("arm4", step=params.grid_step)
    options = engine.text_job.TextOptions()
    layout = engine.text_job.plan_text(rig, "LT", options)
    result = engine.text_job.write_text(engine.world.GridWorld(rig), layout, params, 0, options)
    return engine.text_record.writing_record(result)


def hand_at_subframe(ext, scene, obj, frame: float) -> np.ndarray:
    """The hand Blender evaluates at a fractional frame, in the thesis frame."""
    whole = int(np.floor(frame))
    scene.frame_set(whole, subframe=float(frame - whole))
    return ext.rig.evaluated_hand(obj)


@pytest.mark.parametrize("interpolation", ["LINEAR", "BEZIER"])
def test_by_default_the_timing_is_a_persons_on_the_learned_poses(ext, written_lt, interpolation):
    """HUMAN is the default; Blender plays each learned pose at the frame the human timing gives it
    (the keys are the poses, only their frames moved), rests at the landings and the corner, lasts
    about as long as the constant speed, and between keys stays on the path the poses make."""
    scene, _rig, obj = arm4(ext)
    T = ext.engine.timeline
    assert T.BakeOptions().timing == "HUMAN" and T.BAKE_SPECS[1].default == "HUMAN"
    rig = ext.engine.rig_file.load_rig("arm4", step=1.0)
    fps = scene.render.fps / scene.render.fps_base
    options = T.BakeOptions(motion="LEARNED", interpolation=interpolation, active_action=True, traces=False)
    (laid,) = ext.lay_out(rig, [written_lt], options, fps=fps)
    (speed,) = ext.lay_out(rig, [written_lt], dataclasses.replace(options, timing="SPEED"), fps=fps)
    assert abs((laid.last - laid.first) / (speed.last - speed.first) - 1) <= 0.2
    landings = np.flatnonzero(np.asarray(written_lt["pen"][1:]) & ~np.asarray(written_lt["pen"][:-1])) + 1
    assert len(landings) == 2 and np.all(laid.holds[landings] > 0)  # the T's two strokes land
    assert np.count_nonzero(laid.holds) >= 3  # and the L's corner rests
    (action,) = ext.bake_records(scene, obj, rig, [written_lt], options).actions
    assert action["armrl_timing"] == "HUMAN"
    for curve in fcurves_of(action):
        points = curve.keyframe_points
        assert {p.handle_left_type for p in points} == {p.handle_right_type for p in points} == {'AUTO_CLAMPED'}
        assert len(points) < len(written_lt["poses"])  # thinned
    hands = np.asarray(written_lt["hand"])
    vertices = list(laid.vertex_poses)
    chosen = sorted({*vertices[::5], *np.flatnonzero(laid.holds).tolist(), *range(0, len(hands), 37)})
    # A rest keeps its two keys (and the first and last pose theirs); another pose's key may go while
    # the tip stays within the key tolerance (0.5) of the path and 0.25 along it of its time.
    exact = {0, len(hands) - 1, *np.flatnonzero(laid.holds).tolist()}
    for pose in chosen:
        atol = 1e-3 if pose in exact else 0.5 + 0.25
        np.testing.assert_allclose(hand_at_subframe(ext, scene, obj, laid.frames[pose]), hands[pose], atol=atol)
        if laid.holds[pose] > 0:  # resting: still there at the end of the rest
            np.testing.assert_allclose(hand_at_subframe(ext, scene, obj, laid.frames[pose] + laid.holds[pose]),
                                       hands[pose], atol=atol)
    # Between the keys Blender stays on the learned path: the joints' linear path between the poses.
    path = rig.forward_kinematics(ext.engine.chalk.interpolated_poses(np.asarray(written_lt["poses"]), 16))
    for frame in np.linspace(laid.first, laid.last, 60):
        tip = hand_at_subframe(ext, scene, obj, frame)
        assert np.linalg.norm(path - tip, axis=1).min() <= 0.5 + 0.05, frame
    # Fewer keys than the grid's staircase thinned within 0.05 degrees (Key Tolerance 0); Bezier never more
    # (two short letters with their rests: 435 against 525 linear here, HELLO WORLD's 31 against 37 a second).
    fitted = sum(len(c.keyframe_points) for c in fcurves_of(action))
    (staircase,) = ext.bake_records(scene, obj, rig, [written_lt], dataclasses.replace(options, key_tolerance=0.0)).actions
    stair = sum(len(c.keyframe_points) for c in fcurves_of(staircase))
    assert fitted <= (0.9 if interpolation == "LINEAR" else 1.0) * stair, (fitted, stair)
