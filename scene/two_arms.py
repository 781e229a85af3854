"""Two arms of one character on one timeline: where their hands meet, and the bake of both.

Each arm is a bone chain of the user's armature read as a rig (`chain.read_chain`), learning its own
task; each bakes onto its own bones on its own NLA track (`bake.track_name`), so the two play
together.  A clap's point is in front of the chest: between the two chains' first bones, moved
forward by `FORWARD` and down by `DOWN` of the arms' mean length (the task frame's z is the
character's front, its y up: `chain._task_frame`).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Sequence

import numpy as np

from ..armature_rl.rig import Rig
from .bake import bake
from .chain import evaluated_end
from .convention import scene_of, update
from .timeline import BakeOptions

FORWARD = 0.35  # of the arms' mean length, in front of the shoulders
DOWN = 0.25  # of the arms' mean length, below them


def world_from_task(obj, rig: Rig) -> np.ndarray:
    """The 4x4 matrix from a chain rig's task frame to world space."""
    return np.array(obj.matrix_world) @ np.asarray(rig.chain.frame, dtype=float)


def to_task(obj, rig: Rig, point) -> np.ndarray:
    """A world point in the rig's task frame."""
    return (np.linalg.inv(world_from_task(obj, rig)) @ np.append(np.asarray(point, dtype=float), 1.0))[:3]


def to_world(obj, rig: Rig, point) -> np.ndarray:
    return (world_from_task(obj, rig) @ np.append(np.asarray(point, dtype=float), 1.0))[:3]


def metres_per_unit(obj, rig: Rig) -> float:
    """World metres per task unit of a chain rig."""
    return float(np.linalg.norm(world_from_task(obj, rig)[:3, 0]))


def clap_point(obj, rigs: Sequence[Rig]) -> np.ndarray:
    """The default meeting point of the hands in world space (see the module)."""
    origins = [to_world(obj, rig, (0.0, 0.0, 0.0)) for rig in rigs]
    frames = [world_from_task(obj, rig) for rig in rigs]
    forward = np.mean([f[:3, 2] / np.linalg.norm(f[:3, 2]) for f in frames], axis=0)
    up = np.mean([f[:3, 1] / np.linalg.norm(f[:3, 1]) for f in frames], axis=0)
    length = float(np.mean([rig.chain.length() * metres_per_unit(obj, rig) for rig in rigs]))
    return np.mean(origins, axis=0) + FORWARD * length * forward / np.linalg.norm(forward) \
        - DOWN * length * up / np.linalg.norm(up)


def start_pose(rig: Rig) -> list[float]:
    """The chain's grid pose nearest its rest (every DOF angle 0, or its nearest limit)."""
    return [float(j.minimum + j.step * round((min(max(0.0, j.minimum), j.maximum) - j.minimum) / j.step))
            for j in rig.joints]


def bake_arms(obj, arms: Sequence[tuple], options: BakeOptions) -> list:
    """Bake each (rig, record, start frame) onto ``obj`` (its own track), keys only (a reach leaves
    no chalk); the scene's range then spans them all.  What each `bake` made, in order."""
    scene = scene_of(obj)
    made = [bake(scene, obj, rig, [record], replace(options, start_frame=int(start), traces=False))
            for rig, record, start in arms]
    frames = [span for baked in made for span in baked.frames]
    scene.frame_start, scene.frame_end = min(f for f, _ in frames), max(last for _, last in frames)
    return made


def hands_at(obj, rigs: Sequence[Rig], frame: int) -> list[np.ndarray]:
    """Each chain's end effector in world space as Blender plays the file at ``frame``."""
    scene = scene_of(obj)
    scene.frame_set(int(frame))
    update(obj)
    return [to_world(obj, rig, evaluated_end(obj, rig)) for rig in rigs]
