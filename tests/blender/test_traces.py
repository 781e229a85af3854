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
    baked = ext.bake_records(scene, obj, rig, records, ext.engine.timeline.BakeOptions(**options))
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
    laid = ext.lay_out(rig, figures, ext.engine.timeline.BakeOptions(),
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
    laid = ext.lay_out(rig, [hline], ext.engine.timeline.BakeOptions(interpolation=interpolation))[0]
    curves = fcurves_of(obj.animation_data.action)
    frames, hand = ext.traces.sample_tip(laid, curves, samples_per_frame=4)
    worst = 0.0
    for index in range(0, len(frames), 7):
        frame = frames[index]
        scene.frame_set(int(np.floor(frame)), subframe=float(frame - np.floor(frame)))
        worst = max(worst, float(np.linalg.norm(ext.rig.evaluated_hand(obj) - hand[index])))
    assert worst < 1e-3, f"{interpolation}: the sampled tip is {worst:.2e} from Blender's"
