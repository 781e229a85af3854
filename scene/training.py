"""Training sessions: the engine's `LearningJob` run for a scene, in time slices or to the end.

A session writes nothing to the scene but its progress and status until it
finishes; then its records are stored in the scene's alphabet.  Cancelling
leaves the alphabet as it was.  The Train operator's `modal()` only forwards
to `modal_outcome`, so tests drive a session without a window.
"""

from __future__ import annotations

import bpy

from ..armature_rl.common.errors import ArmatureRLError
from ..armature_rl.drawing.job import LearningJob
from ..armature_rl.files.records import FigureRecord, figure_record
from ..armature_rl.writing.text_record import writing_record
from ..armature_rl.writing.text_job import WritingJob
from .panel_jobs import build_job
from .store import store_records, summary_text

TIMER_SECONDS = 0.05
SLICE_SECONDS = 0.03


class TrainingSession:
    """One running job, its scene (by pointer) and the names its records get."""

    def __init__(self, scene, job: LearningJob, rig, names: list):
        self.scene_pointer = scene.as_pointer()
        self.job = job
        self.rig = rig
        self.names = names
        self.cancel_requested = False
        self.timer = None
        self.window_manager = None
        self.timer_seen = 0.0  # the timer's time_duration at its last tick we stepped on
        self.stored: list = []

    def scene(self) -> bpy.types.Scene | None:
        for scene in bpy.data.scenes:
            if scene.as_pointer() == self.scene_pointer:
                return scene
        return None


# Running sessions by scene pointer: at most one per scene.
_SESSIONS: dict = {}


def session_of(scene: bpy.types.Scene | None) -> TrainingSession | None:
    """The training running in ``scene``, if any."""
    return _SESSIONS.get(scene.as_pointer()) if scene is not None else None


def is_running(session: TrainingSession) -> bool:
    """True while ``session`` is the registered one of its scene, even when the scene is gone
    (a file was loaded: the scene's pointer then finds no scene)."""
    return _SESSIONS.get(session.scene_pointer) is session


def records_of(session: TrainingSession) -> list:
    if isinstance(session.job, WritingJob):
        return [writing_record(session.job.result)] if session.job.result is not None else []
    records = []
    for k, result in enumerate(session.job.results):
        record = figure_record(result, session.rig)
        if k < len(session.names):  # a reach is named after its goal
            record = FigureRecord(record).renamed(session.names[k]).data
        records.append(record)
    return records


def status_text(session: TrainingSession) -> str:
    job = session.job
    left = job.remaining_seconds()
    return (f"Learning {job.current_figure or '...'}: segment "
            f"{min(job.done_segments + 1, job.total_segments)}/{job.total_segments}, "
            f"{job.progress * 100:.0f}%" + (f", about {left:.0f} s left" if left is not None else "")
            + "  (Esc cancels)")


def start_session(context) -> TrainingSession:
    """Build the job and mark the scene as training; raises ArmatureRLError."""
    scene = context.scene
    if session_of(scene) is not None:
        raise ArmatureRLError("a training is already running in this scene")
    job, rig, names = build_job(context)
    session = TrainingSession(scene, job, rig, names)
    _SESSIONS[session.scene_pointer] = session
    props = scene.armrl
    props.progress = 0.0
    props.status = status_text(session)
    return session


def end_session(session: TrainingSession, status: str, progress: float) -> None:
    """Forget the session and its timer; set the final status."""
    if session.timer is not None and session.window_manager is not None:
        try:
            session.window_manager.event_timer_remove(session.timer)
        except (ReferenceError, RuntimeError):
            pass
    session.timer = None
    if is_running(session):  # a session of a newer scene at a reused pointer is not ours to drop
        del _SESSIONS[session.scene_pointer]
    scene = session.scene()
    if scene is not None:
        props = scene.armrl
        props.progress = progress
        props.status = status


def finish_session(session: TrainingSession) -> list:
    """Store the learned records in the scene's alphabet; their names."""
    scene = session.scene()
    if scene is None:
        end_session(session, "", 0.0)
        raise ArmatureRLError("the scene being trained was deleted; nothing was stored")
    try:
        session.stored = store_records(scene.armrl, records_of(session))
    except ArmatureRLError as error:
        end_session(session, f"Failed: {error}", 0.0)
        raise
    except BaseException:  # a bug: still leave no session (the scene would stay "training")
        end_session(session, "Training failed: the alphabet was not changed", 0.0)
        raise
    end_session(session, summary_text(scene.armrl, session.stored), 1.0)
    return session.stored


def cancel_session(session: TrainingSession) -> None:
    end_session(session, "Training cancelled: the alphabet was not changed", 0.0)


def request_cancel(scene) -> bool:
    """Ask the scene's running training to stop at its next step (the Cancel button)."""
    session = session_of(scene)
    if session is None:
        return False
    session.cancel_requested = True
    return True


def step_session(session: TrainingSession, seconds: float = SLICE_SECONDS) -> str:
    """One timer tick: 'RUNNING', 'FINISHED' (records stored) or 'CANCELLED'."""
    scene = session.scene()
    if session.cancel_requested or scene is None:
        cancel_session(session)
        return 'CANCELLED'
    try:
        finished = session.job.advance(seconds)
    except BaseException as error:  # stopped half way: nothing was stored, forget the session
        reason = str(error) if isinstance(error, ArmatureRLError) else type(error).__name__
        end_session(session, f"Training failed ({reason}): the alphabet was not changed", 0.0)
        raise
    if finished:
        finish_session(session)
        return 'FINISHED'
    scene.armrl.progress = session.job.progress
    scene.armrl.status = status_text(session)
    return 'RUNNING'


def own_tick(session: TrainingSession) -> bool:
    """Whether a TIMER event now is the session's own timer firing.

    Every window timer (other add-ons', other modal operators') sends the same
    'TIMER' event type, and bpy's Event does not say which timer fired; a
    timer's ``time_duration`` grows only when that timer fires, so a tick is
    ours when it grew since the last one we stepped on.  A session without a
    window timer (scripts, tests) steps on every TIMER event.
    """
    timer = session.timer
    if timer is None:
        return True
    try:
        duration = timer.time_duration
    except ReferenceError:  # the timer was freed (a file load): nothing of ours fires
        return False
    if duration <= session.timer_seen:
        return False
    session.timer_seen = duration
    return True


def handle_event(session: TrainingSession, event_type: str) -> set:
    """What `modal()` does with one event (its type), as an operator return set."""
    if event_type == 'ESC':
        session.cancel_requested = True
    elif not session.cancel_requested and (event_type != 'TIMER' or not own_tick(session)):
        return {'PASS_THROUGH'}
    state = step_session(session)
    if state == 'RUNNING':
        return {'RUNNING_MODAL'}
    return {'FINISHED'} if state == 'FINISHED' else {'CANCELLED'}


def modal_outcome(session: TrainingSession, event_type: str) -> tuple[set, list]:
    """What `modal()` returns for one event and the reports it makes, as (result, [(level, text)])."""
    try:
        result = handle_event(session, event_type)
    except ArmatureRLError as error:
        end_session(session, f"Failed: {error}", 0.0)
        return {'CANCELLED'}, [('ERROR', str(error))]  # only the real message, no "cancelled" after it
    if result == {'FINISHED'}:
        scene = session.scene()
        return result, [('INFO', summary_text(scene.armrl, session.stored) if scene else "Finished")]
    if result == {'CANCELLED'}:
        return result, [('WARNING', "Training cancelled: the alphabet was not changed")]
    return result, []


def modal_cancelled(session: TrainingSession | None) -> None:
    """Blender ended the modal (a file was loaded, the window closed): leave no session or timer.

    After a file load the session's scene is gone, so the session is found by
    its own pointer, not through a scene.
    """
    if session is not None and is_running(session):
        cancel_session(session)


def cancel_all() -> None:
    """Stop every session (the add-on is being disabled)."""
    for session in list(_SESSIONS.values()):
        session.cancel_requested = True
        cancel_session(session)
