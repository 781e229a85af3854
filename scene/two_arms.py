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
from mathutils import Vector

from ..armature_rl.core.rig import Rig
from .bake import bake, set_frame_range
from .chain_posing import evaluated_end
from .convention import scene_of, update
from ..armature_rl.motion.timeline import BakeOptions, LaidFigure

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


def point_problem(obj, rigs: Sequence[Rig], point) -> str | None:
    """Why the hands cannot meet at world ``point``, or None: behind the chest's plane (the plane
    through the chains' first heads, facing the character's front: the task frames' z)."""
    point = np.asarray(point, dtype=float)
    centre = np.mean([to_world(obj, rig, (0.0, 0.0, 0.0)) for rig in rigs], axis=0)
    forward = np.mean([f[:3, 2] / np.linalg.norm(f[:3, 2]) for f in (world_from_task(obj, r) for r in rigs)], axis=0)
    ahead = float((point - centre) @ (forward / np.linalg.norm(forward)))
    if ahead < 0:
        return (f"is {-ahead * 100:.1f} cm behind the chest's plane (through the shoulders, facing the "
                f"character's front): the hands cannot meet behind the back")
    return None


def inside_body(obj, point) -> str | None:
    """Which body mesh's world bounds hold ``point`` and how deep (a warning: a box is larger than the
    body, its feet or belly may reach in front of the chest), or None."""
    point = np.asarray(point, dtype=float)
    for body in bodies_of(obj):
        corners = np.array([tuple(body.matrix_world @ Vector(c)) for c in body.bound_box])
        low, high = corners.min(axis=0), corners.max(axis=0)
        if np.all(point > low) and np.all(point < high):
            depth = float(min((point - low).min(), (high - point).min()))
            return f"is inside the bounds of the body {body.name!r}, {depth * 100:.1f} cm from their nearest face"
    return None


def bodies_of(obj) -> list:
    """The meshes the armature ``obj`` deforms (an Armature modifier on them names it)."""
    return [o for o in scene_of(obj).objects if o.type == 'MESH'
            and any(m.type == 'ARMATURE' and m.object == obj for m in o.modifiers)]


def start_pose(rig: Rig) -> list[float]:
    """The chain's grid pose nearest its rest (every DOF angle 0, or its nearest limit)."""
    return [float(j.minimum + j.step * round((min(max(0.0, j.minimum), j.maximum) - j.minimum) / j.step))
            for j in rig.joints]


def bake_arms(obj, arms: Sequence[LaidFigure], options: BakeOptions) -> list:
    """Bake each arm's laid figure (its chain's rig, its reach, the frame it starts at) onto ``obj``
    (its own track), keys only (a reach leaves no chalk); the scene's range then spans them all.
    What each `bake` made, in order."""
    scene = scene_of(obj)
    made = [bake(scene, obj, [arm], replace(options, traces=False)) for arm in arms]
    frames = [span for baked in made for span in baked.frames]
    set_frame_range(scene, min(f for f, _ in frames), max(last for _, last in frames))
    return made


def hands_at(obj, rigs: Sequence[Rig], frame: int) -> list[np.ndarray]:
    """Each chain's end effector in world space as Blender plays the file at ``frame``."""
    scene = scene_of(obj)
    scene.frame_set(int(frame))
    update(obj)
    return [to_world(obj, rig, evaluated_end(obj, rig)) for rig in rigs]
