"""Pictures a person looks at: a contact sheet of the figures, and a video of the drawing.

The contact sheet has one tile per figure, rendered over the character's
shoulder at the figure's last frame, with only that figure's chalk shown and
its name on the board (the semicircle and quarter circle lie under the
circle: stacked, they would read as one).  The video renders the timeline
as Blender plays it, through FFmpeg (the bpy wheel is built with it).
"""

from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path
from typing import Sequence

import bpy
import numpy as np
from mathutils import Euler, Matrix, Vector

from ..armature_rl.common.errors import ArmatureRLError
from ..armature_rl.core.rig import Rig
from .board import drawing_local_y
from .chain_posing import task_to_local
from .chain_view import board_bounds, chain_board
from .convention import check_output, link, mark, material, our_children, parent_local, remove_object
from .render import RenderSettings, check_frame

LABEL_SIZE = 14.0  # thesis units (7 cm at the presets' scale)


def _label(scene, arm_obj, rig: Rig, text: str, bounds) -> bpy.types.Object:
    """The figure's name written on the board's upper corner as the camera sees it."""
    x0, x1, _y0, y1 = bounds
    curve = bpy.data.curves.new("ArmRL label", 'FONT')
    curve.body = text
    curve.size = LABEL_SIZE * rig.unit
    curve.materials.append(material("ArmRL label", (0.95, 0.85, 0.3), roughness=0.9, emission=1.0))
    mark(curve, "label")
    obj = bpy.data.objects.new("ArmRL label", curve)
    mark(obj, "label")
    parent_local(obj, arm_obj)
    # On the board, facing the arm's side (+y), reading left to right from there:
    # the viewer's left is the thesis +x side.
    u = rig.unit
    if rig.chain is not None:
        # In the chain's task frame, just in front of the drawing plane: the label's x is the
        # viewer's right (-x), its y the board's up, its normal toward the shoulder (-z).
        frame = np.asarray(rig.chain.frame, dtype=float)
        axes = frame[:3, :3] / np.linalg.norm(frame[:3, :3], axis=0)
        obj.matrix_basis = Matrix.Translation(Vector(task_to_local(rig, [(x1 - 8.0, y1 - 8.0 - LABEL_SIZE,
                                                                          rig.board_z - 0.3)])[0])) @ \
            Matrix(np.column_stack([-axes[:, 0], axes[:, 1], -axes[:, 2]]).tolist()).to_4x4()
    else:
        obj.location = ((x1 - 8.0) * u, drawing_local_y(rig) + 0.3 * u, (y1 - 8.0 - LABEL_SIZE) * u)
        obj.rotation_euler = Euler((math.pi / 2, 0.0, math.pi), 'XYZ')
    link(obj, scene.collection)
    return obj


def _pixels(path: Path) -> np.ndarray:
    image = bpy.data.images.load(str(path), check_existing=False)
    try:
        width, height = image.size
        pixels = np.empty(width * height * 4, dtype=np.float32)
        image.pixels.foreach_get(pixels)
        return pixels.reshape(height, width, 4)
    finally:
        bpy.data.images.remove(image)


def _save_png(pixels: np.ndarray, path: Path) -> None:
    height, width = pixels.shape[:2]
    image = bpy.data.images.new("ArmRL sheet", width, height, alpha=True)
    try:
        image.pixels.foreach_set(pixels.astype(np.float32).ravel())
        image.filepath_raw = str(path)
        image.file_format = 'PNG'
        image.save()
    finally:
        bpy.data.images.remove(image)


def render_sheet(scene, path, arm_obj, rig: Rig, figures: Sequence[tuple[str, int]], tile: tuple = (320, 240),
                 columns: int = 4, engine: str = "CYCLES", samples: int = 16, force: bool = False,
                 camera=None, denoise: bool = False) -> Path:
    """A PNG with one tile per (figure name, frame): the figure's own chalk at that frame, and its name.
    ``denoise``: Cycles's OpenImageDenoise (see `render.RenderSettings`)."""
    path = check_output(path, force, (".png",))
    if not figures:
        raise ArmatureRLError("no figures for a contact sheet: bake some first")
    for _name, frame in figures:
        check_frame(scene, frame)
    columns = max(1, min(int(columns), len(figures)))
    rows = math.ceil(len(figures) / columns)
    width, height = int(tile[0]), int(tile[1])
    sheet = None
    strokes = our_children(arm_obj, "trace")
    hidden = {obj: obj.hide_render for obj in strokes}
    if rig.chain is not None:  # a user's chain: its board (ours or the user's) in its task frame
        bounds = board_bounds(arm_obj, rig, chain_board(arm_obj)) or (-90, 90, -110, 80)
    else:
        board = next(iter(our_children(arm_obj, "board")), None)
        bounds = tuple(board["armrl_bounds"]) if board is not None and "armrl_bounds" in board else (-90, 90, -110, 80)
    with tempfile.TemporaryDirectory(prefix="armrl-sheet-") as folder:
        try:
            with RenderSettings(scene, arm_obj, width, height, engine, samples, camera=camera,
                                denoise=denoise) as settings:
                scene.render.image_settings.file_format = 'PNG'
                for index, (name, frame) in enumerate(figures):
                    for obj in strokes:
                        obj.hide_render = obj.get("armrl_figure") != name
                    label = _label(scene, arm_obj, rig, name, bounds)
                    try:
                        tile_path = Path(folder) / f"tile{index}.png"
                        settings.render(tile_path, frame)
                    finally:
                        remove_object(label)
                    pixels = _pixels(tile_path)
                    if sheet is None:  # an empty tile shows the background, as a tile's top corner does
                        sheet = np.empty((rows * height, columns * width, 4), dtype=np.float32)
                        sheet[:] = pixels[-1, 0]
                    row, column = divmod(index, columns)
                    top = (rows - 1 - row) * height  # Blender's pixel rows run bottom to top
                    sheet[top:top + height, column * width:(column + 1) * width] = pixels
        finally:
            for obj, value in hidden.items():
                obj.hide_render = value
        _save_png(sheet, path)
    if not path.exists():
        raise ArmatureRLError(f"{path}: the contact sheet was not written")
    return path


def render_video(scene, path, arm_obj, width: int = 360, height: int = 270, frame_step: int = 2,
                 frames: tuple | None = None, engine: str = "WORKBENCH", samples: int = 8,
                 force: bool = False, camera=None, workbench_aa: str = 'FXAA') -> Path:
    """An MP4 (H.264) of the timeline, or of ``frames`` (first, last), every ``frame_step``-th frame,
    played back in real time.  Workbench by default: about twice as fast as Cycles on the CPU;
    ``workbench_aa`` its anti-aliasing (`render.WORKBENCH_AA`), FXAA by default: Blender's 8
    samples cost three times as much per frame on a CPU's OpenGL and look the same at this size."""
    path = check_output(path, force, (".mp4",))
    if not bpy.app.build_options.codec_ffmpeg:
        raise ArmatureRLError("this Blender has no FFmpeg: it cannot write a video")
    first, last = frames if frames is not None else (scene.frame_start, scene.frame_end)
    check_frame(scene, first)
    check_frame(scene, last)
    step = max(int(frame_step), 1)
    render = scene.render
    fps = (render.fps, render.fps_base)
    media = getattr(render.image_settings, "media_type", None)  # Blender 5.0: FFMPEG is a VIDEO media type's
    # H.264 wants an even size.
    with RenderSettings(scene, arm_obj, width - width % 2, height - height % 2, engine, samples,
                        camera=camera, workbench_aa=workbench_aa) as settings:
        try:
            if media is not None:
                render.image_settings.media_type = 'VIDEO'
            render.image_settings.file_format = 'FFMPEG'
            render.ffmpeg.format = 'MPEG4'
            render.ffmpeg.codec = 'H264'
            render.ffmpeg.constant_rate_factor = 'MEDIUM'
            render.fps, render.fps_base = max(round(fps[0] / fps[1] / step), 1), 1.0
            scene.frame_start, scene.frame_end, scene.frame_step = first, last, step
            with tempfile.TemporaryDirectory(prefix="armrl-video-", dir=path.parent) as folder:
                temporary = Path(folder) / "video.mp4"
                settings.render(temporary, animation=True)
                if not temporary.exists():
                    raise ArmatureRLError(f"{path}: the video was not written")
                os.replace(temporary, path)
        finally:
            render.fps, render.fps_base = fps
            if media is not None:  # back before the settings put the still format back
                render.image_settings.media_type = media
    return path
