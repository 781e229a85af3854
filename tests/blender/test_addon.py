"""The add-on in real Blender (the bpy module): registration, operators, state.

Everything goes through the installed copy (`bpy.ops.armrl.*` and the
modules under ``bl_ext.<repo>.armature_rl``), never through mocks.  In
background mode a modal operator never runs, so the training's modal logic is
tested through the functions `modal()` forwards to (`handle_event`,
`step_session`), with real jobs, scenes and operators.
"""

import json

import addon_utils
import bpy
import mathutils
import numpy as np
import pytest


# -- helpers ------------------------------------------------------------------------
def props():
    return bpy.context.scene.armrl


def create_rig(preset="arm4"):
    props().rig_preset = preset
    assert bpy.ops.armrl.create_rig() == {'FINISHED'}
    obj = props().armature
    assert obj is not None and obj.type == 'ARMATURE'
    return obj


def train_quarter(episodes=20, solver="qlearning"):
    p = props()
    p.task = 'FIGURE'
    p.figure = "quartercircle"
    p.episodes = episodes
    p.solver = solver
    assert bpy.ops.armrl.train() == {'FINISHED'}
    return p.alphabet["quartercircle"]


def alphabet_state():
    return [(item.name, item.record_json) for item in props().alphabet]


def registered_names():
    return [name for name in dir(bpy.types) if name.startswith("ARMRL_")]


def op_error(call, **kwargs) -> str:
    with pytest.raises(RuntimeError) as info:
        call(**kwargs)
    return str(info.value)


# -- registration ---------------------------------------------------------------------
def test_disable_enable_leaves_nothing_behind(ext):
    module = ext.module
    assert hasattr(bpy.types.Scene, "armrl")
    assert "ARMRL_PT_main" in registered_names()
    assert hasattr(bpy.types, "ARMRL_OT_train")
    assert bpy.context.preferences.addons[module].preferences.frames_per_action == 6

    addon_utils.disable(module, default_set=True)
    try:
        assert not hasattr(bpy.types.Scene, "armrl")
        assert registered_names() == []
        assert module not in bpy.context.preferences.addons
    finally:
        def fail(error):
            raise error
        addon_utils.enable(module, default_set=True, handle_error=fail)

    assert hasattr(bpy.types.Scene, "armrl")
    for name in ("ARMRL_PT_main", "ARMRL_PT_rig", "ARMRL_PT_task", "ARMRL_PT_alphabet",
                 "ARMRL_PT_bake", "ARMRL_PT_export", "ARMRL_UL_alphabet", "ARMRL_MT_learning_presets",
                 "ARMRL_OT_create_rig", "ARMRL_OT_train", "ARMRL_OT_cancel_train", "ARMRL_OT_bake",
                 "ARMRL_OT_preview", "ARMRL_OT_remove_figure", "ARMRL_OT_import_alphabet",
                 "ARMRL_OT_export_alphabet", "ARMRL_OT_export_fbx", "ARMRL_OT_export_glb",
                 "ARMRL_OT_save_blend_copy", "ARMRL_OT_apply_preset"):
        assert hasattr(bpy.types, name), name
    create_rig()  # works again after the cycle


def test_every_property_has_a_tooltip_and_ranges(ext):
    scene_rna = props().bl_rna
    figure_rna = scene_rna.properties["alphabet"].fixed_type
    for group in (scene_rna, figure_rna):
        for prop in group.properties:
            if prop.identifier in {"rna_type", "name"}:
                continue
            assert prop.description, f"{group.identifier}.{prop.identifier} has no description"
    rna = scene_rna.properties
    assert 0 < rna["alpha"].hard_min and rna["alpha"].hard_max == 1
    assert rna["gamma"].hard_min == 0 and rna["gamma"].hard_max == 1
    assert rna["episodes"].hard_min == 1 and rna["tolerance"].hard_min == 0
    assert rna["solver"].enum_items["planner"].name == "Planner (exact, not learned)"
    assert props().rig_preset == "arm4" and props().figure == "quartercircle"


# -- polls ------------------------------------------------------------------------------
def test_poll_messages_without_rig(ext):
    assert not bpy.ops.armrl.train.poll()
    assert "Create Rig" in op_error(bpy.ops.armrl.train)
    assert "alphabet is empty" in op_error(bpy.ops.armrl.bake)
    assert "Create Rig" in op_error(bpy.ops.armrl.export_fbx, filepath="/tmp/never.fbx")
    assert "No training is running" in op_error(bpy.ops.armrl.cancel_train)
    assert "alphabet is empty" in op_error(bpy.ops.armrl.export_alphabet, filepath="/tmp/never.json")
    assert "alphabet is empty" in op_error(bpy.ops.armrl.remove_figure)


# -- training -----------------------------------------------------------------------------
def test_create_rig_then_train_replays_to_the_vertices(ext):
    obj = create_rig()
    assert "armrl_rig" in obj
    item = train_quarter(episodes=20)
    record = item.record()
    rig = ext.scene_ops.rig_of_object(obj)
    assert item.actions == record["actions"] and item.steps == len(record["actions"])
    assert item.rig_id == "arm4"
    poses, hand = ext.actions.replay(rig, record["start_pose"], record["actions"])
    np.testing.assert_allclose(hand, record["hand"], atol=1e-5)
    # The hand after each segment is where the record says the vertex error is measured.
    vertices = np.asarray(record["figure"]["vertices"])
    ends = np.cumsum([0] + [len(s["actions"]) for s in record["segments"]])
    errors = np.linalg.norm(np.asarray(hand)[ends] - vertices, axis=1)
    np.testing.assert_allclose(errors[1:], record["metrics"]["vertex_errors"][1:], atol=1e-4)
    assert item.max_vertex_error == pytest.approx(record["metrics"]["max_vertex_error"], abs=1e-4)
    assert "Learned quartercircle" in props().status
    assert not props().is_training and props().progress == 1.0


def test_planner_reaches_every_vertex_and_retraining_replaces(ext):
    create_rig()
    train_quarter(episodes=5)
    item = train_quarter(solver="planner")
    assert len(props().alphabet) == 1
    assert item.complete and item.steps == item.optimal_steps
    assert item.max_vertex_error <= props().tolerance
    assert item.record()["learned"] is False


def test_reach_cursor_and_empty_tasks(ext):
    obj = create_rig()
    rig = ext.scene_ops.rig_of_object(obj)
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
    np.testing.assert_allclose(item.record()["figure"]["vertices"][-1],
                               ext.scene_ops.to_thesis([tuple(obj.matrix_world.inverted() @ goal)],
                                                       rig.unit)[0], atol=1e-4)

    p.task = 'EMPTY'
    assert "choose the Empty" in op_error(bpy.ops.armrl.train)
    empty = bpy.data.objects.new("Goal", None)
    bpy.context.scene.collection.objects.link(empty)
    empty.location = goal
    p.target = empty
    assert bpy.ops.armrl.train() == {'FINISHED'}
    assert p.alphabet["reach_Goal"].complete
    assert p.alphabet["reach_Goal"].record()["figure"]["vertices"] == \
        p.alphabet["reach_cursor"].record()["figure"]["vertices"]
    assert [i.name for i in p.alphabet] == ["reach_cursor", "reach_Goal"]


def test_train_on_arm2_figure_is_a_message(ext):
    create_rig("arm2")
    assert props().task == 'CURSOR'  # create_rig switched the task: arm2 has no board
    props().task = 'FIGURE'
    assert "no board" in op_error(bpy.ops.armrl.train)
    assert len(props().alphabet) == 0 and not props().is_training


def test_modal_steps_advance_and_cancel_leaves_nothing(ext):
    train = ext.train
    create_rig()
    p = props()
    p.task = 'ALPHABET'
    p.episodes = 3000
    actions_before = set(bpy.data.actions.keys())
    session = train.start_session(bpy.context)
    assert p.is_training and not bpy.ops.armrl.train.poll()
    assert "A training is running" in op_error(bpy.ops.armrl.train)
    assert "A training is running" in op_error(bpy.ops.armrl.import_alphabet)
    assert train.handle_event(session, 'MOUSEMOVE') == {'PASS_THROUGH'}
    assert train.handle_event(session, 'TIMER') == {'RUNNING_MODAL'}
    assert 0 < p.progress < 1 and "Learning" in p.status
    assert bpy.ops.armrl.cancel_train() == {'FINISHED'}  # sets the flag the modal checks
    assert train.handle_event(session, 'TIMER') == {'CANCELLED'}
    assert len(p.alphabet) == 0
    assert set(bpy.data.actions.keys()) == actions_before
    assert not p.is_training and p.progress == 0 and "cancelled" in p.status
    assert bpy.ops.armrl.train.poll()
    # Esc cancels too.
    session = train.start_session(bpy.context)
    assert train.handle_event(session, 'TIMER') == {'RUNNING_MODAL'}
    assert train.handle_event(session, 'ESC') == {'CANCELLED'}
    assert len(p.alphabet) == 0 and train.session_of(bpy.context.scene) is None


def test_modal_steps_finish_into_the_alphabet(ext):
    train = ext.train
    create_rig()
    p = props()
    p.figure = "quartercircle"
    p.episodes = 50
    session = train.start_session(bpy.context)
    progress = []
    for _ in range(10_000):
        result = train.handle_event(session, 'TIMER')
        progress.append(p.progress)
        if result != {'RUNNING_MODAL'}:
            break
    assert result == {'FINISHED'}
    assert progress == sorted(progress) and progress[-1] == 1.0
    assert [item.name for item in p.alphabet] == ["quartercircle"]
    assert not p.is_training


# -- the alphabet in the file and on disk ------------------------------------------------
def test_alphabet_survives_save_and_reopen(ext, tmp_path):
    create_rig()
    train_quarter(episodes=10)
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
    train_quarter(episodes=10)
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
    assert alphabet_state() == [(n, json.dumps(json.loads(r), ensure_ascii=False, separators=(",", ":")))
                                for n, r in before]


def test_bad_alphabet_files_leave_the_scene_untouched(ext, tmp_path):
    create_rig()
    train_quarter(episodes=10)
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
    assert "unknown learning preset" in op_error(bpy.ops.armrl.apply_preset, preset="nope")


def test_remove_figure(ext):
    create_rig()
    train_quarter(episodes=5)
    assert bpy.ops.armrl.remove_figure() == {'FINISHED'}
    assert len(props().alphabet) == 0


# -- bake, preview, export ------------------------------------------------------------------
def test_bake_then_preview_the_end(ext):
    obj = create_rig()
    item = train_quarter(episodes=10)
    actions_before = len(bpy.data.actions)
    assert bpy.ops.armrl.bake() == {'FINISHED'}
    assert len(bpy.data.actions) > actions_before
    assert obj.animation_data is not None
    item = props().alphabet["quartercircle"]
    assert item.frame_start == 1 and item.frame_end == 1 + item.steps * props().frames_per_action
    assert bpy.ops.armrl.preview(at='END') == {'FINISHED'}
    assert bpy.context.scene.frame_current == item.frame_end


def test_preview_sets_the_end_pose_when_not_baked(ext):
    obj = create_rig()
    item = train_quarter(solver="planner")
    record = item.record()
    assert bpy.ops.armrl.preview(at='END') == {'FINISHED'}
    rig = ext.scene_ops.rig_of_object(obj)
    for joint, angle in zip(rig.joints, record["poses"][-1]):
        assert np.degrees(obj.pose.bones[joint.bone].rotation_euler[2]) == pytest.approx(angle, abs=1e-4)


def test_bake_all_figures(ext):
    create_rig()
    p = props()
    p.solver = 'planner'
    for name in ("quartercircle", "hline"):
        p.figure = name
        assert bpy.ops.armrl.train() == {'FINISHED'}
    assert bpy.ops.armrl.bake(all_figures=True) == {'FINISHED'}
    first, second = p.alphabet["quartercircle"], p.alphabet["hline"]
    assert second.frame_start == first.frame_end + p.gap_frames
    assert bpy.context.scene.frame_end == second.frame_end


def test_deleted_rig_gives_a_message_not_an_exception(ext):
    obj = create_rig()
    train_quarter(episodes=5)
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
    train_quarter(episodes=5)
    assert bpy.ops.armrl.bake() == {'FINISHED'}


def test_export_fbx_writes_a_file(ext, tmp_path):
    create_rig()
    train_quarter(episodes=5)
    bpy.ops.armrl.bake()
    path = tmp_path / "arm.fbx"
    assert bpy.ops.armrl.export_fbx(filepath=str(path)) == {'FINISHED'}
    assert path.stat().st_size > 1000
    assert "exists" in op_error(bpy.ops.armrl.export_fbx, filepath=str(path))
    assert bpy.ops.armrl.export_fbx(filepath=str(path), force=True) == {'FINISHED'}


def test_save_blend_copy_and_glb(ext, tmp_path):
    create_rig()
    train_quarter(episodes=5)
    bpy.ops.armrl.bake()
    blend = tmp_path / "copy.blend"
    assert bpy.ops.armrl.save_blend_copy(filepath=str(blend)) == {'FINISHED'}
    assert blend.is_file() and bpy.data.filepath != str(blend)
    glb = tmp_path / "scene.glb"
    assert bpy.ops.armrl.export_glb(filepath=str(glb)) == {'FINISHED'}
    assert glb.stat().st_size > 1000


def test_manifest_version_matches_the_engine(ext):
    import tomllib
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    manifest = tomllib.loads((root / "blender_manifest.toml").read_text())
    engine = __import__(f"{ext.module}.armature_rl", fromlist=["__version__"])
    assert manifest["version"] == engine.__version__
    assert manifest["id"] == "armature_rl" and manifest["blender_version_min"] == "4.2.0"


def test_undo_bake_and_train(ext):
    """Undo works headless once a step is pushed; bpy.ops pushes one with undo=True."""
    create_rig()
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


def test_user_preset_folder_is_searched_first(ext):
    from pathlib import Path

    folder = Path(bpy.utils.extension_path_user(ext.module, path="presets", create=True)) / "learning"
    folder.mkdir(exist_ok=True)
    (folder / "mine.json").write_text(json.dumps({"name": "mine", "alpha": 0.25, "gamma": 0.75}))
    try:
        assert bpy.ops.armrl.apply_preset(preset="mine") == {'FINISHED'}
        assert (props().alpha, props().gamma) == (0.25, 0.75)
    finally:
        (folder / "mine.json").unlink()


# -- renamed figures, stale traces ------------------------------------------------------------
def traces_of_scene():
    return sorted(o["armrl_figure"] for o in bpy.context.scene.objects if o.get("armrl_role") == "trace")


def train_planned(*names):
    p = props()
    p.task, p.solver = 'FIGURE', 'planner'
    for name in names:
        p.figure = name
        assert bpy.ops.armrl.train() == {'FINISHED'}


def test_a_renamed_figure_bakes_under_its_new_name(ext, tmp_path):
    obj = create_rig()
    train_planned("quartercircle", "hline")
    p = props()
    p.alphabet["hline"].name = "line"  # what double-clicking the name in the list does
    p.alphabet_index = p.alphabet.find("line")
    assert bpy.ops.armrl.bake() == {'FINISHED'}
    assert obj.animation_data.action["armrl_figure"] == "line"
    assert traces_of_scene() == ["line"]
    assert bpy.ops.armrl.bake(all_figures=True) == {'FINISHED'}
    strips = obj.animation_data.nla_tracks["Armature RL"].strips
    assert [s.action["armrl_figure"] for s in strips] == ["quartercircle", "line"]
    assert traces_of_scene() == ["line", "quartercircle"]
    path = tmp_path / "renamed.json"
    assert bpy.ops.armrl.export_alphabet(filepath=str(path)) == {'FINISHED'}
    assert [r["figure"]["name"] for r in json.loads(path.read_text())["figures"]] == ["quartercircle", "line"]
    # Renamed to a name another item has: a message for the whole alphabet, nothing changed.
    p.alphabet["line"].name = "quartercircle"
    before = (sorted(bpy.data.actions.keys()), [s.name for s in strips], traces_of_scene())
    error = op_error(bpy.ops.armrl.bake, all_figures=True)
    assert "both named 'quartercircle'" in error and "Traceback" not in error
    assert "both named" in op_error(bpy.ops.armrl.export_alphabet, filepath=str(tmp_path / "twice.json"))
    assert (sorted(bpy.data.actions.keys()), [s.name for s in strips], traces_of_scene()) == before
    assert bpy.ops.armrl.bake() == {'FINISHED'}  # one figure alone bakes
    assert bpy.ops.armrl.preview(at='START') == {'FINISHED'}


def test_the_panel_bake_removes_stale_traces(ext):
    create_rig()
    train_planned("quartercircle", "hline", "vline")
    p = props()
    assert bpy.ops.armrl.bake(all_figures=True) == {'FINISHED'}
    assert traces_of_scene() == ["hline", "quartercircle", "vline"]
    p.alphabet_index = p.alphabet.find("quartercircle")
    assert bpy.ops.armrl.remove_figure() == {'FINISHED'}
    assert bpy.ops.armrl.bake(all_figures=True) == {'FINISHED'}
    assert traces_of_scene() == ["hline", "vline"]
    p.alphabet_index = p.alphabet.find("vline")
    assert bpy.ops.armrl.bake() == {'FINISHED'}  # one figure: the others' traces go too
    assert traces_of_scene() == ["vline"]
    p.build_traces = False  # a trace of the old timing would not match: none is left
    assert bpy.ops.armrl.bake(all_figures=True) == {'FINISHED'}
    assert traces_of_scene() == []


# -- the training's modal handler --------------------------------------------------------------
def start_long_training(train):
    create_rig()
    p = props()
    p.task, p.solver, p.episodes = 'ALPHABET', 'qlearning', 3000
    return train.start_session(bpy.context)


def test_a_file_load_during_training_leaves_no_session_or_timer(ext):
    train = ext.train
    session = start_long_training(train)
    window_manager = bpy.context.window_manager
    session.window_manager = window_manager
    session.timer = window_manager.event_timer_add(train.TIMER_SECONDS, window=bpy.context.window)
    assert train.handle_event(session, 'TIMER') == {'PASS_THROUGH'}  # still running
    bpy.ops.wm.read_homefile(use_empty=True)  # a file load; Blender then calls the modal's cancel()
    assert session.scene() is None and train.session_of(bpy.context.scene) is None
    train.modal_cancelled(session)  # what ARMRL_OT_train.cancel does
    assert session not in train._SESSIONS.values() and train._SESSIONS == {}
    assert session.timer is None
    train.modal_cancelled(session)  # twice, or with no session, is harmless
    train.modal_cancelled(None)


def test_timer_events_of_other_timers_do_not_step(ext):
    train = ext.train
    session = start_long_training(train)
    window_manager = bpy.context.window_manager
    session.window_manager = window_manager
    session.timer = window_manager.event_timer_add(train.TIMER_SECONDS, window=bpy.context.window)
    try:
        # Headless, window timers never fire: every TIMER event is someone else's.
        for _ in range(3):
            assert train.handle_event(session, 'TIMER') == {'PASS_THROUGH'}
        assert props().progress == 0 and session.job.progress == 0
        assert train.handle_event(session, 'ESC') == {'CANCELLED'}
        assert session.timer is None and train.session_of(bpy.context.scene) is None
    finally:
        train.cancel_all()
