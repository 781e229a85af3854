"""The operators (`bpy.ops.armrl.*`, operators/) in real Blender, as the panel calls them.

Everything goes through the installed copy, never through mocks.  Each
operator gathers its arguments and calls the scene library; these tests
check what the user sees: the reports, the alphabet, the scene.
"""

from __future__ import annotations

import json
import struct

import bpy
import mathutils
import numpy as np
import pytest
from _helpers import alphabet_state, create_rig, hand_at, is_training, op_error, props, traces_of_scene, train


def quarter(episodes=10, solver="qlearning", preset="tuned"):
    return train("quartercircle", solver=solver, episodes=episodes, preset=preset)


# -- polls ------------------------------------------------------------------------------
def test_poll_messages_without_rig(ext):
    assert not bpy.ops.armrl.train.poll()
    assert "Create Rig" in op_error(bpy.ops.armrl.train)
    assert "alphabet is empty" in op_error(bpy.ops.armrl.bake)
    assert "Create Rig" in op_error(bpy.ops.armrl.export_fbx, filepath="/tmp/never.fbx")
    assert "No training is running" in op_error(bpy.ops.armrl.cancel_train)
    assert "alphabet is empty" in op_error(bpy.ops.armrl.export_alphabet, filepath="/tmp/never.json")
    assert "alphabet is empty" in op_error(bpy.ops.armrl.remove_figure)


# -- create rig and train -----------------------------------------------------------------
def test_create_rig_builds_the_board_and_takes_the_preferences_frames(ext):
    preferences = bpy.context.preferences.addons[ext.module].preferences
    preferences.frames_per_action = 9
    try:
        obj = create_rig()
    finally:
        preferences.frames_per_action = 6
    assert props().frames_per_action == 9  # the first rig of a scene takes the preference
    figures = ext.engine.figures.figure_names()
    guides = sorted(o["armrl_figure"] for o in bpy.context.scene.objects if o.get("armrl_role") == "guide")
    assert guides == sorted(figures)
    assert [o for o in bpy.context.scene.objects if o.get("armrl_role") == "board"][0].parent == obj
    props().frames_per_action = 4
    assert bpy.ops.armrl.create_rig(with_board=False) == {'FINISHED'}
    assert props().armature == obj and props().frames_per_action == 4  # rebuilt, setting kept


def test_create_rig_then_train_replays_to_the_vertices(ext):
    obj = create_rig()
    assert "armrl_rig" in obj
    item = quarter(episodes=20, preset=None)
    record = ext.store.item_record(item)
    # The panel starts at `fine`: the arm's own rig, on the record's 1 degree grid.
    rig = ext.engine.records.record_rig(record, ext.rig.rig_of_object(obj))
    assert rig.step == 1.0 and record["params"]["method"] == "corridor"
    assert item.actions == record["actions"] and item.steps == len(record["actions"])
    assert item.rig_id == "arm4"
    poses, hand = ext.engine.actions.replay(rig, record["start_pose"], record["actions"])
    np.testing.assert_allclose(hand, record["hand"], atol=1e-5)
    # The hand after each segment is where the record says the vertex error is measured.
    vertices = np.asarray(record["figure"]["vertices"])
    ends = np.cumsum([0] + [len(s["actions"]) for s in record["segments"]])
    errors = np.linalg.norm(np.asarray(hand)[ends] - vertices, axis=1)
    np.testing.assert_allclose(errors[1:], record["metrics"]["vertex_errors"][1:], atol=1e-4)
    assert item.max_vertex_error == pytest.approx(record["metrics"]["max_vertex_error"], abs=1e-4)
    assert "Learned quartercircle" in props().status
    assert not is_training(ext) and props().progress == 1.0


def test_planner_reaches_every_vertex_and_retraining_replaces(ext):
    create_rig()
    quarter(episodes=5)
    item = quarter(solver="planner")
    assert len(props().alphabet) == 1
    assert item.complete and item.steps == item.optimal_steps
    assert item.max_vertex_error <= props().tolerance
    assert ext.store.item_record(item)["learned"] is False


def test_the_whole_alphabet_is_the_thesis_figures_in_order(ext):
    create_rig()
    p = props()
    assert bpy.ops.armrl.apply_preset(preset="tuned") == {'FINISHED'}
    p.task, p.solver = 'ALPHABET', 'planner'
    assert bpy.ops.armrl.train() == {'FINISHED'}
    assert tuple(item.name for item in p.alphabet) == ext.engine.figures.THESIS_FIGURES
    assert all(item.complete for item in p.alphabet)


def test_reach_cursor_and_empty_tasks(ext):
    obj = create_rig()
    rig = ext.rig.rig_of_object(obj)
    pose = [j.minimum + j.step * (j.count // 2) for j in rig.joints]
    x, y, z = rig.forward_kinematics(np.asarray([pose]))[0] * rig.unit
    goal = obj.matrix_world @ mathutils.Vector((x, -z, y))  # thesis -> armature-local -> world
    bpy.context.scene.cursor.location = goal
    p = props()
    p.task = 'CURSOR'
    p.solver = 'planner'
    assert bpy.ops.armrl.train() == {'FINISHED'}
    item = p.alphabet["reach_cursor"]
    assert item.complete and item.max_vertex_error <= p.tolerance
    np.testing.assert_allclose(ext.store.item_record(item)["figure"]["vertices"][-1],
                               ext.convention.to_thesis([tuple(obj.matrix_world.inverted() @ goal)],
                                                        rig.unit)[0], atol=1e-4)

    p.task = 'EMPTY'
    assert "choose the Empty" in op_error(bpy.ops.armrl.train)
    empty = bpy.data.objects.new("Goal", None)
    bpy.context.scene.collection.objects.link(empty)
    empty.location = goal
    p.target = empty
    assert bpy.ops.armrl.train() == {'FINISHED'}
    assert p.alphabet["reach_Goal"].complete
    assert ext.store.item_record(p.alphabet["reach_Goal"])["figure"]["vertices"] == \
        ext.store.item_record(p.alphabet["reach_cursor"])["figure"]["vertices"]
    assert [i.name for i in p.alphabet] == ["reach_cursor", "reach_Goal"]
    bpy.data.objects.remove(empty)  # the target pointer is cleared with it
    assert "choose the Empty" in op_error(bpy.ops.armrl.train)


def test_train_on_arm2_figure_is_a_message(ext):
    create_rig("arm2")
    assert props().task == 'CURSOR'  # create_rig switched the task: arm2 has no board
    props().task = 'FIGURE'
    assert "no board" in op_error(bpy.ops.armrl.train)
    assert len(props().alphabet) == 0 and not is_training(ext)


# -- the alphabet in the file and on disk ------------------------------------------------
def test_alphabet_survives_save_and_reopen(ext, tmp_path):
    create_rig()
    quarter()
    before = alphabet_state()
    path = str(tmp_path / "saved.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.read_homefile(use_empty=True)
    assert len(props().alphabet) == 0
    bpy.ops.wm.open_mainfile(filepath=path)
    assert alphabet_state() == before
    assert props().armature is not None and props().armature.type == 'ARMATURE'


def test_export_then_import_alphabet(ext, tmp_path):
    create_rig()
    quarter()
    before = alphabet_state()
    path = tmp_path / "alphabet.json"
    assert bpy.ops.armrl.export_alphabet(filepath=str(path)) == {'FINISHED'}
    document = json.loads(path.read_text())
    assert document["format"] == "armature_rl.alphabet"
    assert [r["figure"]["name"] for r in document["figures"]] == ["quartercircle"]
    assert "exists" in op_error(bpy.ops.armrl.export_alphabet, filepath=str(path))
    assert bpy.ops.armrl.export_alphabet(filepath=str(path), force=True) == {'FINISHED'}
    bpy.ops.wm.read_homefile(use_empty=True)
    assert bpy.ops.armrl.import_alphabet(filepath=str(path)) == {'FINISHED'}
    assert alphabet_state() == [(n, json.dumps(json.loads(r), ensure_ascii=False, separators=(",", ":")), *frames)
                                for n, r, *frames in before]
    assert "choose an alphabet file" in op_error(bpy.ops.armrl.import_alphabet, filepath="")


def test_bad_alphabet_files_leave_the_scene_untouched(ext, tmp_path):
    create_rig()
    quarter()
    good = tmp_path / "good.json"
    bpy.ops.armrl.export_alphabet(filepath=str(good))
    before = alphabet_state()
    text = good.read_text()
    cases = {
        "malformed.json": ("{this is not json", "not valid JSON"),
        "truncated.json": (text[: len(text) // 2], "not valid JSON"),
        "version.json": (text.replace('"version": 1', '"version": 99', 1), "unknown alphabet version"),
        "letters.json": (text.replace('"actions": "', '"actions": "Z', 1), "actions"),
    }
    for name, (content, message) in cases.items():
        bad = tmp_path / name
        bad.write_text(content)
        error = op_error(bpy.ops.armrl.import_alphabet, filepath=str(bad), replace_all=True)
        assert message in error, (name, error)
        assert "Traceback" not in error
        assert alphabet_state() == before, name
    assert "no such file" in op_error(bpy.ops.armrl.import_alphabet, filepath=str(tmp_path / "none.json"))


def test_apply_learning_preset(ext):
    p = props()
    p.alpha, p.gamma, p.episodes = 0.1, 0.2, 7
    assert bpy.ops.armrl.apply_preset(preset="thesis") == {'FINISHED'}
    assert (p.alpha, p.gamma, p.episodes, p.goal_reward, p.solver) == (0.5, 0.5, 200, 0.0, "qlearning")
    assert p.use_slack is False and p.q_init == "zero"
    assert "unknown learning preset" in op_error(bpy.ops.armrl.apply_preset, preset="nope")


def test_remove_figure(ext):
    create_rig()
    train("quartercircle")
    train("hline")
    props().alphabet_index = 0
    assert bpy.ops.armrl.remove_figure() == {'FINISHED'}
    assert [i.name for i in props().alphabet] == ["hline"] and props().alphabet_index == 0
    assert bpy.ops.armrl.remove_figure() == {'FINISHED'}
    assert len(props().alphabet) == 0


# -- bake, preview, export ------------------------------------------------------------------
def test_bake_then_preview_the_end(ext):
    obj = create_rig()
    quarter()
    props().motion, props().timing = 'LEARNED', 'FRAMES'  # the learned poses, a key per action
    actions_before = len(bpy.data.actions)
    assert bpy.ops.armrl.bake() == {'FINISHED'}
    assert len(bpy.data.actions) > actions_before
    assert obj.animation_data is not None and obj.animation_data.action is not None
    item = props().alphabet["quartercircle"]
    assert item.frame_start == 1 and item.frame_end == 1 + item.steps * props().frames_per_action
    assert bpy.ops.armrl.preview(at='END') == {'FINISHED'}
    assert bpy.context.scene.frame_current == item.frame_end
    assert bpy.ops.armrl.preview(at='START') == {'FINISHED'}
    assert bpy.context.scene.frame_current == item.frame_start


def test_the_panels_bake_settings_reach_the_keys(ext):
    obj = create_rig()
    quarter()
    p = props()
    p.motion = 'LEARNED'  # the timing, interpolation and key settings are the learned poses'
    p.timing, p.frames_per_action, p.start_frame, p.interpolation = 'FRAMES', 2, 10, 'CONSTANT'
    assert bpy.ops.armrl.bake() == {'FINISHED'}
    action = obj.animation_data.action
    assert action["armrl_frames_per_action"] == 2 and action["armrl_start_frame"] == 10
    assert action["armrl_interpolation"] == 'CONSTANT' and action["armrl_timing"] == 'FRAMES'
    item = p.alphabet["quartercircle"]
    assert (item.frame_start, item.frame_end) == (10, 10 + 2 * item.steps)
    assert bpy.context.scene.frame_current == 10
    p.timing, p.speed = 'SPEED', 20.0  # the hand's speed: a slower hand takes longer
    assert bpy.ops.armrl.bake() == {'FINISHED'}
    slow = item.frame_end
    p.speed = 40.0
    assert bpy.ops.armrl.bake() == {'FINISHED'}
    assert item.frame_start == 10 < item.frame_end < slow
    assert obj.animation_data.action["armrl_speed"] == 40.0


def test_preview_sets_the_end_pose_when_not_baked(ext):
    obj = create_rig()
    item = quarter(solver="planner")
    record = ext.store.item_record(item)
    assert bpy.ops.armrl.preview(at='END') == {'FINISHED'}
    rig = ext.rig.rig_of_object(obj)
    for joint, angle in zip(rig.joints, record["poses"][-1]):
        assert np.degrees(obj.pose.bones[joint.bone].rotation_euler[2]) == pytest.approx(angle, abs=1e-4)


def test_bake_all_figures(ext):
    create_rig()
    p = props()
    for name in ("quartercircle", "hline"):
        train(name)
    assert bpy.ops.armrl.bake(all_figures=True) == {'FINISHED'}
    first, second = p.alphabet["quartercircle"], p.alphabet["hline"]
    assert second.frame_start == first.frame_end + p.gap_frames
    assert bpy.context.scene.frame_end == second.frame_end


def test_a_figure_of_another_rig_is_refused(ext):
    create_rig()
    engine = ext.engine
    longer = engine.rig_file.load_rig("arm4", links=[80.0, 50.0])
    job = engine.job.LearningJob(engine.world.GridWorld(longer),
                                 [engine.tasks.Task(engine.figures.load_figure("quartercircle"))],
                                 engine.params.LearningParams(solver="planner"))
    job.run()
    ext.store.store_records(props(), [engine.records.figure_record(job.results[0], longer)])
    assert "learned on rig" in op_error(bpy.ops.armrl.bake)
    assert "learned on rig" in op_error(bpy.ops.armrl.preview)
    assert props().armature.animation_data is None


def test_deleted_rig_gives_a_message_not_an_exception(ext):
    obj = create_rig()
    quarter(episodes=5)
    # Deleted in the viewport: unlinked from the scene, still in bpy.data.
    bpy.context.scene.collection.objects.unlink(obj)
    for collection in list(obj.users_collection):
        collection.objects.unlink(obj)
    assert "no longer in scene" in op_error(bpy.ops.armrl.bake)
    assert "no longer in scene" in op_error(bpy.ops.armrl.train)
    # Removed from the file: the pointer is cleared.
    bpy.data.objects.remove(obj)
    assert "no Armature RL rig" in op_error(bpy.ops.armrl.bake)
    assert "Create Rig" in op_error(bpy.ops.armrl.train)


def test_deleted_board_then_bake_and_train(ext):
    create_rig()
    for obj in list(bpy.context.scene.objects):
        if obj.type != 'ARMATURE':
            bpy.data.objects.remove(obj)
    item = quarter(episodes=5)
    props().motion = 'LEARNED'
    assert bpy.ops.armrl.bake() == {'FINISHED'}
    # The bake without its board: the keys play the record (the hand at its last point), the chalk is made.
    obj, record = props().armature, json.loads(item.record_json)
    assert obj.animation_data.action["armrl_figure"] == "quartercircle" and 0 < item.frame_start < item.frame_end
    assert np.linalg.norm(hand_at(ext, bpy.context.scene, obj, item.frame_end) - record["hand"][-1]) < 1e-3
    assert traces_of_scene() == ["quartercircle"]


def test_export_fbx_writes_a_file(ext, tmp_path):
    create_rig()
    quarter(episodes=5)
    bpy.ops.armrl.bake()
    path = tmp_path / "arm.fbx"
    assert bpy.ops.armrl.export_fbx(filepath=str(path)) == {'FINISHED'}
    written = path.read_bytes()
    assert written.startswith(b"Kaydara FBX Binary") and len(written) > 1000
    assert b"forearm" in written and b"AnimationCurve" in written  # the rig's bones and the baked keys
    assert "exists" in op_error(bpy.ops.armrl.export_fbx, filepath=str(path))
    assert path.read_bytes() == written  # refused: the file kept
    path.write_bytes(b"not an FBX")
    assert bpy.ops.armrl.export_fbx(filepath=str(path), force=True) == {'FINISHED'}
    again = path.read_bytes()  # replaced by a whole FBX of the same scene
    assert again.startswith(b"Kaydara FBX Binary") and abs(len(again) - len(written)) < 0.01 * len(written)


def test_export_bvh(ext, tmp_path):
    create_rig()
    quarter(episodes=5)
    bpy.ops.armrl.bake()
    path = tmp_path / "arm.bvh"
    assert bpy.ops.armrl.export_bvh(filepath=str(path)) == {'FINISHED'}
    text = path.read_text()
    scene = bpy.context.scene
    assert text.startswith("HIERARCHY") and f"Frames: {scene.frame_end - scene.frame_start + 1}\n" in text
    assert "exists" in op_error(bpy.ops.armrl.export_bvh, filepath=str(path))
    assert path.read_text() == text  # refused: the file kept
    assert bpy.ops.armrl.export_bvh(filepath=str(path), force=True) == {'FINISHED'}


def test_save_blend_copy_and_glb(ext, tmp_path):
    create_rig()
    quarter(episodes=5)
    bpy.ops.armrl.bake()
    blend = tmp_path / "copy.blend"
    assert bpy.ops.armrl.save_blend_copy(filepath=str(blend)) == {'FINISHED'}
    assert blend.is_file() and bpy.data.filepath != str(blend)
    assert blend.read_bytes()[:7] == b"BLENDER" or blend.read_bytes()[:4] == b"\x28\xb5\x2f\xfd"  # 5.0: zstd
    assert "exists" in op_error(bpy.ops.armrl.save_blend_copy, filepath=str(blend))
    glb = tmp_path / "scene.glb"
    assert bpy.ops.armrl.export_glb(filepath=str(glb)) == {'FINISHED'}
    data = glb.read_bytes()
    assert data[:4] == b"glTF" and len(data) > 1000
    length, kind = struct.unpack_from("<II", data, 12)  # the first chunk: the JSON
    document = json.loads(data[20:20 + length])
    assert kind == 0x4E4F534A and document["animations"] and "forearm" in {n.get("name") for n in document["nodes"]}
    # The copy is the scene: opened, it has the rig, its alphabet and the baked action.
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    assert [i.name for i in props().alphabet] == ["quartercircle"]
    assert props().armature.animation_data.action["armrl_figure"] == "quartercircle"


def test_undo_bake_and_train(ext):
    """Undo works headless once a step is pushed; bpy.ops pushes one with undo=True."""
    create_rig()
    props().solver = 'planner'
    bpy.ops.ed.undo_push(message="rig")
    assert bpy.ops.armrl.train('EXEC_DEFAULT', True) == {'FINISHED'}
    assert len(props().alphabet) == 1
    actions_before = sorted(bpy.data.actions.keys())
    assert bpy.ops.armrl.bake('EXEC_DEFAULT', True) == {'FINISHED'}
    assert sorted(bpy.data.actions.keys()) != actions_before
    assert props().alphabet[0].frame_end > 0
    bpy.ops.ed.undo()  # the bake
    assert sorted(bpy.data.actions.keys()) == actions_before
    assert props().alphabet[0].frame_end == 0
    animation = props().armature.animation_data
    assert animation is None or animation.action is None
    bpy.ops.ed.undo()  # the training
    assert len(props().alphabet) == 0
    assert props().armature is not None


# -- renamed figures, stale traces ------------------------------------------------------------
def test_a_renamed_figure_bakes_under_its_new_name(ext, tmp_path):
    obj = create_rig()
    train("vline")
    train("hline")
    p = props()
    p.alphabet["hline"].name = "line"  # what double-clicking the name in the list does
    p.alphabet_index = p.alphabet.find("line")
    assert bpy.ops.armrl.bake() == {'FINISHED'}
    assert obj.animation_data.action["armrl_figure"] == "line"
    assert traces_of_scene() == ["line"]
    assert bpy.ops.armrl.bake(all_figures=True) == {'FINISHED'}
    strips = obj.animation_data.nla_tracks["Armature RL"].strips
    assert [s.action["armrl_figure"] for s in strips] == ["vline", "line"]
    assert traces_of_scene() == ["line", "vline"]
    path = tmp_path / "renamed.json"
    assert bpy.ops.armrl.export_alphabet(filepath=str(path)) == {'FINISHED'}
    assert [r["figure"]["name"] for r in json.loads(path.read_text())["figures"]] == ["vline", "line"]
    # Renamed to a name another item has: a message for the whole alphabet, nothing changed.
    p.alphabet["line"].name = "vline"
    before = (sorted(bpy.data.actions.keys()), [s.name for s in strips], traces_of_scene())
    error = op_error(bpy.ops.armrl.bake, all_figures=True)
    assert "both named 'vline'" in error and "Traceback" not in error
    assert "both named" in op_error(bpy.ops.armrl.export_alphabet, filepath=str(tmp_path / "twice.json"))
    assert (sorted(bpy.data.actions.keys()), [s.name for s in strips], traces_of_scene()) == before
    first = p.alphabet[0]
    kept = (first.frame_start, first.frame_end)
    assert bpy.ops.armrl.bake() == {'FINISHED'}  # one figure alone bakes
    item = p.alphabet[p.alphabet_index]
    action = obj.animation_data.action
    assert action["armrl_figure"] == "vline" and action["armrl_actions"] == item.actions
    # The frames are the active item's (the other 'vline' keeps its own: found by name, it took them).
    assert (first.frame_start, first.frame_end) == kept != (item.frame_start, item.frame_end)
    assert item.frame_start == bpy.context.scene.frame_current and abs(item.frame_end - action.frame_range[1]) <= 1
    bpy.context.scene.frame_set(item.frame_end)
    assert bpy.ops.armrl.preview(at='START') == {'FINISHED'}
    assert bpy.context.scene.frame_current == item.frame_start


def test_the_panel_bake_removes_stale_traces(ext):
    create_rig()
    for name in ("semicircle", "hline", "vline"):
        train(name)
    p = props()
    assert bpy.ops.armrl.bake(all_figures=True) == {'FINISHED'}
    assert traces_of_scene() == ["hline", "semicircle", "vline"]
    p.alphabet_index = p.alphabet.find("semicircle")
    assert bpy.ops.armrl.remove_figure() == {'FINISHED'}
    assert bpy.ops.armrl.bake(all_figures=True) == {'FINISHED'}
    assert traces_of_scene() == ["hline", "vline"]
    p.alphabet_index = p.alphabet.find("vline")
    assert bpy.ops.armrl.bake() == {'FINISHED'}  # one figure: the others' traces go too
    assert traces_of_scene() == ["vline"]
    p.build_traces = False  # a trace of the old timing would not match: none is left
    assert bpy.ops.armrl.bake(all_figures=True) == {'FINISHED'}
    assert traces_of_scene() == []


def test_an_unreachable_goal_is_told_in_the_scenes_own_units(ext):
    create_rig()
    bpy.context.scene.cursor.location = (5.0, 5.0, 5.0)
    p = props()
    p.task = 'CURSOR'
    message = op_error(bpy.ops.armrl.train)
    assert "(5.00, 5.00, 5.00) m" in message and "out of the arm's reach" in message
    assert "1000" not in message  # not thesis units with the axes swapped
    assert len(p.alphabet) == 0
