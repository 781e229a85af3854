"""scene/traces.py against real Blender: chalk only where the tip touches the board, one stroke per
contact, each growing with the animation and ending where the hand is.

What touching is comes from Blender's own playback: at every whole frame of
a figure the evaluated hand is within the record's contact distance of the
board exactly when a stroke is being drawn.
"""

from __future__ import annotations

import bpy
import numpy as np
import pytest
from _helpers import fcurves_of, hand_at


def baked_arm4(ext, records, **options):
    scene = bpy.context.scene
    rig = ext.engine.rig_file.load_rig("arm4")
    obj = ext.rig.build_rig(scene, rig)
    baked = ext.bake_records(scene, obj, rig, records, ext.engine.timeline.BakeOptions(**{"motion": "LEARNED", **options}))
    return scene, rig, obj, baked


def strokes_of(figure: str) -> list:
    return sorted((o for o in bpy.data.objects if o.get("armrl_role") == "trace" and o["armrl_figure"] == figure),
                  key=lambda o: o["armrl_stroke"])


def test_strokes_are_where_the_tip_touches_the_board(ext, hline):
    scene, rig, obj, baked = baked_arm4(ext, [hline])
    contact = hline["params"]["contact"]
    strokes = strokes_of("hline")
    assert strokes and baked.traces == strokes
    assert all(s.users_collection[0].name == "Armature RL traces" and s.parent == obj for s in strokes)
    spans = [(s["armrl_first_frame"], s["armrl_last_frame"]) for s in strokes]
    assert spans == sorted(spans) and all(a <= b for a, b in spans)
    (first, last), = baked.frames
    for frame in range(first, last + 1):
        off_board = abs(hand_at(ext, scene, obj, frame)[2] - rig.board_z)
        drawing = any(a <= frame <= b for a, b in spans)
        assert (off_board <= contact + 1e-3) if drawing else (off_board > contact - 1e-3), (frame, off_board)
    for stroke in strokes:  # the chalk is where the tip really is, on the board
        points = ext.convention.to_thesis([p.co[:3] for p in stroke.data.splines[0].points], rig.unit)
        assert np.all(np.abs(points[:, 2] - rig.board_z) <= contact + 1e-3)


def test_a_stroke_grows_with_the_animation(ext, hline):
    """The reveal grows with the frames, a point at a time as they are drawn: the chalk is sampled evenly in
    time and at every key (the played path's corners), so its share is near, not exactly, the frames'."""
    scene, rig, obj, baked = baked_arm4(ext, [hline], timing="SPEED")
    stroke = max(baked.traces, key=lambda s: s["armrl_last_frame"] - s["armrl_first_frame"])
    first, last = stroke["armrl_first_frame"], stroke["armrl_last_frame"]
    assert last - first >= 2
    frames = (int(np.ceil(first)), int(round((first + last) / 2)), int(np.floor(last)))
    factors, counts = [], []
    for frame in frames:
        scene.frame_set(frame)
        evaluated = stroke.evaluated_get(bpy.context.evaluated_depsgraph_get())
        factors.append(evaluated.data.bevel_factor_end)
        mesh = evaluated.to_mesh()
        counts.append(len(mesh.vertices))
        evaluated.to_mesh_clear()
    assert factors[0] < factors[1] < factors[2]
    assert factors[0] == pytest.approx((frames[0] - first) / (last - first), abs=0.1)
    assert factors[2] == pytest.approx((frames[2] - first) / (last - first), abs=0.1)
    assert counts[0] < counts[1] < counts[2]


def revealed_tip(trace, depsgraph, unit_to_thesis):
    """Thesis point of the end of the revealed chalk: the centre of its evaluated mesh's last ring.

    A bevelled curve meshes ring after ring along the spline, so the last
    ring (2 * (bevel_resolution + 2) vertices) is where the reveal stops.
    """
    evaluated = trace.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    vertices = np.array([v.co[:] for v in mesh.vertices]).reshape(-1, 3)
    evaluated.to_mesh_clear()
    ring = 2 * (trace.data.bevel_resolution + 2)
    assert len(vertices) >= ring, "nothing of the trace is revealed"
    return unit_to_thesis(vertices[-ring:]).mean(axis=0)


def test_the_chalks_tip_follows_the_hand(ext, hline):
    """The revealed chalk ends where the hand is, every frame of a stroke (not where arc length says)."""
    scene, rig, obj, baked = baked_arm4(ext, [hline])
    worst, checked = 0.0, 0
    for stroke in baked.traces:
        first, last = stroke["armrl_first_frame"], stroke["armrl_last_frame"]
        for frame in range(int(np.floor(first)) + 1, int(np.ceil(last))):
            hand = hand_at(ext, scene, obj, frame)
            tip = revealed_tip(stroke, bpy.context.evaluated_depsgraph_get(),
                               lambda v: ext.convention.to_thesis(v, rig.unit))
            worst = max(worst, float(np.linalg.norm(tip - hand)))
            checked += 1
    assert checked >= 5
    assert worst < 1.5, f"the chalk's tip is {worst:.2f} thesis units from the hand"


def test_build_trace_replaces_its_figures_strokes_and_remove_traces_keeps_some(ext, hline, records):
    figures = [hline, records[1]]  # hline and vline both touch the board
    scene, rig, obj, baked = baked_arm4(ext, figures, traces=False)
    assert baked.traces == [] and not [o for o in bpy.data.objects if o.get("armrl_role") == "trace"]
    laid = ext.lay_out(rig, figures, ext.engine.timeline.BakeOptions(motion="LEARNED"),
                                fps=scene.render.fps / scene.render.fps_base)
    bones = [j.bone for j in rig.joints]
    curves = [sorted(fcurves_of(action), key=lambda c: bones.index(c.data_path.split('"')[1]))
              for action in baked.actions]
    collection = ext.traces.traces_collection(scene)
    assert ext.traces.traces_collection(scene) == collection  # one collection, found again by its tag
    made = [ext.traces.build_trace(scene, obj, figure, c) for figure, c in zip(laid, curves)]
    again = ext.traces.build_trace(scene, obj, laid[0], curves[0], collection)
    assert strokes_of("hline") == again and len(again) == len(made[0]) > 0
    assert strokes_of("vline") == made[1] and made[1]
    assert len([a for a in bpy.data.actions if a.get("armrl_role") == "trace_action"]) == len(again) + len(made[1])
    assert set(ext.traces.remove_traces(obj, keep=["vline"])) == {"hline"}
    assert {o["armrl_figure"] for o in bpy.data.objects if o.get("armrl_role") == "trace"} == {"vline"}
    assert {a["armrl_figure"] for a in bpy.data.actions if a.get("armrl_role") == "trace_action"} == {"vline"}
    assert set(ext.traces.remove_traces(obj)) == {"vline"}
    assert not [a for a in bpy.data.actions if a.get("armrl_role") == "trace_action"]


@pytest.mark.parametrize("interpolation", ["LINEAR", "CONSTANT", "BEZIER"])
def test_the_sampled_tip_is_blenders_playback(ext, hline, interpolation):
    """sample_tip (numpy on the keys, or Blender's evaluate for Bezier) against Blender's own
    evaluated bone tail, at whole and in-between frames, with thinned keys."""
    scene, rig, obj, _baked = baked_arm4(ext, [hline], interpolation=interpolation, active_action=True)
    laid = ext.lay_out(rig, [hline], ext.engine.timeline.BakeOptions(motion="LEARNED", interpolation=interpolation))[0]
    curves = fcurves_of(obj.animation_data.action)
    frames, hand = ext.traces.sample_tip(laid, curves, samples_per_frame=4)
    worst = 0.0
    for index in range(0, len(frames), 7):
        frame = frames[index]
        scene.frame_set(int(np.floor(frame)), subframe=float(frame - np.floor(frame)))
        worst = max(worst, float(np.linalg.norm(ext.rig.evaluated_hand(obj) - hand[index])))
    assert worst < 1e-3, f"{interpolation}: the sampled tip is {worst:.2e} from Blender's"


def off_board_by_frame(ext, scene, obj, rig, first, last) -> dict:
    return {frame: abs(hand_at(ext, scene, obj, frame)[2] - rig.board_z) for frame in range(first, last + 1)}


@pytest.mark.parametrize("contact", [0.5, 2.5])
def test_the_chalk_marks_within_the_records_own_contact_distance(ext, hline, contact):
    """A record learned with another contact distance than 1 draws where its hand is within that
    distance of the board (``params.contact``), not within the default's."""
    hline["params"]["contact"] = contact
    scene, rig, obj, baked = baked_arm4(ext, [hline])
    spans = [(s["armrl_first_frame"], s["armrl_last_frame"]) for s in strokes_of("hline")]
    (first, last), = baked.frames
    off = off_board_by_frame(ext, scene, obj, rig, first, last)
    assert any(min(contact, 1.0) + 1e-3 < o < max(contact, 1.0) - 1e-3 for o in off.values())  # it decides
    for frame, distance in off.items():
        drawing = any(a <= frame <= b for a, b in spans)
        assert (distance <= contact + 1e-3) if drawing else (distance > contact - 1e-3), (frame, distance)


def test_a_pen_up_stretch_lays_no_chalk_even_touching(ext, hline):
    """A record's pen (a written text's) lifted over some poses: no stroke covers the frames between
    them, though the hand touches the board there; without the pen one does."""
    poses = len(hline["actions"]) + 1
    scene, rig, obj, baked = baked_arm4(ext, [hline])
    laid = ext.lay_out(rig, [hline], fps=scene.render.fps / scene.render.fps_base)[0]
    lifted_from, lifted_to = poses // 3, 2 * poses // 3
    between = (laid.frames[lifted_from], laid.frames[lifted_to])

    def covering(strokes):
        return [s for s in strokes if s["armrl_first_frame"] < between[1] and s["armrl_last_frame"] > between[0]]

    assert covering(strokes_of("hline"))
    hline["pen"] = [not lifted_from <= k <= lifted_to for k in range(poses)]
    scene, rig, obj, baked = baked_arm4(ext, [hline])
    laid = ext.lay_out(rig, [hline], fps=scene.render.fps / scene.render.fps_base)[0]
    between = (laid.frames[lifted_from], laid.frames[lifted_to])
    assert strokes_of("hline") and not covering(strokes_of("hline"))


def test_each_figures_chalk_is_wiped_when_the_next_figure_starts(ext, hline, records):
    """bevel_factor_start is 0 (all shown) up to the frame before the next figure's first and 1 (gone) at
    it; without wipe the chalk stays."""
    scene, rig, obj, baked = baked_arm4(ext, [hline, records[1]])
    following = baked.frames[1][0]
    strokes = strokes_of("hline")
    assert strokes

    def start_factor(stroke, frame):
        scene.frame_set(frame)
        return stroke.evaluated_get(bpy.context.evaluated_depsgraph_get()).data.bevel_factor_start

    for stroke in strokes:
        assert start_factor(stroke, int(stroke["armrl_last_frame"])) == 0.0
        assert start_factor(stroke, following - 1) == 0.0 and start_factor(stroke, following) == 1.0
    scene, rig, obj, baked = baked_arm4(ext, [hline, records[1]], wipe=False)
    assert all(start_factor(stroke, baked.frames[1][1]) == 0.0 for stroke in strokes_of("hline"))


def test_on_a_users_chain_the_chalk_lies_on_the_boards_surface(ext, tmp_path):
    """On a user's plane seen at an angle, the chalk is laid on the surface (the tube's radius in front of
    it), not floating in front or sunk behind it, wherever the tip touched within the contact distance."""
    from .test_user_chain import chain_drawn

    obj, _record = chain_drawn(ext, tmp_path)
    board = bpy.data.objects["Board"]
    normal = (board.matrix_world.to_3x3() @ board.data.polygons[0].normal).normalized()
    origin = board.matrix_world @ board.data.vertices[0].co
    if (obj.matrix_world @ obj.pose.bones["mixamorig:LeftArm"].head - origin).dot(normal) < 0:
        normal = -normal  # toward the character: the side the chalk is on
    strokes = [o for o in bpy.data.objects if o.get("armrl_role") == "trace"]
    assert strokes
    for stroke in strokes:
        radius = stroke.data.bevel_depth * obj.matrix_world.to_scale()[0]
        for spline in stroke.data.splines:
            for point in spline.points:
                height = (stroke.matrix_world @ point.co.to_3d() - origin).dot(normal)
                assert height == pytest.approx(radius, rel=0.05), (height, radius)


def test_a_stroke_is_shown_whole_once_drawn_and_passes_the_hand_at_every_key(ext, hline):
    """After its last frame a stroke is revealed whole (bevel_factor_end 1), and its points hold the hand
    at every key inside it (the human timing's keys fall between the samples of whole frames)."""
    scene, rig, obj, baked = baked_arm4(ext, [hline])
    (first, last), = baked.frames
    curves = [c for action in baked.actions for c in fcurves_of(action)]
    keys = np.unique(np.concatenate([ext.traces.key_frames(c) for c in curves]))
    checked = 0
    for stroke in baked.traces:
        begin, end = stroke["armrl_first_frame"], stroke["armrl_last_frame"]
        scene.frame_set(int(np.ceil(end)) + 1)
        assert stroke.evaluated_get(bpy.context.evaluated_depsgraph_get()).data.bevel_factor_end == pytest.approx(1.0)
        points = ext.convention.to_thesis([p.co[:3] for p in stroke.data.splines[0].points], rig.unit)
        for key in keys[(keys > begin) & (keys < end) & (keys != np.round(keys))]:
            scene.frame_set(int(np.floor(key)), subframe=float(key - np.floor(key)))
            hand = ext.rig.evaluated_hand(obj)
            assert np.linalg.norm(points - hand, axis=1).min() < 1e-3, key
            checked += 1
    assert checked >= 3
