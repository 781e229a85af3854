"""How a user's scene is seen when its chain draws: the camera, the light, the board's bounds.

A render of a user's own armature goes through the scene's camera where it has one (or the camera
the user names), with the user's lights and materials as they are.  Without a camera we place ours
behind the chain's shoulder, past its outer side and above it (as ours looks over the thesis arm's
shoulder), stepped back until the board's corners and the chain's bones and hand are in the
picture, and further past the shoulder where the user's meshes (a character's head) would hide the
drawing; without any light we add a sun from the camera's side.  The board is seen from the
shoulder's side, where the writing reads correctly (`armature_rl.writing.text_layout`: u = -x).
"""

from __future__ import annotations

import math

import bpy
import numpy as np
from bpy_extras.object_utils import world_to_camera_view
from mathutils import Vector

from ..armature_rl.common.errors import ArmatureRLError
from ..armature_rl.core.rig import Rig
from .convention import is_ours, link, mark, our_children

LENS_MM = 35.0
# From what the camera looks at toward it, in the chain's task frame (x the chain's outer side, y
# up, z toward the board): 1 behind the shoulder, and this far past it and this high, tried in turn
# until the user's meshes (a character's head) do not hide the drawing: the first clear view.
VIEWS = ((0.55, 0.45), (0.9, 0.45), (1.3, 0.6), (0.9, 1.0), (1.8, 0.8), (0.55, 1.5))
HIDDEN_AT_MOST = 0.02  # of the drawing's points, behind a mesh that is not ours
MARGIN = 0.03  # of the picture, around everything framed


def chain_board(obj):
    """The board a chain draws on: ours (a child tagged board) or the user's, named on the armature."""
    ours = our_children(obj, "board")
    if ours:
        return ours[0]
    name = obj.get("armrl_board")
    return bpy.data.objects.get(name) if isinstance(name, str) else None


def _task(rig: Rig, obj) -> np.ndarray:
    """Task from world (4x4)."""
    return np.linalg.inv(np.array(obj.matrix_world) @ np.asarray(rig.chain.frame, dtype=float))


def board_corners(board) -> list[Vector]:
    """The world corners of the board's bounding box (its evaluated mesh, or its origin alone)."""
    if board is None:
        return []
    if board.type == 'MESH' and len(board.data.vertices):
        return [board.matrix_world @ Vector(corner) for corner in board.bound_box]
    return [board.matrix_world.translation.copy()]


def board_bounds(obj, rig: Rig, board) -> tuple[float, float, float, float] | None:
    """(x0, x1, y0, y1) of the board in the chain's task frame, or None without one."""
    if board is not None and "armrl_bounds" in board:
        return tuple(float(v) for v in board["armrl_bounds"])
    corners = board_corners(board)
    if len(corners) < 2:
        return None
    task = _task(rig, obj)
    points = np.array([(task @ np.append(np.array(c), 1.0))[:2] for c in corners])
    (x0, y0), (x1, y1) = points.min(axis=0), points.max(axis=0)
    return float(x0), float(x1), float(y0), float(y1)


def chain_points(obj, rig: Rig) -> list[Vector]:
    """The chain's bone heads and its hand, in world space, as posed now."""
    bones = [obj.pose.bones[b.name] for b in rig.chain.bones]
    last = bones[-1]
    return ([obj.matrix_world @ b.head for b in bones]
            + [obj.matrix_world @ (last.matrix @ Vector(rig.chain.end))])


def framed(scene, camera, points, margin: float = MARGIN) -> bool:
    """Whether every world point is in front of ``camera`` and inside its picture by ``margin``."""
    seen = [world_to_camera_view(scene, camera, p) for p in points]
    return all(margin <= s.x <= 1 - margin and margin <= s.y <= 1 - margin and s.z > 0 for s in seen)


def hidden_share(scene, camera, points: list) -> float:
    """The share of world ``points`` that a mesh not of ours hides from ``camera`` (a ray cast from
    the camera stopping just short of each point: the user's board, which they lie on, never counts)."""
    if not points:
        return 0.0
    depsgraph = bpy.context.evaluated_depsgraph_get()
    origin = camera.matrix_world.translation
    hidden = 0
    for point in points:
        ray = point - origin
        hit, _where, _normal, _face, what, _matrix = scene.ray_cast(depsgraph, origin, ray.normalized(),
                                                                    distance=max(ray.length * 0.98, 0.0))
        hidden += bool(hit and not is_ours(what.original))
    return hidden / len(points)


def place_camera(scene, obj, rig: Rig, camera, points: list, drawing: list = ()) -> None:
    """``camera`` behind the chain's shoulder, framing every world point of ``points`` (the board's
    corners, the chain) and looking at the middle of ``drawing`` (what the chalk draws) where there
    is one, moved further past the shoulder and higher (`VIEWS`) while the user's meshes hide more
    than `HIDDEN_AT_MOST` of the drawing; the clearest view if none is clear."""
    drawing = list(drawing)
    target = sum(drawing, Vector()) / len(drawing) if drawing else None
    best = None
    for outer, up in VIEWS:
        _frame_from(scene, obj, rig, camera, points, outer, up, target)
        hidden = hidden_share(scene, camera, drawing)
        if best is None or hidden < best[0]:
            best = (hidden, outer, up)
        if hidden <= HIDDEN_AT_MOST:
            return
    _frame_from(scene, obj, rig, camera, points, best[1], best[2], target)


def _frame_from(scene, obj, rig: Rig, camera, points: list, outer: float, up: float, target=None) -> None:
    world_from_task = np.array(obj.matrix_world) @ np.asarray(rig.chain.frame, dtype=float)
    axes = [Vector(world_from_task[:3, k]).normalized() for k in range(3)]
    every = list(points)
    shoulder = obj.matrix_world @ obj.pose.bones[rig.chain.bones[0].name].head
    # The chain's outer side: away from the middle of the armature's bones along the task's x.
    middle = obj.matrix_world @ (sum((b.head_local for b in obj.data.bones), Vector()) / max(len(obj.data.bones), 1))
    side = 1.0 if (shoulder - middle).dot(axes[0]) >= 0 else -1.0
    direction = (side * outer * axes[0] + up * axes[1] - axes[2]).normalized()
    target = sum(every, Vector()) / len(every) if target is None else target
    span = max((p - target).length for p in every) * 2 + 1e-3
    camera.data.type = 'PERSP'
    camera.data.lens = LENS_MM
    camera.data.sensor_fit = 'AUTO'
    field = 2 * math.atan(camera.data.sensor_width / (2 * LENS_MM))
    # From near, stepped back until everything is in the picture: the tightest framing on the grid.
    distance = 0.2 * span / math.tan(field / 2)
    camera.rotation_mode = 'QUATERNION'
    for _ in range(80):
        camera.location = target + direction * distance
        camera.rotation_quaternion = (target - camera.location).to_track_quat('-Z', 'Y')
        bpy.context.view_layer.update()
        if framed(scene, camera, every):
            break
        distance *= 1.04
    camera.data.clip_start = min(0.01, distance / 100)
    camera.data.clip_end = (distance + span) * 4


def drawing_points(obj) -> list[Vector]:
    """World points along what the chain draws: its guides on the board (every few points)."""
    points = []
    for guide in our_children(obj, "guide"):
        spline = guide.data.splines[0] if guide.type == 'CURVE' and guide.data.splines else None
        if spline is not None:
            points += [guide.matrix_world @ p.co.to_3d() for k, p in enumerate(spline.points) if k % 3 == 0]
    return points


def _ours(scene, obj, role: str, make):
    # Ours are not parented to the armature (a user's armature object may be scaled or turned; they
    # are placed in world space): found by the armature they were made for.
    for other in scene.objects:
        if is_ours(other, role) and other.get("armrl_owner_chain") == obj.name:
            return other
    made = make()
    mark(made, role, armrl_owner_chain=obj.name)
    link(made, scene.collection)
    return made


def chain_camera(scene, obj, rig: Rig, board=None, name: str | None = None, field: str = "--camera"):
    """The camera a render of the user's scene goes through (see the module): ``name``'s, else the
    scene's, else ours framing the board and the arm; the scene's camera then.  A sun of ours only
    where the scene has no light.  Messages name ``field``."""
    board = board if board is not None else chain_board(obj)
    if name:
        camera = bpy.data.objects.get(name)
        if camera is None or camera.type != 'CAMERA':
            cameras = [o.name for o in scene.objects if o.type == 'CAMERA']
            raise ArmatureRLError(f"{field} {name!r} is not a camera object of the scene; it has "
                                  f"{', '.join(cameras) or 'none'}")
    elif scene.camera is not None and scene.camera.type == 'CAMERA':
        camera = scene.camera
    else:
        def make():
            data = bpy.data.cameras.new("ArmRL camera")
            mark(data, "camera")
            return bpy.data.objects.new("ArmRL camera", data)

        camera = _ours(scene, obj, "camera", make)
        # The board and guides just made are parented to the armature: until the scene is evaluated their
        # world matrices are their local ones, in the armature's units (100 times too far on an object
        # scaled 0.01, FBX's and Mixamo's: the camera stood 476 m away).
        bpy.context.view_layer.update()
        place_camera(scene, obj, rig, camera, board_corners(board) + chain_points(obj, rig), drawing_points(obj))
    scene.camera = camera
    if not any(o.type == 'LIGHT' and not o.hide_render for o in scene.objects):
        def make_light():
            data = bpy.data.lights.new("ArmRL light", 'SUN')
            mark(data, "light")
            return bpy.data.objects.new("ArmRL light", data)

        light = _ours(scene, obj, "light", make_light)
        light.data.energy = 3.0
        toward = camera.matrix_world.col[2].to_3d().normalized()  # from the board toward the camera
        light.rotation_mode = 'QUATERNION'
        light.rotation_quaternion = (-(toward + Vector((0, 0, 0.8))).normalized()).to_track_quat('-Z', 'Y')
    return camera

