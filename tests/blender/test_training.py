"""scene/training.py against real Blender: sessions step, finish, cancel and fail safely.

In background mode a modal operator never runs, so the Train operator's
modal logic is tested through the functions `modal()` forwards to
(`modal_outcome`, `handle_event`, `step_session`), with real jobs, scenes
and operators.  Whether a scene is training is `session_of(scene) is not None`.
"""

from __future__ import annotations

import bpy
import pytest
from _helpers import alphabet_state, create_rig, is_training, op_error, props, scene_state, train


class Boom(Exception):
    """Stands for a bug that breaks a training half way."""


def start_long_training(ext, task='ALPHABET', figure="quartercircle"):
    create_rig()
    p = props()
    p.task, p.figure, p.solver, p.episodes = task, figure, 'qlearning', 3000
    return ext.training.start_session(bpy.context)


def test_modal_steps_advance_and_cancel_leaves_nothing(ext):
    T = ext.training
    session = start_long_training(ext)
    p = props()
    assert [task.figure.name for task in session.job.tasks] == list(ext.engine.figures.THESIS_FIGURES)
    actions_before = set(bpy.data.actions.keys())
    assert is_training(ext) and not bpy.ops.armrl.train.poll()
    assert "A training is running" in op_error(bpy.ops.armrl.train)
    assert "A training is running" in op_error(bpy.ops.armrl.import_alphabet)
    with pytest.raises(ext.errors.ArmatureRLError, match="already running"):
        T.start_session(bpy.context)
    assert T.handle_event(session, 'MOUSEMOVE') == {'PASS_THROUGH'}
    assert T.handle_event(session, 'TIMER') == {'RUNNING_MODAL'}
    assert 0 < p.progress < 1 and "Learning" in p.status
    assert bpy.ops.armrl.cancel_train() == {'FINISHED'}  # sets the flag the modal checks
    assert T.handle_event(session, 'TIMER') == {'CANCELLED'}
    assert len(p.alphabet) == 0
    assert set(bpy.data.actions.keys()) == actions_before
    assert not is_training(ext) and p.progress == 0 and "cancelled" in p.status
    assert bpy.ops.armrl.train.poll()
    # Esc cancels too.
    session = T.start_session(bpy.context)
    assert T.handle_event(session, 'TIMER') == {'RUNNING_MODAL'}
    assert T.handle_event(session, 'ESC') == {'CANCELLED'}
    assert len(p.alphabet) == 0 and not is_training(ext)


def test_modal_steps_finish_into_the_alphabet(ext):
    T = ext.training
    create_rig()
    p = props()
    p.task, p.figure, p.episodes = 'FIGURE', "quartercircle", 50
    session = T.start_session(bpy.context)
    progress = []
    for _ in range(10_000):
        result, reports = T.modal_outcome(session, 'TIMER')
        progress.append(p.progress)
        if result != {'RUNNING_MODAL'}:
            break
    assert result == {'FINISHED'}
    assert reports == [('INFO', p.status)] and p.status.startswith("Learned quartercircle")
    assert progress == sorted(progress) and progress[-1] == 1.0
    assert [item.name for item in p.alphabet] == ["quartercircle"] == session.stored
    assert not is_training(ext)


def test_a_file_load_during_training_leaves_no_session_or_timer(ext):
    T = ext.training
    session = start_long_training(ext)
    window_manager = bpy.context.window_manager
    session.window_manager = window_manager
    session.timer = window_manager.event_timer_add(T.TIMER_SECONDS, window=bpy.context.window)
    assert T.handle_event(session, 'TIMER') == {'PASS_THROUGH'}  # still running
    bpy.ops.wm.read_homefile(use_empty=True)  # a file load; Blender then calls the modal's cancel()
    assert session.scene() is None and T.session_of(bpy.context.scene) is None
    T.modal_cancelled(session)  # what ARMRL_OT_train.cancel does
    assert session not in T._SESSIONS.values() and T._SESSIONS == {}
    assert session.timer is None
    T.modal_cancelled(session)  # twice, or with no session, is harmless
    T.modal_cancelled(None)


def test_timer_events_of_other_timers_do_not_step(ext):
    T = ext.training
    session = start_long_training(ext)
    window_manager = bpy.context.window_manager
    session.window_manager = window_manager
    session.timer = window_manager.event_timer_add(T.TIMER_SECONDS, window=bpy.context.window)
    try:
        # Headless, window timers never fire: every TIMER event is someone else's.
        for _ in range(3):
            assert T.handle_event(session, 'TIMER') == {'PASS_THROUGH'}
        assert props().progress == 0 and session.job.progress == 0
        assert T.handle_event(session, 'ESC') == {'CANCELLED'}
        assert session.timer is None and not is_training(ext)
    finally:
        T.cancel_all()


def test_a_user_error_in_the_modal_reports_only_that_error(ext, monkeypatch):
    T = ext.training
    session = start_long_training(ext, task='FIGURE')
    p = props()
    result, reports = T.modal_outcome(session, 'TIMER')
    assert result == {'RUNNING_MODAL'} and reports == []
    assert T.modal_outcome(session, 'MOUSEMOVE') == ({'PASS_THROUGH'}, [])

    def broken(seconds=0.03):
        raise ext.errors.ArmatureRLError("the rig went away")

    monkeypatch.setattr(session.job, "advance", broken)
    result, reports = T.modal_outcome(session, 'TIMER')
    assert result == {'CANCELLED'} and reports == [('ERROR', "the rig went away")]
    assert not is_training(ext) and "the rig went away" in p.status
    # Cancelled by the user: the warning, and only it.
    session = T.start_session(bpy.context)
    session.cancel_requested = True
    assert T.modal_outcome(session, 'TIMER') == (
        {'CANCELLED'}, [('WARNING', "Training cancelled: the alphabet was not changed")])


@pytest.mark.parametrize("error", [Boom("a bug"), "user"], ids=["bug", "user-error"])
def test_an_error_half_way_leaves_nothing(ext, monkeypatch, error):
    T = ext.training
    create_rig()
    kept = train("hline")
    p = props()
    p.task, p.figure, p.solver, p.episodes = 'FIGURE', "quartercircle", 'qlearning', 3000
    before = scene_state()
    session = T.start_session(bpy.context)
    assert T.handle_event(session, 'TIMER') == {'RUNNING_MODAL'}
    assert 0 < p.progress < 1
    raised = error if isinstance(error, Exception) else ext.errors.ArmatureRLError("the rig went away")

    def broken(seconds=0.03):
        raise raised

    monkeypatch.setattr(session.job, "advance", broken)
    with pytest.raises(type(raised)):
        T.handle_event(session, 'TIMER')
    assert not is_training(ext) and p.progress == 0 and "failed" in p.status
    assert scene_state() | {"alphabet": None} == before | {"alphabet": None}
    assert alphabet_state() == before["alphabet"] and p.alphabet["hline"].record_json == kept.record_json
    assert bpy.ops.armrl.train.poll()


def test_an_error_while_storing_or_in_execute_leaves_nothing(ext, monkeypatch):
    T = ext.training
    create_rig()
    train("hline")
    before = scene_state()
    p = props()
    p.figure = "quartercircle"
    # The job finishes, then turning its results into records fails.
    session = T.start_session(bpy.context)
    monkeypatch.setattr(T, "records_of", lambda session: (_ for _ in ()).throw(Boom("records")))
    with pytest.raises(Boom):
        for _ in range(10_000):
            T.step_session(session, 1.0)
    monkeypatch.undo()
    assert not is_training(ext) and "the alphabet was not changed" in p.status
    assert scene_state() == before
    # The operator's own (blocking) path: a failure half way through the run.
    job = ext.engine.job
    calls = {"n": 0}
    original = job.LearningJob.advance

    def fail_later(self, seconds=0.03):
        calls["n"] += 1
        if calls["n"] > 2:
            raise ext.errors.ArmatureRLError("stopped half way")
        return original(self, 0.0)

    monkeypatch.setattr(job.LearningJob, "advance", fail_later)
    p.solver, p.episodes = 'qlearning', 3000
    assert "stopped half way" in op_error(bpy.ops.armrl.train)
    assert calls["n"] == 3
    assert not is_training(ext)
    assert scene_state() == before


def test_rig_deleted_during_training(ext):
    T = ext.training
    obj = create_rig()
    p = props()
    p.task, p.figure, p.solver = 'FIGURE', "quartercircle", 'planner'
    session = T.start_session(bpy.context)
    bpy.data.objects.remove(obj)
    for _ in range(1000):
        state = T.step_session(session)
        if state != 'RUNNING':
            break
    assert state == 'FINISHED' and [i.name for i in p.alphabet] == ["quartercircle"]
    assert "no Armature RL rig" in op_error(bpy.ops.armrl.bake)
    assert "Create Rig" in op_error(bpy.ops.armrl.train)
    assert bpy.ops.armrl.preview.poll() is False


def test_the_scene_deleted_during_training_cancels(ext):
    T = ext.training
    obj = create_rig()
    first = bpy.context.scene
    other = bpy.data.scenes.new("Other")
    other.collection.objects.link(obj)
    other.armrl.armature = obj
    other.armrl.task, other.armrl.solver = 'FIGURE', 'planner'
    # Started in the other scene by a context override, not by switching the window's scene: removing
    # a scene the window showed a moment before crashed bpy 4.2 once in a full run (make -j2).
    with bpy.context.temp_override(scene=other):
        session = T.start_session(bpy.context)
    assert T.session_of(other) is session and T.session_of(first) is None
    bpy.data.scenes.remove(other)
    assert T.step_session(session) == 'CANCELLED' and T._SESSIONS == {}
    with pytest.raises(ext.errors.ArmatureRLError, match="deleted; nothing was stored"):
        T.finish_session(session)


def test_the_status_says_the_time_left_once_it_can_tell(ext, monkeypatch):
    create_rig()
    monkeypatch.setattr(ext.engine.job, "REMAINING_AFTER", 0.0)
    bpy.ops.armrl.apply_preset(preset="tuned")
    p = props()
    p.task, p.figure, p.episodes = 'FIGURE', "circle", 100
    session = ext.training.start_session(bpy.context)
    try:
        assert "left" not in p.status  # nothing done yet: no guess
        while session.job.progress < 0.2:
            ext.training.step_session(session, 0.02)
        assert "s left" in p.status
    finally:
        ext.training.cancel_session(session)


def test_build_job_learns_the_panels_task(ext):
    T = ext.training
    create_rig()
    p = props()
    p.task, p.figure, p.seed = 'FIGURE', "vline", 12
    job, rig, names = T.build_job(bpy.context)
    assert [t.figure.name for t in job.tasks] == ["vline"] and names == [] and job.seed == 12
    assert job.params == p.learning_params() and rig.id == "arm4"
    p.task = 'ALPHABET'
    job, _rig, _names = T.build_job(bpy.context)
    assert tuple(t.figure.name for t in job.tasks) == ext.engine.figures.THESIS_FIGURES
