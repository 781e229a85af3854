"""operators/scene.py against real Blender (the bpy module), no mocks.

The extension is installed the way Blender does it (a custom extension
repository, `addon_utils.enable`) and the module is driven through that
installed copy.  Numbers are compared in the thesis frame.
"""

from __future__ import annotations

import importlib
import json
import struct
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _install  # noqa: E402  (sets BLENDER_USER_RESOURCES before bpy is imported)

import bpy  # noqa: E402
import numpy as np  # noqa: E402

TOL = 1e-4  # thesis units; Blender's float32 bones give about 4e-5


@pytest.fixture(scope="module")
def ext(request):
    # The conftest's session fixture disables the extension at the end (a
    # registered class makes bpy hang at exit); without it, _install's atexit does.
    try:
        prefix = request.getfixturevalue("addon")
    except pytest.FixtureLookupError:
        prefix = _install.install_extension()
    scene = importlib.import_module(prefix + ".operators.scene")
    engine = {name: importlib.import_module(f"{prefix}.armature_rl.{name}")
              for name in ("rig", "world", "alphabet", "figures", "learning", "knowledge", "errors")}
    yield scene, engine


@pytest.fixture
def S(ext):
    bpy.ops.wm.read_homefile(use_empty=True)
    return ext[0]


@pytest.fixture
def E(ext):
    return ext[1]


@pytest.fixture(scope="module")
def records(ext):
    """Two learned arm4 figures (quarter circle and vertical line), records as JSON dicts."""
    E = ext[1]
    rig = E["rig"].load_rig("arm4")
    learning = E["learning"]
    params = learning.load_params("tuned") if "tuned" in learning.params_names() else learning.LearningParams()
    figures = [E["figures"].load_figure(n) for n in ("quartercircle", "vline")]
    job = E["alphabet"].LearningJob(E["world"].GridWorld(rig), [E["alphabet"].Task(f) for f in figures],
                                    params, seed=3)
    job.run()
    return [E["knowledge"].figure_record(r, rig) for r in job.results]


def fcurves_of(action):
    """Every F-curve of an action, legacy (4.2/4.3) or layered (4.4+)."""
    if bpy.app.version < (4, 4):
        return list(action.fcurves)
    curves = []
    for layer in action.layers:
        for strip in layer.strips:
            for bag in strip.channelbags:
                curves.extend(bag.fcurves)
    return curves


def hand_at(S, scene, obj, frame):
    scene.frame_set(frame)
    return S.evaluated_hand(obj)


# ---------------------------------------------------------------------------
# rig

@pytest.mark.parametrize("rig_id", ["arm4", "arm2"])
def test_evaluated_hand_matches_forward_kinematics(S, E, rig_id):
    rig = E["rig"].load_rig(rig_id)
    obj = S.build_rig(bpy.context.scene, rig)
    assert obj.type == 'ARMATURE' and obj.name in bpy.context.scene.objects
    assert [b.name for b in obj.data.bones] == [j.bone for j in rig.joints]
    assert S.rig_of_object(obj).to_dict() == rig.to_dict()
    assert obj["armrl_unit"] == pytest.approx(rig.unit)
    rng = np.random.default_rng(7)
    poses = [[j.minimum + j.step * rng.integers(0, j.count) for j in rig.joints] for _ in range(30)]
    if rig_id == "arm4":
        # shPitch past 180: Limit Rotation must not fold these back.
        poses += [[40, 90, pitch, 30] for pitch in (180, 190, 200, 220, 240)]
    for pose in poses:
        S.set_pose(obj, rig, pose)
        expected = rig.forward_kinematics([pose])[0]
        np.testing.assert_allclose(S.evaluated_hand(obj), expected, atol=TOL, err_msg=str(pose))
    depsgraph = bpy.context.evaluated_depsgraph_get()
    np.testing.assert_allclose(S.evaluated_hand(obj, depsgraph), expected, atol=TOL)
    for bone in obj.pose.bones:
        assert bone.rotation_mode == 'XYZ' and tuple(bone.lock_rotation) == (True, True, False)
        assert any(c.type == 'LIMIT_ROTATION' for c in bone.constraints)
    body = [o for o in bpy.data.objects if o.parent == obj]
    assert {o.parent_type for o in body} == {'BONE'} and len(body) >= 3
    assert all(o.get("armrl_made") for o in body)


def test_limit_rotation_clamps_outside_the_range(S, E):
    rig = E["rig"].load_rig("arm4")
    obj = S.build_rig(bpy.context.scene, rig)
    for asked, kept in ((250, 240), (-20, 0)):
        S.set_pose(obj, rig, [0, 90, asked, 0])
        np.testing.assert_allclose(S.evaluated_hand(obj), rig.forward_kinematics([[0, 90, kept, 0]])[0],
                                   atol=TOL)


def test_rebuild_reuses_ours_and_spares_users(S, E):
    scene = bpy.context.scene
    rig = E["rig"].load_rig("arm4")
    user = bpy.data.objects.new("ArmatureRL", bpy.data.meshes.new("user mesh"))
    scene.collection.objects.link(user)
    first = S.build_rig(scene, rig)
    assert first != user and first.name != "ArmatureRL"
    count = len(bpy.data.objects)
    again = S.build_rig(scene, rig)
    assert again == first and len(bpy.data.objects) == count
    assert bpy.data.objects["ArmatureRL"] == user and user.type == 'MESH'
    with pytest.raises(E["errors"].ArmatureRLError):
        S.rig_of_object(user)
    with pytest.raises(E["errors"].ArmatureRLError):
        S.set_pose(first, rig, [0, 0])


def test_board_and_guides(S, E, records):
    scene = bpy.context.scene
    rig = E["rig"].load_rig("arm4")
    obj = S.build_rig(scene, rig)
    guides = [(r["figure"]["name"], np.array(r["figure"]["vertices"])) for r in records]
    board = S.build_board(scene, rig, obj, guides)
    S.build_board(scene, rig, obj, guides)  # again: replaced, not doubled
    boards = [o for o in bpy.data.objects if o.get("armrl_role") == "board"]
    guide_objs = [o for o in bpy.data.objects if o.get("armrl_role") == "guide"]
    assert boards == [board] and len(guide_objs) == 2
    ys = {round(v.co.y / rig.unit, 6) for v in board.data.vertices}
    assert len(ys) == 1 and -rig.board_z < ys.pop() < -rig.board_z + 5  # just behind the plane
    xs = [v.co.x / rig.unit for v in board.data.vertices]
    assert max(xs) - min(xs) >= 360 - 1e-3
    # arm2 draws in its own plane (no board_z): its board goes behind the body.
    arm2 = E["rig"].load_rig("arm2")
    flat = S.build_board(scene, arm2, S.build_rig(scene, arm2, name="Arm2"))
    assert all(v.co.y > 0 for v in flat.data.vertices) and flat != board


# ---------------------------------------------------------------------------
# baking

def test_bake_action_keys_and_hand(S, E, records):
    scene = bpy.context.scene
    rig = E["rig"].load_rig("arm4")
    obj = S.build_rig(scene, rig)
    record = records[0]
    action = S.bake_action(obj, rig, record, start_frame=5, frames_per_action=4)
    assert action.name == "ArmRL quartercircle" and action.use_fake_user and action["armrl_made"]
    assert action["armrl_actions"] == record["actions"] and action["armrl_frames_per_action"] == 4
    assert obj.animation_data.action == action
    if bpy.app.version >= (4, 4):
        assert obj.animation_data.action_slot is not None
    curves = fcurves_of(action)
    assert len(curves) == len(rig.joints)
    frames = 5 + 4 * np.arange(len(record["poses"]))
    for k, curve in enumerate(sorted(curves, key=lambda c: [j.bone for j in rig.joints].index(
            c.data_path.split('"')[1]))):
        assert curve.array_index == 2 and len(curve.keyframe_points) == len(record["poses"])
        keys = np.array([p.co[:] for p in curve.keyframe_points])
        np.testing.assert_allclose(keys[:, 0], frames)
        np.testing.assert_allclose(np.degrees(keys[:, 1]), np.array(record["poses"])[:, k], atol=1e-4)
    for frame, hand in zip(frames, record["hand"]):
        np.testing.assert_allclose(hand_at(S, scene, obj, int(frame)), hand, atol=TOL)
    assert scene.frame_end == frames[-1]


def test_rebake_replaces_ours_only(S, E, records):
    scene = bpy.context.scene
    rig = E["rig"].load_rig("arm4")
    obj = S.build_rig(scene, rig)
    user = bpy.data.actions.new("ArmRL quartercircle")
    user.use_fake_user = True
    S.bake_action(obj, rig, records[0], interpolation='CONSTANT')
    second = S.bake_action(obj, rig, records[0], interpolation='BEZIER')
    ours = [a for a in bpy.data.actions if a.get("armrl_figure") == "quartercircle"]
    assert ours == [second] and second.name != "ArmRL quartercircle"
    assert bpy.data.actions["ArmRL quartercircle"] == user and not user.get("armrl_made")
    assert {p.interpolation for c in fcurves_of(second) for p in c.keyframe_points} == {'BEZIER'}
    with pytest.raises(E["errors"].ArmatureRLError):
        S.bake_action(obj, rig, records[0], interpolation='SMOOTH')


def test_bake_alphabet_plays_each_figure_on_one_track(S, E, records):
    scene = bpy.context.scene
    rig = E["rig"].load_rig("arm4")
    obj = S.build_rig(scene, rig)
    S.bake_action(obj, rig, records[0])  # an active action the alphabet must clear
    for _ in range(2):  # re-baking replaces our track and actions
        actions = S.bake_alphabet(obj, rig, records, start_frame=1, frames_per_action=3, gap_frames=10)
    ad = obj.animation_data
    assert ad.action is None
    tracks = [t for t in ad.nla_tracks if t.name == "Armature RL"]
    assert len(tracks) == 1 and len(ad.nla_tracks) == 1
    assert [s.action for s in tracks[0].strips] == actions
    assert len([a for a in bpy.data.actions if a.get("armrl_role") == "action"]) == 2
    starts = S.alphabet_starts(records, 1, 3, 10)
    assert starts[1] == 1 + 3 * (len(records[0]["poses"]) - 1) + 10
    for record, start in zip(records, starts):  # figure 2 included: its strip is not covered
        for k, hand in enumerate(record["hand"]):
            np.testing.assert_allclose(hand_at(S, scene, obj, start + 3 * k), hand, atol=TOL)
    assert scene.frame_end == starts[1] + 3 * (len(records[1]["poses"]) - 1)


# ---------------------------------------------------------------------------
# traces

def test_trace_grows_with_the_animation(S, E, records):
    scene = bpy.context.scene
    rig = E["rig"].load_rig("arm4")
    obj = S.build_rig(scene, rig)
    S.bake_alphabet(obj, rig, records, frames_per_action=3, gap_frames=6)
    S.build_traces(scene, obj, rig, records, frames_per_action=3, gap_frames=6)
    traces = S.build_traces(scene, obj, rig, records, frames_per_action=3, gap_frames=6)
    assert len([o for o in bpy.data.objects if o.get("armrl_role") == "trace"]) == 2
    assert all(t.users_collection[0].name == "Armature RL traces" for t in traces)
    trace = traces[0]
    first, last = trace["armrl_first_frame"], trace["armrl_last_frame"]
    points = np.array([p.co[:3] for p in trace.data.splines[0].points])
    assert len(points) == last - first + 1  # one sample per frame
    on_board = S.to_thesis(points, rig.unit)
    np.testing.assert_allclose(on_board[:, 2], rig.board_z, atol=1e-3)
    np.testing.assert_allclose(on_board[-1, :2], records[0]["hand"][-1][:2], atol=1e-3)
    factors, counts = [], []
    for frame in (first, (first + last) // 2, last):
        scene.frame_set(frame)
        evaluated = trace.evaluated_get(bpy.context.evaluated_depsgraph_get())
        factors.append(evaluated.data.bevel_factor_end)
        mesh = evaluated.to_mesh()
        counts.append(len(mesh.vertices))
        evaluated.to_mesh_clear()
    assert factors[0] == pytest.approx(0) and factors[-1] == pytest.approx(1)
    assert factors[0] < factors[1] < factors[2]
    assert counts[0] < counts[1] < counts[2]


# ---------------------------------------------------------------------------
# files and render

def _scene_with_alphabet(S, E, records, guides=True):
    scene = bpy.context.scene
    rig = E["rig"].load_rig("arm4")
    obj = S.build_rig(scene, rig)
    S.build_board(scene, rig, obj, [(r["figure"]["name"], np.array(r["figure"]["vertices"]))
                                    for r in records] if guides else ())
    S.bake_alphabet(obj, rig, records, frames_per_action=3, gap_frames=6)
    S.build_traces(scene, obj, rig, records, frames_per_action=3, gap_frames=6)
    return scene, rig, obj


def test_fbx_round_trip(S, E, records, tmp_path):
    scene, rig, obj = _scene_with_alphabet(S, E, records)
    path = S.export_fbx(tmp_path / "arm.fbx", obj)
    assert path.stat().st_size > 1000
    with pytest.raises(E["errors"].ArmatureRLError, match="exists"):
        S.export_fbx(tmp_path / "arm.fbx", obj)
    with pytest.raises(E["errors"].ArmatureRLError, match="does not exist"):
        S.export_fbx(tmp_path / "missing" / "arm.fbx", obj)
    S.export_fbx(tmp_path / "arm.fbx", obj, force=True)
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.import_scene.fbx(filepath=str(path))
    armatures = [o for o in bpy.data.objects if o.type == 'ARMATURE']
    assert len(armatures) == 1
    assert {b.name for b in armatures[0].data.bones} >= {j.bone for j in rig.joints}
    for record in records:
        name = f"ArmRL {record['figure']['name']}"
        takes = [a for a in bpy.data.actions if name in a.name]
        assert takes, f"no take for {name}: {[a.name for a in bpy.data.actions]}"
        assert any(len(c.keyframe_points) >= len(record["poses"]) for c in fcurves_of(takes[0]))
    traces = [o for o in bpy.data.objects if "trace" in o.name]
    assert len(traces) == 2 and all(o.type == 'MESH' and len(o.data.vertices) > 0 for o in traces)


def test_glb_and_blend_copy(S, E, records, tmp_path):
    scene, rig, obj = _scene_with_alphabet(S, E, records, guides=False)
    glb = S.export_glb(tmp_path / "arm.glb", obj)
    assert glb.read_bytes()[:4] == b"glTF" and glb.stat().st_size > 1000
    assert scene.frame_current == 1  # put back
    blend = S.save_blend_copy(tmp_path / "copy.blend")
    S.save_blend_copy(tmp_path / "copy.blend", force=True)
    assert blend.stat().st_size > 0 and not (tmp_path / "copy.blend1").exists()
    assert bpy.data.filepath == ""  # a copy: the session file keeps its name
    with pytest.raises(E["errors"].ArmatureRLError):
        S.save_blend_copy(tmp_path / "copy.blend")


def test_render_still_reads_unmirrored(S, E, records, tmp_path):
    scene, rig, obj = _scene_with_alphabet(S, E, records[:1])
    path = S.render_still(scene, tmp_path / "still.png", width=160, height=120, samples=4)
    image = bpy.data.images.load(str(path))
    try:
        assert tuple(image.size) == (160, 120)
        pixels = np.empty(160 * 120 * 4, dtype=np.float32)
        image.pixels.foreach_get(pixels)
    finally:
        bpy.data.images.remove(image)
    rgb = pixels.reshape(120, 160, 4)[..., :3]  # rows bottom to top
    assert rgb.std() > 0.02
    # The quarter circle runs from (65, 0) to (0, 65): chalk in the upper right.
    bright = rgb.mean(axis=2) > 0.6
    assert bright.sum() > 20
    rows, cols = np.nonzero(bright)
    assert cols.mean() > 80 and rows.mean() > 60
    assert scene.camera is not None and scene.camera.get("armrl_made")


@pytest.fixture(scope="module")
def hline(ext):
    """The horizontal line on arm4, planned (exact and quick): the hand's speed along it varies."""
    E = ext[1]
    rig = E["rig"].load_rig("arm4")
    job = E["alphabet"].LearningJob(E["world"].GridWorld(rig), [E["alphabet"].Task(E["figures"].load_figure("hline"))],
                                    E["learning"].LearningParams(solver="planner"), seed=0)
    job.run()
    return E["knowledge"].figure_record(job.results[0], rig)


def revealed_tip(trace, depsgraph, unit_to_thesis):
    """Thesis (x, y) of the end of the revealed chalk: the centre of its evaluated mesh's last ring.

    A bevelled curve meshes ring after ring along the spline, so the last
    ring (2 * (bevel_resolution + 2) vertices) is where the reveal stops.
    """
    evaluated = trace.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    vertices = np.array([v.co[:] for v in mesh.vertices]).reshape(-1, 3)
    evaluated.to_mesh_clear()
    ring = 2 * (trace.data.bevel_resolution + 2)
    assert len(vertices) >= ring, "nothing of the trace is revealed"
    return unit_to_thesis(vertices[-ring:]).mean(axis=0)[:2]


def test_trace_tip_follows_the_hand(S, E, hline):
    """The revealed chalk ends where the hand is, every frame (not where arc length says)."""
    scene = bpy.context.scene
    rig = E["rig"].load_rig("arm4")
    obj = S.build_rig(scene, rig)
    S.bake_alphabet(obj, rig, [hline], frames_per_action=4, gap_frames=0)
    (trace,) = S.build_traces(scene, obj, rig, [hline], frames_per_action=4, gap_frames=0)
    first, last = trace["armrl_first_frame"], trace["armrl_last_frame"]
    worst = 0.0
    for frame in np.unique(np.linspace(first, last, 9).round().astype(int))[1:]:
        hand = hand_at(S, scene, obj, int(frame))[:2]
        tip = revealed_tip(trace, bpy.context.evaluated_depsgraph_get(), lambda v: S.to_thesis(v, rig.unit))
        worst = max(worst, float(np.linalg.norm(tip - hand)))
    assert worst < 1.5, f"the chalk's tip is {worst:.2f} thesis units from the hand"


# ---------------------------------------------------------------------------
# the bake checks everything first and replays the strings itself

def _track_state(obj):
    animation = obj.animation_data
    tracks = [] if animation is None else [(t.name, [(s.name, s.action.name if s.action else None,
                                                      s.frame_start, s.frame_end) for s in t.strips])
                                           for t in animation.nla_tracks]
    return tracks, sorted(bpy.data.actions.keys()), sorted(o.name for o in bpy.data.objects)


def test_bake_replays_the_strings_and_ignores_the_records_poses(S, E, records):
    scene = bpy.context.scene
    rig = E["rig"].load_rig("arm4")
    obj = S.build_rig(scene, rig)
    missing, wrong = (json.loads(json.dumps(r)) for r in records)
    del missing["poses"]
    wrong["poses"] = [wrong["poses"][0]] * len(wrong["poses"])  # contradicts its actions
    baked = S.bake_figures(scene, obj, rig, [missing, wrong], frames_per_action=3, gap_frames=4)
    for record, (first, _last) in zip(records, baked.frames):
        for k, hand in enumerate(record["hand"]):
            np.testing.assert_allclose(hand_at(S, scene, obj, first + 3 * k), hand, atol=TOL)
    assert [t["armrl_figure"] for t in baked.traces] == ["quartercircle", "vline"]


@pytest.mark.parametrize("flaw", ["start off the grid", "no actions", "bad digit", "same name"])
def test_a_bad_record_changes_nothing(S, E, records, flaw):
    scene = bpy.context.scene
    rig = E["rig"].load_rig("arm4")
    obj = S.build_rig(scene, rig)
    S.bake_figures(scene, obj, rig, records, frames_per_action=3, gap_frames=4)
    before = _track_state(obj), (scene.frame_start, scene.frame_end)
    bad = json.loads(json.dumps(records[1]))
    if flaw == "start off the grid":
        bad["start_pose"][0] += 1.234
    elif flaw == "no actions":
        del bad["actions"]
    elif flaw == "bad digit":
        bad["actions"] += "Z"
    else:
        bad["figure"]["name"] = records[0]["figure"]["name"]
    for bake in (lambda: S.bake_figures(scene, obj, rig, [records[0], bad]),
                 lambda: S.bake_alphabet(obj, rig, [records[0], bad]),
                 lambda: S.bake_action(obj, rig, bad) if flaw != "same name" else S.bake_alphabet(
                     obj, rig, [bad, records[0]])):
        with pytest.raises(E["errors"].ArmatureRLError):
            bake()
        assert (_track_state(obj), (scene.frame_start, scene.frame_end)) == before, flaw


def test_a_figure_of_no_action_lasts_one_frame(S, E, records):
    """Gap 0 after a figure of no action: Blender gives its strip one frame, the next starts after it."""
    scene = bpy.context.scene
    rig = E["rig"].load_rig("arm4")
    obj = S.build_rig(scene, rig)
    still = json.loads(json.dumps(records[0]))
    still["figure"]["name"], still["actions"] = "still", ""
    baked = S.bake_figures(scene, obj, rig, [still, records[1], still | {"figure": {"name": "again"}}],
                           frames_per_action=3, gap_frames=0)
    assert baked.frames[0] == (1, 2) and baked.frames[1][0] == 2 and baked.frames[2][0] == baked.frames[1][1]
    (track,) = obj.animation_data.nla_tracks
    assert [(s.frame_start, s.frame_end) for s in track.strips] == [tuple(map(float, f)) for f in baked.frames]
    np.testing.assert_allclose(hand_at(S, scene, obj, 1), records[0]["hand"][0], atol=TOL)
    # (at frame 2 both strips touch and the first one's end shows: gap 0 means that)
    for k, hand in list(enumerate(records[1]["hand"]))[1:]:
        np.testing.assert_allclose(hand_at(S, scene, obj, 2 + 3 * k), hand, atol=TOL)
    assert len(baked.traces) == 3 and scene.frame_end == baked.frames[-1][1]


def test_a_strip_blender_refuses_is_a_message_and_leaves_the_scene(S, E, records):
    scene = bpy.context.scene
    rig = E["rig"].load_rig("arm4")
    obj = S.build_rig(scene, rig)
    S.bake_alphabet(obj, rig, records, frames_per_action=3, gap_frames=4)
    before = _track_state(obj)
    laid = S.lay_out(rig, records, 1, 3, 0)
    overlapping = [laid[0], S.LaidFigure(laid[1].name, laid[1].record, laid[1].poses, laid[0].last - 2,
                                         laid[0].last + 10)]
    with pytest.raises(E["errors"].ArmatureRLError, match="nothing was changed"):
        S._bake_track(obj, rig, overlapping, 3, 'LINEAR')
    assert _track_state(obj) == before


def test_frames_past_blenders_last_are_refused(S, E, records):
    rig = E["rig"].load_rig("arm4")
    with pytest.raises(E["errors"].ArmatureRLError, match="last frame"):
        S.lay_out(rig, records, start_frame=1_048_000, frames_per_action=100)
    with pytest.raises(E["errors"].ArmatureRLError, match="start frame"):
        S.lay_out(rig, records, start_frame=-5)


# ---------------------------------------------------------------------------
# exports and lookups

def _glb_json(path):
    data = Path(path).read_bytes()
    length = struct.unpack_from("<I", data, 12)[0]
    return json.loads(data[20:20 + length])


def test_glb_is_one_animation_of_the_whole_timeline(S, E, records, tmp_path, capfd):
    scene, rig, obj = _scene_with_alphabet(S, E, records, guides=False)
    capfd.readouterr()
    S.export_glb(tmp_path / "arm.glb", obj)
    output = capfd.readouterr()
    assert "single-strip" not in output.out + output.err
    (animation,) = _glb_json(tmp_path / "arm.glb")["animations"]
    document = _glb_json(tmp_path / "arm.glb")
    ends = [document["accessors"][sampler["input"]]["max"][0] for sampler in animation["samplers"]]
    fps = scene.render.fps / scene.render.fps_base
    assert max(ends) == pytest.approx(scene.frame_end / fps, abs=1.5 / fps)  # the alphabet plays in order


def test_output_checks_are_the_engines(S, E, tmp_path):
    error = E["errors"].ArmatureRLError
    with pytest.raises(error, match="NUL"):
        S.check_output(str(tmp_path / "a\x00b.blend"))
    with pytest.raises(error, match="must end with"):
        S.check_output(tmp_path / "a.txt")
    (tmp_path / "dir.blend").mkdir()
    with pytest.raises(error, match="is a folder"):
        S.check_output(tmp_path / "dir.blend")
    with pytest.raises(error, match="does not exist"):
        S.check_output(tmp_path / "missing" / "a.blend")
    assert S.check_output(tmp_path / "new.blend") == (tmp_path / "new.blend").resolve()


def test_one_rig_finder(S, E):
    scene = bpy.context.scene
    error = E["errors"].ArmatureRLError
    with pytest.raises(error, match="holds no Armature RL rig"):
        S.find_rig_object(scene)
    first = S.build_rig(scene, E["rig"].load_rig("arm4"), name="First")
    assert S.find_rig_object(scene) == first == S.find_rig_object(None)
    second = S.build_rig(scene, E["rig"].load_rig("arm2"), name="Second")
    with pytest.raises(error, match="several rigs.*choose"):
        S.find_rig_object(None, hint="choose one")
    assert S.find_rig_object(scene, several="first") in (first, second)
    assert S.find_rig_object(None, "Second") == second
    with pytest.raises(error, match="no Armature RL rig named 'Third'"):
        S.find_rig_object(scene, "Third")
    assert S.scene_of(second) == scene
