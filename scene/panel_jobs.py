"""The engine job of the panel's task (`JOB_BUILDERS`): a text, a figure, the thesis's alphabet, or a
reach to the 3D cursor or an Empty; on our rig or on a user's chain.  `training` runs it."""

from __future__ import annotations

from typing import Callable, NamedTuple, Sequence

import numpy as np
from mathutils import Vector

from ..armature_rl.common.errors import ArmatureRLError
from ..armature_rl.drawing.figures import THESIS_FIGURES, load_figure
from ..armature_rl.drawing.job import LearningJob, reach_task
from ..armature_rl.drawing.tasks import Task
from ..armature_rl.core.params import LearningParams
from ..armature_rl.core.rig import Rig
from ..armature_rl.limbs.two_limbs import CorridorReachJob, reach_params
from ..armature_rl.core.world import GridWorld
from ..armature_rl.writing.sketch import plan_sketch
from ..armature_rl.writing.text_job import WritingJob, plan_text
from .chain import chain_pose
from .presets import preset_folders
from .rig import current_pose, require_rig, thesis_point
from .sketch import object_strokes, strokes_in_frame, strokes_in_thesis
from .two_arms import to_task, world_from_task
from .user_chain import place_on_chain


class PanelTask(NamedTuple):
    """What a job of the panel's task is built from: the context, the rig's object, the rig on the
    learning's grid, its world, the learning settings and the user's preset folders."""

    context: object
    obj: object
    rig: Rig
    world: GridWorld
    params: LearningParams
    extra: list


class BuiltJob(NamedTuple):
    """The engine job of the panel's task, the rig it learns on, and the names its records get (a
    reach is named after its goal; figures keep their own)."""

    job: LearningJob
    rig: Rig
    names: list


def build_job(context) -> BuiltJob:
    """The engine job of the panel's task and settings (`JOB_BUILDERS`); raises ArmatureRLError."""
    scene = context.scene
    props = scene.armrl
    obj, rig = require_rig(scene)
    params, extra = props.learning_params(), preset_folders()
    if props.task in REACH_GOALS:  # a reach learns as the clap's limbs do (`two_limbs.reach_params`)
        params = reach_params(params, extra)
    if params.grid_step is not None:  # the same arm, learned on the preset's grid
        rig = rig.with_step(params.grid_step)
    return JOB_BUILDERS[props.task](PanelTask(context, obj, rig, GridWorld(rig), params, extra))


def _text_job(task: PanelTask) -> BuiltJob:
    """A text: its layout refused before any work where it is out of reach."""
    props = task.context.scene.armrl
    options = props.text_options()
    layout = plan_text(task.rig, props.text.replace("\\n", "\n"), options)
    job = WritingJob(task.world, layout, task.params, int(props.seed), options.lift, options=options.to_dict())
    return BuiltJob(job, task.rig, [])


def _sketch_job(task: PanelTask) -> BuiltJob:
    """The chosen object's strokes, in the rig's frame (a chain's task frame), drawn as a text is written."""
    props = task.context.scene.armrl
    obj = props.sketch_object
    if obj is None:
        raise ArmatureRLError("choose the Curve, Text or Grease Pencil object to draw (Object in the Task panel)")
    task.context.view_layer.update()  # a just moved object's matrix is stale until then
    strokes = object_strokes(obj, task.context.scene)
    if task.rig.chain is not None:
        strokes = strokes_in_frame(strokes, np.linalg.inv(world_from_task(task.obj, task.rig)))
    else:
        strokes = strokes_in_thesis(strokes, task.rig, task.obj.matrix_world)
    options = props.sketch_options()
    layout = plan_sketch(task.rig, obj.name, strokes, options)
    job = WritingJob(task.world, layout, task.params, int(props.seed), options.lift, options=options.to_dict())
    return BuiltJob(job, task.rig, [])


def _figures_job(task: PanelTask, names: Sequence[str]) -> BuiltJob:
    """The figures ``names``; on a user's chain each centred on its board at the largest reachable size."""
    figures = [load_figure(name, task.extra) for name in names]
    if task.rig.chain is not None:
        figures = place_on_chain(task.obj, task.world, figures, task.params, task.extra)
    job = LearningJob(task.world, [Task(figure) for figure in figures], task.params,
                      seed=int(task.context.scene.armrl.seed))
    return BuiltJob(job, task.rig, [])


def _figure_job(task: PanelTask) -> BuiltJob:
    figure = task.context.scene.armrl.figure
    if figure == 'NONE':
        raise ArmatureRLError("no figure preset found (presets/figures is empty)")
    return _figures_job(task, [figure])


def _alphabet_job(task: PanelTask) -> BuiltJob:
    """The thesis's seven figures in its order, as on the command line."""
    return _figures_job(task, THESIS_FIGURES)


def _cursor_goal(context) -> tuple[Vector, str]:
    return context.scene.cursor.location.copy(), "reach_cursor"


def _empty_goal(context) -> tuple[Vector, str]:
    target = context.scene.armrl.target
    if target is None:
        raise ArmatureRLError("choose the Empty to reach (Target in the Task panel)")
    try:
        context.view_layer.update()  # a just moved Empty's matrix is stale until then
        return target.matrix_world.translation.copy(), f"reach_{target.name}"
    except ReferenceError:
        raise ArmatureRLError("the target Empty was deleted: choose another") from None


# Where a reach task's goal is in the scene (world space, metres), and the name its record gets.
REACH_GOALS: dict[str, Callable[[object], tuple[Vector, str]]] = {'CURSOR': _cursor_goal, 'EMPTY': _empty_goal}


def _reach_job(task: PanelTask) -> BuiltJob:
    """A reach from the rig's pose now to the task's goal: on a user's chain in its corridor (as the
    clap's arms), on our rig directly (sec. 5.3)."""
    obj, rig, context = task.obj, task.rig, task.context
    goal_world, name = REACH_GOALS[context.scene.armrl.task](context)
    seed = int(context.scene.armrl.seed)
    shown = ", ".join(f"{c:.2f}" for c in goal_world)
    if rig.chain is not None:
        try:
            job = CorridorReachJob(task.world, chain_pose(obj, rig), to_task(obj, rig, goal_world), task.params, seed)
        except ArmatureRLError as error:
            raise ArmatureRLError(f"the goal at ({shown}) m: {error}") from None
        return BuiltJob(job, rig, [name])
    goal = thesis_point(obj, rig, goal_world)
    try:
        job = LearningJob(task.world, [reach_task(task.world, current_pose(obj, rig), goal)], task.params, seed=seed)
    except ArmatureRLError:
        # The engine speaks in thesis units and axes; a user placed the goal in the scene.
        away = float(np.linalg.norm(goal)) * rig.unit
        raise ArmatureRLError(f"the goal at ({shown}) m is out of the arm's reach: it is {away:.2f} m from "
                              f"the shoulder, and the hand reaches {rig.reach * rig.unit:.2f} m at most "
                              f"(and less where the joints' ranges end)") from None
    return BuiltJob(job, rig, [name])


# The job of each of the panel's tasks.
JOB_BUILDERS: dict[str, Callable[[PanelTask], BuiltJob]] = {
    'TEXT': _text_job, 'SKETCH': _sketch_job, 'FIGURE': _figure_job, 'ALPHABET': _alphabet_job, 'CURSOR': _reach_job, 'EMPTY': _reach_job}
