"""``blender --command armature_rl draw --strokes-from OBJECT`` and ``--svg-in FILE`` end to end against
real Blender: a heart (one closed Bezier curve on the board, made here by script and saved) learned on
arm4 with the default preset, baked and saved; its chalk within 1.5 thesis units of the heart and back;
an SVG logo of our own drawn fitted to the reach; every mistake one line, refused before learning."""

from __future__ import annotations

import importlib
import json

import bpy
import numpy as np
import pytest

from .conftest import Modules
from .test_chain import metarig, rigify  # noqa: F401 - a fixture
from .test_export import hand_path
from .test_played_bake import bone_turns
from .test_sketch import HEART, grease_pencil, linked

NEAR = 1.5
LOGO = """<svg xmlns="http://www.w3.org/2000/svg" width="60mm" height="40mm" viewBox="0 0 60 40">
<path d="M 5 35 L 15 5 L 25 35" fill="none" stroke="black"/>
<path d="M 9 22 L 21 22" fill="none" stroke="black"/>
<path d="M 32 35 L 32 5 C 48 5 48 20 32 20" fill="none" stroke="black"/>
<path d="M 45 30 C 45 36 55 36 55 30" fill="none" stroke="black"/>
<path d="M 40 10 L 56 10" fill="none" stroke="black"/>
</svg>"""


@pytest.fixture(scope="module")
def batch(addon):
    bpy.context.preferences.filepaths.save_version = 0
    return importlib.import_module(addon + ".batch")


@pytest.fixture(scope="module")
def engine(addon):
    return lambda name: getattr(Modules(f"{addon}.armature_rl"), name)


@pytest.fixture(scope="module")
def heart_scene(addon, engine, tmp_path_factory):
    """A .blend holding a heart curve on arm4's board (centred 30 units below the shoulder) and a mesh;
    and the heart's points in the thesis frame."""
    rig = engine("rig_file").load_rig("arm4")
    bpy.ops.wm.read_homefile(use_empty=True)
    curve = bpy.data.curves.new("Heart", "CURVE")
    curve.dimensions = "3D"
    spline = curve.splines.new("BEZIER")
    spline.bezier_points.add(len(HEART) - 1)
    u = rig.unit

    def world(co):  # board (u, v) in thesis units -> world: x = -u, y = v - 30, on the board z = 63
        return (-co[0] * u, -rig.board_z * u, (co[2] - 30.0) * u)

    for point, (co, right, left) in zip(spline.bezier_points, HEART):
        point.co, point.handle_right, point.handle_left = world(co), world(right), world(left)
    spline.use_cyclic_u = True
    linked("Heart", curve)
    linked("Cube", bpy.data.meshes.new("Cube"))
    path = tmp_path_factory.mktemp("sketch") / "heart_scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    sketch = importlib.import_module(addon + ".scene.sketch")
    (points, _), = sketch.strokes_in_thesis(sketch.object_strokes(bpy.data.objects["Heart"], bpy.context.scene), rig)
    bpy.ops.wm.read_homefile(use_empty=True)
    return path, points


def run(batch, capsys, *argv):
    code = batch.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def chalk_of(path, addon, rig) -> list:
    convention = importlib.import_module(addon + ".scene.convention")
    bpy.ops.wm.open_mainfile(filepath=str(path), load_ui=False)
    try:
        return [convention.to_thesis([p.co[:3] for p in o.data.splines[0].points], rig.unit)
                for o in bpy.data.objects if o.get("armrl_role") == "trace"]
    finally:
        bpy.ops.wm.read_homefile(use_empty=True)


def test_a_heart_curve_is_drawn_on_the_board(batch, addon, engine, heart_scene, tmp_path, capsys):
    scene_path, heart = heart_scene
    out = {"blend": tmp_path / "heart.blend", "json": tmp_path / "heart.json", "svg": tmp_path / "heart.svg"}
    code, stdout, err = run(batch, capsys, "draw", "--open", scene_path, "--strokes-from", "Heart",
                            *[v for kind, path in out.items() for v in (f"--{kind}", path)])
    assert code == 0, err
    record = json.loads(out["json"].read_text())
    assert record["figure"]["definition"]["kind"] == "sketch" and record["figure"]["name"] == "Heart"
    assert record["figure"]["definition"]["fitted"] is False  # on the board and within reach: kept
    drawing = record["metrics"]["drawing"]
    assert record["metrics"]["complete"] and drawing["contact_share"] >= 0.99 and not drawing["stray_chalk"]
    rig = engine("records").record_rig(record, engine("rig_file").load_rig("arm4"))
    chalk = chalk_of(out["blend"], addon, rig)
    assert chalk and out["svg"].stat().st_size > 0
    distances = engine("chalk").distances_to_segments
    every = np.concatenate(chalk)
    assert np.abs(every[:, 2] - rig.board_z).max() <= record["params"]["contact"] + 1e-3
    assert distances(every[:, :2], heart[:-1, :2], heart[1:, :2]).max() <= NEAR  # chalk near the heart
    starts = np.concatenate([c[:-1, :2] for c in chalk])
    ends = np.concatenate([c[1:, :2] for c in chalk])
    assert distances(heart[:, :2], starts, ends).max() <= NEAR  # and the whole heart drawn


def test_a_grease_pencil_spiral_on_the_board_is_drawn(batch, addon, engine, tmp_path, capsys):
    rig = engine("rig_file").load_rig("arm4")
    bpy.ops.wm.read_homefile(use_empty=True)
    t = np.linspace(0.0, 6 * np.pi, 300)
    radius = 2 + 4.5 * t / np.pi  # board units, centred 30 below the shoulder
    spiral = np.column_stack([-radius * np.cos(t), np.full(len(t), -rig.board_z), radius * np.sin(t) - 30.0]) * rig.unit
    grease_pencil([[tuple(p) for p in spiral]])
    scene_path = tmp_path / "spiral_scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(scene_path))
    bpy.ops.wm.read_homefile(use_empty=True)
    out = tmp_path / "spiral.json"
    code, stdout, err = run(batch, capsys, "draw", "--open", scene_path, "--strokes-from", "gp", "--blend",
                            tmp_path / "spiral.blend", "--json", out)
    assert code == 0, err
    record = json.loads(out.read_text())
    drawing = record["metrics"]["drawing"]
    assert record["metrics"]["complete"] and len(record["letters"]) == 1
    assert drawing["path_to_figure_max"] <= NEAR and drawing["figure_to_path_max"] <= NEAR
    assert drawing["contact_share"] >= 0.99 and not drawing["stray_chalk"]
    source = spiral / rig.unit
    ideal = np.asarray(record["letters"][0]["strokes"][0])[:, :2]
    # The stroke learned is the spiral as drawn (x = -u on the board), simplified within 0.25.
    distances = engine("chalk").distances_to_segments
    assert distances(ideal, source[:-1, [0, 2]], source[1:, [0, 2]]).max() <= 0.25 + 1e-6


def test_an_svg_logo_is_drawn_fitted_to_the_reach(batch, tmp_path, capsys):
    svg = tmp_path / "logo.svg"
    svg.write_text(LOGO)
    out = tmp_path / "logo.json"
    code, stdout, err = run(batch, capsys, "draw", "--svg-in", svg, "--fit-size", "50", "--blend",
                            tmp_path / "logo.blend", "--json", out)
    assert code == 0, err
    record = json.loads(out.read_text())
    definition = record["figure"]["definition"]
    assert definition["kind"] == "sketch" and definition["fitted"] is True and record["figure"]["name"] == "logo"
    assert max(definition["size"]) == pytest.approx(50.0, abs=0.5)
    assert len(record["letters"]) >= 5 and record["metrics"]["complete"]
    assert record["metrics"]["drawing"]["path_to_figure_max"] <= NEAR
    assert record["metrics"]["drawing"]["figure_to_path_max"] <= NEAR


def usage(batch, capsys, *argv) -> str:
    code, _out, err = run(batch, capsys, *argv)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def test_mistakes_are_refused_in_one_line_before_learning(batch, heart_scene, tmp_path, capsys, monkeypatch):
    scene_path, _ = heart_scene
    cli_sketch = importlib.import_module(batch.__name__.rsplit(".", 1)[0] + ".armature_rl.cli_sketch")
    monkeypatch.setattr(cli_sketch, "draw_sketch", lambda *a, **k: pytest.fail("learned"))
    blend = tmp_path / "x.blend"
    assert "needs the scene holding the object: --open" in usage(batch, capsys, "draw", "--strokes-from", "Heart",
                                                                 "--blend", blend)
    assert "no object named 'Nope'" in usage(batch, capsys, "draw", "--open", scene_path, "--strokes-from", "Nope",
                                             "--blend", blend)
    assert "'Cube' is a mesh object" in usage(batch, capsys, "draw", "--open", scene_path, "--strokes-from", "Cube",
                                              "--blend", blend)
    assert "draw one of them" in usage(batch, capsys, "draw", "--open", scene_path, "--strokes-from", "Heart",
                                       "--svg-in", tmp_path / "a.svg", "--blend", blend)
    assert "only with --strokes-from OBJECT or --svg-in FILE" in usage(batch, capsys, "draw", "--figures", "vline",
                                                                       "--fit", "keep", "--blend", blend)
    assert "not with a sketch" in usage(batch, capsys, "draw", "--open", scene_path, "--strokes-from", "Heart",
                                        "--figures", "vline", "--blend", blend)
    assert "no such SVG file" in usage(batch, capsys, "draw", "--svg-in", tmp_path / "missing.svg", "--blend", blend)
    broken = tmp_path / "broken.svg"
    broken.write_text("<svg><path d='M 0 0 L")
    line = usage(batch, capsys, "draw", "--svg-in", broken, "--blend", blend)
    assert "broken.svg" in line
    assert not blend.exists()


def test_an_svg_is_drawn_on_a_users_chain(rigify, ext, batch, tmp_path, capsys):
    """The logo on a Rigify metarig's right arm, on our board in front of its shoulder (the chain's task
    frame), fitted around the board's centre."""
    obj = metarig()
    name = obj.name
    scene_path = tmp_path / "metarig.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(scene_path))
    svg = tmp_path / "logo.svg"
    svg.write_text(LOGO)
    out = tmp_path / "logo.json"
    code, stdout, err = run(batch, capsys, "draw", "--svg-in", svg, "--open", scene_path, "--armature", name,
                            "--chain", "upper_arm.R:hand.R", "--fit-size", "30", "--blend", tmp_path / "logo.blend",
                            "--json", out)
    record = json.loads(out.read_text())
    assert code == 0 and record["metrics"]["complete"], stdout + err
    assert record["figure"]["definition"]["kind"] == "sketch" and record["rig"]["id"].endswith("hand.R")
    drawing = record["metrics"]["drawing"]
    assert drawing["path_to_figure_max"] <= NEAR and drawing["contact_share"] >= 0.99, drawing
    assert not any(o.name.startswith("logo") for o in bpy.data.objects if o.type == "CURVE")  # the import is gone


def test_a_sketch_goes_through_every_export(batch, addon, engine, heart_scene, tmp_path, capsys):
    """The heart drawn with --fbx, --glb and --bvh: each file read back by Blender's own importer plays
    the drawing's motion: BVH the hand's path in the armature's space, FBX and glTF (which read bones
    back in their own orientations) each bone's turn since the first frame, against the baked scene."""
    scene_path, _heart = heart_scene
    out = {kind: tmp_path / f"heart.{kind}" for kind in ("blend", "fbx", "glb", "bvh")}
    code, _stdout, err = run(batch, capsys, "draw", "--open", scene_path, "--strokes-from", "Heart",
                             *[v for kind, path in out.items() for v in (f"--{kind}", path)])
    assert code == 0, err
    bones = [j.bone for j in engine("rig_file").load_rig("arm4").joints]
    bpy.ops.wm.open_mainfile(filepath=str(out["blend"]), load_ui=False)
    scene = bpy.context.scene
    first, last = scene.frame_start, scene.frame_end
    frames = list(range(first, last + 1, max(1, (last - first) // 40)))
    (obj,) = [o for o in bpy.data.objects if o.type == 'ARMATURE']
    hand = hand_path(scene, obj, frames, bones[-1])
    turns = np.array([bone_turns(scene, obj, bone, frames) for bone in bones])
    assert np.ptp(hand, axis=0).max() > 0.05 and turns.max() > 5  # the arm draws the heart
    for kind in ("fbx", "glb", "bvh"):
        bpy.ops.wm.read_homefile(use_empty=True)
        if kind == "bvh":
            bpy.ops.import_anim.bvh(filepath=str(out[kind]), axis_forward='Y', axis_up='Z', global_scale=1.0,
                                    frame_start=first, use_fps_scale=False, rotate_mode='NATIVE')
        elif kind == "fbx":
            bpy.ops.import_scene.fbx(filepath=str(out[kind]), anim_offset=0.0)
        else:
            bpy.ops.import_scene.gltf(filepath=str(out[kind]))
        (imported,) = [o for o in bpy.data.objects if o.type == 'ARMATURE']
        if kind == "bvh":
            again = hand_path(bpy.context.scene, imported, frames, bones[-1])
            assert np.abs(again - hand).max() < 2e-4, kind  # within 0.2 mm
        again = np.array([bone_turns(bpy.context.scene, imported, bone, frames) for bone in bones])
        assert np.abs(again - turns).max() < 0.01, kind  # degrees
    bpy.ops.wm.read_homefile(use_empty=True)
