"""Render: our camera and light in front of the board, and a still through Cycles or Workbench."""

from __future__ import annotations

import math
import os
import sys
import tempfile
from pathlib import Path

import bpy
from bpy_extras.object_utils import world_to_camera_view
from mathutils import Vector

from ..armature_rl.common.errors import ArmatureRLError
from ..armature_rl.core.rig import Rig
from .board import BOARD_SIZE, board_local_y, drawing_local_y
from .convention import check_output, find_rig_object, is_ours, link, mark, our_children, parent_local, to_local
from .chain_view import chain_camera
from .rig import HEAD, rig_of_object


def _our_scene_object(scene, role: str, arm_obj, make):
    for obj in scene.objects:
        if is_ours(obj, role) and obj.parent == arm_obj:
            return obj
    obj = make()
    mark(obj, role)
    parent_local(obj, arm_obj)
    link(obj, scene.collection)
    return obj


def _board_bounds(arm_obj) -> tuple[float, float, float, float]:
    board = next(iter(our_children(arm_obj, "board")), None)
    if board is not None and "armrl_bounds" in board:
        return tuple(float(v) for v in board["armrl_bounds"])
    return -BOARD_SIZE[0] / 2, BOARD_SIZE[0] / 2, -BOARD_SIZE[1] / 2, BOARD_SIZE[1] / 2


# From the board's centre towards the camera, armature-local: behind the character (+y),
# past its right shoulder (-x) and above it (+z).
OVER_THE_SHOULDER = Vector((-0.8, 1.0, 0.5)).normalized()
LENS_MM = 35.0


def frame_camera(scene, arm_obj, rig: Rig | None = None) -> bpy.types.Object:
    """Our camera and lights, framing the character, its arm and the whole board.

    A rig with a board is seen over its right shoulder from behind, as a
    class sees its teacher: the arm, the body and the board together.  The
    drawing then reads as the character sees it (thesis x points to the
    character's left, so to the viewer's left).  The planar arm2 is seen
    from the front, its board behind it.
    """
    rig = rig if rig is not None else rig_of_object(arm_obj)
    if rig.chain is not None:  # a user's armature: its scene's camera, or ours behind the shoulder
        return chain_camera(scene, arm_obj, rig)
    x0, x1, y0, y1 = _board_bounds(arm_obj)
    u = rig.unit

    def make():
        data = bpy.data.cameras.new("ArmRL camera")
        mark(data, "camera")
        return bpy.data.objects.new("ArmRL camera", data)

    camera = _our_scene_object(scene, "camera", arm_obj, make)
    width, height = (x1 - x0) * u, (y1 - y0) * u
    aspect = scene.render.resolution_x / max(scene.render.resolution_y, 1)
    camera.data.clip_start = 0.01
    if rig.board_z is None:
        camera.data.type = 'ORTHO'
        camera.data.ortho_scale = max(width, height * aspect) * 1.02
        distance = max(width, height) * 2 + 1.0
        camera.data.clip_end = distance * 4
        camera.location = ((x0 + x1) / 2 * u, drawing_local_y(rig) - distance, (y0 + y1) / 2 * u)
        camera.rotation_mode = 'XYZ'
        camera.rotation_euler = (math.pi / 2, 0.0, 0.0)  # looks along +Y, up is +Z
    else:
        camera.data.type = 'PERSP'
        camera.data.lens = LENS_MM
        camera.data.sensor_fit = 'AUTO'
        target = Vector(((x0 + x1) / 2 * u, drawing_local_y(rig), (y0 + y1) / 2 * u))
        # Far enough that the board's longer side fills about nine tenths of the view.
        field = 2 * math.atan(camera.data.sensor_width / (2 * LENS_MM))
        span = max(width / min(aspect, 1.0) if aspect < 1 else width, height * aspect) * 1.0
        distance = 0.5 * span / math.tan(field / 2) / 0.9
        # The board's corners, the shoulder and the head must be in the picture: step back until they are.
        corners = [Vector((x * u, board_local_y(rig), y * u)) for x in (x0, x1) for y in (y0, y1)]
        corners += [Vector((0.0, 0.0, 0.0)), Vector(to_local([HEAD[0]], u)[0])]
        camera.rotation_mode = 'QUATERNION'
        for _ in range(12):
            camera.location = target + OVER_THE_SHOULDER * distance
            camera.rotation_quaternion = (target - camera.location).to_track_quat('-Z', 'Y')
            scene.view_layers[0].update()
            seen = [world_to_camera_view(scene, camera, arm_obj.matrix_world @ corner) for corner in corners]
            if all(0.02 <= p.x <= 0.98 and 0.02 <= p.y <= 0.98 and p.z > 0 for p in seen):
                break
            distance *= 1.08
        camera.data.clip_end = distance * 4
    scene.camera = camera

    def make_light():
        data = bpy.data.lights.new("ArmRL light", 'SUN')
        mark(data, "light")
        return bpy.data.objects.new("ArmRL light", data)

    light = _our_scene_object(scene, "light", arm_obj, make_light)
    light.data.energy = 3.0
    light.rotation_mode = 'XYZ'
    # From above the camera's side, so the board and the chalk on it are lit where the camera looks.
    light.rotation_euler = ((math.radians(50), 0.0, math.radians(200)) if rig.board_z is not None
                            else (math.radians(70), 0.0, math.radians(-20)))
    return camera


class _ShortRenderLog:
    """Keep a background render's log short: drop Blender 4.x's status lines.

    Blender 4.x run in background prints a ``Fra:1 Mem:... | Sample 3/16``
    line on stdout for every status update of a render (dozens per still) and
    has no setting to stop it; 5.0 sends them to its log, which is quiet by
    default.  So with 4.x in background, stdout's file descriptor goes to a
    temporary file during the render, and afterwards every other line
    (``Saved:``, warnings, errors; not an animation's ``Append frame`` and
    ``Time:`` lines) is passed on unchanged.  Where
    any of that is not possible (no POSIX, no file descriptor 1) nothing is
    filtered.
    """

    def __init__(self, enabled: bool = True):
        self.enabled = (enabled and bpy.app.background and bpy.app.version < (5, 0) and os.name == "posix")
        self.original = None

    @staticmethod
    def _flush() -> None:
        for stream in (sys.stdout, sys.__stdout__):
            try:
                stream.flush()
            except (AttributeError, ValueError, OSError):
                pass
        try:
            import ctypes

            ctypes.CDLL(None).fflush(None)  # Blender's own printf buffer
        except (OSError, AttributeError, TypeError):
            pass

    def __enter__(self):
        if not self.enabled:
            return self
        try:
            self.log = tempfile.TemporaryFile()
            self._flush()
            self.original = os.dup(1)
            os.dup2(self.log.fileno(), 1)
        except (OSError, ValueError):
            if self.original is not None:
                os.close(self.original)
            self.original = None
        return self

    def __exit__(self, *exc):
        if self.original is None:
            return False
        self._flush()
        os.dup2(self.original, 1)
        os.close(self.original)
        self.original = None
        self.log.seek(0)
        kept = [line for line in self.log.read().splitlines(keepends=True)
                if line.strip() and not line.startswith((b"Fra:", b"Append frame", b"Time:"))]
        self.log.close()
        if kept:
            os.write(1, b"".join(kept))
        return False


ENGINES = {"CYCLES": "CYCLES", "WORKBENCH": "BLENDER_WORKBENCH",
           "EEVEE": "BLENDER_EEVEE_NEXT" if bpy.app.version < (5, 0) else "BLENDER_EEVEE"}


def engine_name(engine: str) -> str:
    """Blender's name of a render engine (CYCLES, WORKBENCH, EEVEE or Blender's own name)."""
    name = ENGINES.get(engine, engine)
    # The engine list is dynamic (add-ons register engines): ask the scene.
    scene = bpy.context.scene
    previous = scene.render.engine
    try:
        scene.render.engine = name
    except TypeError:
        raise ArmatureRLError(f"render engine {engine!r} is not available here "
                              f"(try CYCLES or WORKBENCH)") from None
    finally:
        scene.render.engine = previous
    return name


def can_denoise() -> bool:
    """Whether this Blender's Cycles has OpenImageDenoise (the bpy wheels 4.2, 4.5 and 5.0 ship it)."""
    try:
        import _cycles
    except ImportError:
        return False
    return bool(getattr(_cycles, "with_openimagedenoise", False))


# Workbench's anti-aliasing: '8' samples (Blender's default), 'FXAA' (one sample and a filter: on a
# CPU's software OpenGL about three times as fast, and at a video's size it looks the same), 'OFF'.
WORKBENCH_AA = ('OFF', 'FXAA', '5', '8', '11', '16', '32')


class RenderSettings:
    """Our camera, lights and world, the size, engine and samples, for the renders
    made inside; the scene's own render settings and frame are put back after.

    ``denoise``: Cycles denoises with OpenImageDenoise on the CPU where this
    Blender has it (`can_denoise`), so a few samples give a clean picture: 4
    samples denoised at 960 x 720 look smoother than 16 without, in about a
    third of the time.  ``workbench_aa``: Workbench's anti-aliasing while
    inside (`WORKBENCH_AA`), else the scene's own.
    """

    def __init__(self, scene, arm_obj, width: int, height: int, engine: str = "CYCLES", samples: int = 16,
                 short_log: bool = True, camera=None, denoise: bool = False, workbench_aa: str | None = None):
        if width < 4 or height < 4:
            raise ArmatureRLError(f"image size {width}x{height} is too small")
        if workbench_aa is not None and workbench_aa not in WORKBENCH_AA:
            raise ArmatureRLError(f"Workbench anti-aliasing {workbench_aa!r} is not one of {', '.join(WORKBENCH_AA)}")
        self.scene, self.arm_obj = scene, arm_obj
        self.width, self.height, self.engine, self.samples = int(width), int(height), engine_name(engine), samples
        self.short_log = short_log
        self.camera = camera  # a camera object to render through, else `frame_camera`'s
        self.denoise, self.workbench_aa = bool(denoise), workbench_aa

    def __enter__(self):
        scene, render = self.scene, self.scene.render
        self.saved = (render.engine, render.resolution_x, render.resolution_y, render.resolution_percentage,
                      render.filepath, render.image_settings.file_format, scene.frame_current,
                      scene.frame_start, scene.frame_end, scene.frame_step)
        self.saved_aa = scene.display.render_aa
        render.engine = self.engine
        render.resolution_x, render.resolution_y, render.resolution_percentage = self.width, self.height, 100
        if self.workbench_aa is not None:
            scene.display.render_aa = self.workbench_aa
        if self.engine == 'CYCLES':
            scene.cycles.device = 'CPU'
            scene.cycles.samples = int(self.samples)
            scene.cycles.use_denoising = self.denoise and can_denoise()
            if scene.cycles.use_denoising:
                scene.cycles.denoiser = 'OPENIMAGEDENOISE'
                # The albedo and normal passes as rendered (not denoised first): at a few samples
                # they are clean enough, and their own denoising would double the cost.
                scene.cycles.denoising_prefilter = 'FAST'
                scene.cycles.denoising_input_passes = 'RGB_ALBEDO_NORMAL'
        if scene.world is None:
            world = bpy.data.worlds.new("ArmRL world")
            mark(world, "world")
            world.color = (0.16, 0.16, 0.17)
            scene.world = world
        if self.camera is not None:
            scene.camera = self.camera
        else:
            frame_camera(scene, self.arm_obj)
        return self

    def render(self, path: Path, frame: int | None = None, animation: bool = False) -> None:
        self.scene.render.filepath = str(path)
        if frame is not None:
            self.scene.frame_set(int(frame))
        with _ShortRenderLog(self.short_log):
            bpy.ops.render.render(write_still=not animation, animation=animation, scene=self.scene.name)

    def __exit__(self, *exc):
        scene, render = self.scene, self.scene.render
        (render.engine, render.resolution_x, render.resolution_y, render.resolution_percentage,
         render.filepath, render.image_settings.file_format, frame_now,
         scene.frame_start, scene.frame_end, scene.frame_step) = self.saved
        scene.display.render_aa = self.saved_aa
        scene.frame_set(frame_now)
        return False


def render_still(scene, path, width: int = 640, height: int = 480, frame: int | None = None,
                 engine: str = 'CYCLES', samples: int = 16, arm_obj=None, force: bool = False,
                 short_log: bool = True, camera=None, denoise: bool = False) -> Path:
    """Render one PNG over the character's shoulder with our camera and light (see `frame_camera`).

    Cycles runs on the CPU and Workbench works headless; EEVEE is accepted
    but slow without a GPU.  The scene's render settings and frame are put
    back afterwards; the camera becomes the scene camera.  ``short_log``
    drops Blender 4.x's per-sample status lines from a background run's
    stdout (see `_ShortRenderLog`).  ``camera``: render through this camera
    object instead (a user's scene, `chain_view.chain_camera`).  ``denoise``:
    Cycles's OpenImageDenoise (see `RenderSettings`).
    """
    path = check_output(path, force, (".png",))
    frame = int(frame if frame is not None else scene.frame_end)
    check_frame(scene, frame)
    arm_obj = arm_obj if arm_obj is not None else find_rig_object(scene, several="first")
    with RenderSettings(scene, arm_obj, width, height, engine, samples, short_log, camera, denoise) as settings:
        scene.render.image_settings.file_format = 'PNG'
        settings.render(path, frame)
    if not path.exists():
        raise ArmatureRLError(f"{path}: the render did not write an image")
    return path


def check_frame(scene, frame: int) -> None:
    """Refuse a frame outside the scene's animation (a render there shows nothing that was baked)."""
    if not scene.frame_start <= frame <= scene.frame_end:
        raise ArmatureRLError(f"frame {frame} is outside the scene's frames {scene.frame_start}-{scene.frame_end}")
