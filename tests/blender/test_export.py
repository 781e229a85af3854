"""scene/export.py (and the output check of scene/convention.py) against real Blender:
files are written, read back, and existing ones are kept without ``force``."""

from __future__ import annotations

import json
import struct
from pathlib import Path

import bpy
import numpy as np
import pytest
from _helpers import fcurves_of


def scene_with_alphabet(ext, records, guides=True):
    scene = bpy.context.scene
    rig = ext.engine.rig_file.load_rig("arm4")
    obj = ext.rig.build_rig(scene, rig)
    ext.board.build_board(scene, rig, obj, [(r["figure"]["name"], np.array(r["figure"]["vertices"]))
                                            for r in records] if guides else ())
    ext.bake_records(scene, obj, rig, records, ext.engine.timeline.BakeOptions(motion="LEARNED", frames_per_action=3,
                                                                            gap_frames=6))
    return scene, rig, obj


def glb_json(path):
    data = Path(path).read_bytes()
    length = struct.unpack_from("<I", data, 12)[0]
    return json.loads(data[20:20 + length])


def test_fbx_round_trip(ext, records, tmp_path):
    scene, rig, obj = scene_with_alphabet(ext, records)
    strokes = sorted(o.name for o in scene.objects if o.get("armrl_role") == "trace")
    assert strokes  # the vertical line touches the board
    frame_end = scene.frame_end
    X = ext.export
    path = X.export_fbx(tmp_path / "arm.fbx", obj)
    assert path.stat().st_size > 1000
    with pytest.raises(ext.errors.ArmatureRLError, match="exists"):
        X.export_fbx(tmp_path / "arm.fbx", obj)
    with pytest.raises(ext.errors.ArmatureRLError, match="does not exist"):
        X.export_fbx(tmp_path / "missing" / "arm.fbx", obj)
    with pytest.raises(ext.errors.ArmatureRLError, match="takes"):
        X.export_fbx(tmp_path / "other.fbx", obj, takes="ALL")
    figures = X.export_fbx(tmp_path / "figures.fbx", obj, takes="FIGURES")
    X.export_fbx(tmp_path / "arm.fbx", obj, force=True)

    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.import_scene.fbx(filepath=str(path))
    (armature,) = [o for o in bpy.data.objects if o.type == 'ARMATURE']
    assert {b.name for b in armature.data.bones} >= {j.bone for j in rig.joints}
    # One take of the whole timeline, the figures one after another as Blender plays them.
    keyed = [p.co[0] for c in fcurves_of(armature.animation_data.action) for p in c.keyframe_points]
    assert max(keyed) - min(keyed) >= frame_end - 2
    assert sorted(o.name for o in bpy.data.objects if "trace" in o.name) == strokes
    assert all(o.type == 'MESH' and len(o.data.vertices) > 0 for o in bpy.data.objects if "trace" in o.name)
    guides = [o for o in bpy.data.objects if "guide" in o.name]
    assert len(guides) == 2 and all(o.type == 'MESH' for o in guides)

    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.import_scene.fbx(filepath=str(figures))
    for record in records:  # a take of its own per figure
        name = f"ArmRL {record['figure']['name']}"
        takes = [a for a in bpy.data.actions if name in a.name]
        assert takes, f"no take for {name}: {[a.name for a in bpy.data.actions]}"
        assert any(len(c.keyframe_points) >= len(record["poses"]) for c in fcurves_of(takes[0]))


def test_glb_and_blend_copy(ext, records, tmp_path):
    scene, rig, obj = scene_with_alphabet(ext, records, guides=False)
    glb = ext.export.export_glb(tmp_path / "arm.glb", obj)
    assert glb.read_bytes()[:4] == b"glTF" and glb.stat().st_size > 1000
    assert scene.frame_current == 1  # put back
    blend = ext.export.save_blend_copy(tmp_path / "copy.blend")
    ext.export.save_blend_copy(tmp_path / "copy.blend", force=True)
    assert blend.stat().st_size > 0 and not (tmp_path / "copy.blend1").exists()
    assert bpy.data.filepath == ""  # a copy: the session file keeps its name
    with pytest.raises(ext.errors.ArmatureRLError):
        ext.export.save_blend_copy(tmp_path / "copy.blend")


def test_glb_is_one_animation_of_the_whole_timeline(ext, records, tmp_path, capfd):
    scene, rig, obj = scene_with_alphabet(ext, records, guides=False)
    capfd.readouterr()
    ext.export.export_glb(tmp_path / "arm.glb", obj)
    output = capfd.readouterr()
    assert "single-strip" not in output.out + output.err
    document = glb_json(tmp_path / "arm.glb")
    (animation,) = document["animations"]
    ends = [document["accessors"][sampler["input"]]["max"][0] for sampler in animation["samplers"]]
    fps = scene.render.fps / scene.render.fps_base
    assert max(ends) == pytest.approx(scene.frame_end / fps, abs=1.5 / fps)  # the alphabet plays in order


def test_output_checks_are_the_engines(ext, tmp_path):
    check = ext.convention.check_output
    error = ext.errors.ArmatureRLError
    with pytest.raises(error, match="NUL"):
        check(str(tmp_path / "a\x00b.blend"))
    with pytest.raises(error, match="must end with"):
        check(tmp_path / "a.txt")
    (tmp_path / "dir.blend").mkdir()
    with pytest.raises(error, match="is a folder"):
        check(tmp_path / "dir.blend")
    with pytest.raises(error, match="does not exist"):
        check(tmp_path / "missing" / "a.blend")
    assert check(tmp_path / "new.blend") == (tmp_path / "new.blend").resolve()
    assert check(tmp_path / "new.png", suffixes=(".png",)) == (tmp_path / "new.png").resolve()


def hand_path(scene, obj, frames, bone: str = "forearm") -> np.ndarray:
    """The hand (the tail of ``bone``) in the armature's own space at each frame, as Blender evaluates it."""
    points = []
    for frame in frames:
        scene.frame_set(frame)
        bpy.context.view_layer.update()
        points.append(tuple(obj.pose.bones[bone].tail))
    return np.array(points)


def test_bvh_round_trip_keeps_the_hands_path(ext, records, tmp_path):
    scene, rig, obj = scene_with_alphabet(ext, records, guides=False)
    frames = range(scene.frame_start, scene.frame_end + 1)
    baked = hand_path(scene, obj, frames)
    assert np.ptp(baked, axis=0).max() > 0.05  # the hand moves: a still path would prove nothing
    scene.frame_set(5)
    path = ext.export.export_bvh(tmp_path / "arm.bvh", obj)
    assert path.read_text().startswith("HIERARCHY") and scene.frame_current == 5  # the frame put back
    with pytest.raises(ext.errors.ArmatureRLError, match="exists"):
        ext.export.export_bvh(tmp_path / "arm.bvh", obj)
    with pytest.raises(ext.errors.ArmatureRLError, match="must end with"):
        ext.export.export_bvh(tmp_path / "arm.fbx", obj)
    start, length = scene.frame_start, len(frames)

    bpy.ops.wm.read_homefile(use_empty=True)
    # The exporter writes the armature's own space (Z up); read it back unturned (Y forward, Z up).
    assert bpy.ops.import_anim.bvh(filepath=str(path), axis_forward='Y', axis_up='Z', global_scale=1.0,
                                   frame_start=start, use_fps_scale=False, rotate_mode='NATIVE') == {'FINISHED'}
    (imported,) = [o for o in bpy.data.objects if o.type == 'ARMATURE']
    assert {j.bone for j in rig.joints} <= set(imported.pose.bones.keys())
    again = hand_path(bpy.context.scene, imported, range(start, start + length))
    # BVH stores offsets (metres) and rotations (degrees) as text with 6 decimals: 1e-6 degree moves a
    # hand 0.7 m from the shoulder by about 1e-8 m a joint, and Blender's float32 bones at 0.8 m are good
    # to about 1e-7 m (measured here: 2.4e-7 m at most).  1e-5 m (0.01 mm) is far above both and
    # far below any real mistake: a wrong rotation order or a frame off by one moves the hand by
    # up to a grid step, 10 degrees, about 0.1 m.
    assert np.abs(again - baked).max() < 1e-5
