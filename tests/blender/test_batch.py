"""The batch command line (`batch.py`) end to end against real Blender, no mocks.

`main(argv)` of the installed extension's copy is what both
``blender --background --command armature_rl ...`` and `tools/launcher.py`
run.  One small ``draw`` (two figures, few episodes, tiny Cycles render) is
made once for the module; the files it writes are then reopened, reimported
and parsed, and ``bake`` and ``render`` work on its .blend.  User mistakes
must give exit code 2 and exactly one line on stderr, and leave existing
files untouched.
"""

from __future__ import annotations

import importlib
import json
import struct
import xml.etree.ElementTree as ET
from pathlib import Path

import addon_utils
import bpy
import numpy as np
import pytest
from _helpers import fcurves_of, reenable

FIGURES = ("quartercircle", "vline")
EPISODES = "60"
FPA = 3      # frames per action
GAP = 4      # frames between figures
SEED = 5
SIZE = (64, 48)
CHALK_SLACK = 3.0  # thesis units: chalk radius, float32 and the interpolated path between keys


@pytest.fixture(scope="module")
def prefix(addon):
    return addon


@pytest.fixture(scope="module")
def batch(prefix):
    return importlib.import_module(prefix + ".batch")


@pytest.fixture(scope="module")
def export(prefix):
    return importlib.import_module(prefix + ".scene.export")


def run(batch, *argv) -> int:
    return batch.main([str(a) for a in argv])


@pytest.fixture(scope="module")
def drawn(batch, tmp_path_factory):
    """One draw with every output; {kind: path} plus the exit code."""
    bpy.context.preferences.filepaths.save_version = 0
    out = tmp_path_factory.mktemp("draw")
    files = {
        "blend": out / "arm.blend", "fbx": out / "arm.fbx", "bvh": out / "arm.bvh", "glb": out / "arm.glb",
        "render": out / "arm.png",
        "report": out / "report.json", "report_md": out / "report.md", "curves": out / "curves.svg",
        "save_alphabet": out / "alphabet.json", "svg": out / "drawing.svg", "sheet": out / "sheet.png",
    }
    options = []
    for kind, path in files.items():
        options += [f"--{kind.replace('_', '-')}", path]
    code = run(batch, "draw", "--preset", "tuned", "--figures", ",".join(FIGURES), "--episodes", EPISODES, "--seed", SEED,
               "--motion", "learned", "--timing", "FRAMES", "--frames-per-action", FPA, "--gap-frames", GAP, *options,
               "--width", SIZE[0], "--height", SIZE[1], "--samples", 4)
    return {"code": code, **files}


@pytest.fixture(scope="module")
def unit(prefix):
    """Meters per thesis unit of arm4 (every length here is in thesis units)."""
    return importlib.import_module(prefix + ".armature_rl.core.rig_file").load_rig("arm4").unit


@pytest.fixture(scope="module")
def alphabet(drawn):
    return json.loads(drawn["save_alphabet"].read_text())


@pytest.fixture(scope="module")
def strokes(drawn, unit):
    """{trace object name: its whole stroke's points (n, 3) in the thesis frame}, read from the drawn .blend."""
    bpy.ops.wm.open_mainfile(filepath=str(drawn["blend"]), load_ui=False)
    try:
        found = {o.name: np.array([p.co[:3] for p in o.data.splines[0].points]) for o in bpy.data.objects
                 if o.get("armrl_role") == "trace"}
    finally:
        bpy.ops.wm.read_homefile(use_empty=True)
    assert found, "the draw made no chalk at all"
    # armature-local (x, y, z) -> thesis (x, z, -y)
    return {name: np.column_stack([p[:, 0], p[:, 2], -p[:, 1]]) / unit for name, p in found.items()}


def one_error_line(capfd, code: int, expected: int = 2) -> str:
    captured = capfd.readouterr()
    lines = [line for line in captured.err.splitlines() if line.strip()]
    assert code == expected, captured
    assert len(lines) == 1, f"expected one line on stderr, got {lines!r}"
    assert "Traceback" not in captured.err and "Traceback" not in captured.out
    return lines[0]


def thesis_xy_of_world(points, unit):
    """Blender world/armature-local (x, y, z) -> thesis (x, y) (the thesis's y is local z)."""
    points = np.asarray(points, dtype=float)
    return np.column_stack([points[:, 0], points[:, 2]]) / unit


def assert_whole_stroke(xy, stroke, name):
    """The mesh's vertices reach both ends of the stroke's path: it is exported finished, not as it
    has grown at the current frame."""
    path = stroke[:, :2]
    assert len(xy) > 10
    for end in (path[0], path[-1], path[len(path) // 2]):
        nearest = np.min(np.linalg.norm(xy - end, axis=1))
        assert nearest < CHALK_SLACK, f"{name}: no vertex near {end} (nearest {nearest:.2f})"
    low, high = path.min(axis=0) - CHALK_SLACK, path.max(axis=0) + CHALK_SLACK
    assert np.all(xy >= low) and np.all(xy <= high)


# ---------------------------------------------------------------------------
# draw, end to end

def test_draw_writes_every_file(drawn):
    if drawn["code"] == 1 and drawn["report"].is_file():
        report = json.loads(drawn["report"].read_text())
        pytest.fail(f"draw failed: complete = {[r['metrics']['complete'] for r in report['figures']]}, "
                    f"failed outputs = {report.get('failed_outputs')}")
    assert drawn["code"] == 0
    for kind, path in drawn.items():
        if kind != "code":
            assert path.is_file() and path.stat().st_size > 0, kind
    assert not drawn["blend"].with_suffix(".blend1").exists()


def test_blend_reopens_with_rig_actions_and_traces(drawn, alphabet):
    bpy.ops.wm.open_mainfile(filepath=str(drawn["blend"]), load_ui=False)
    try:
        rigs = [o for o in bpy.data.objects if o.type == 'ARMATURE' and "armrl_rig" in o]
        assert len(rigs) == 1
        rig = json.loads(rigs[0]["armrl_rig"])
        assert rig["id"] == "arm4"
        records = {r["figure"]["name"]: r for r in alphabet["figures"]}
        actions = {a["armrl_figure"]: a for a in bpy.data.actions if a.get("armrl_role") == "action"}
        assert set(actions) == set(FIGURES)
        start = 1
        for name in FIGURES:
            action, record = actions[name], records[name]
            assert action["armrl_actions"] == record["actions"]
            assert action["armrl_start_frame"] == start
            assert action["armrl_frames_per_action"] == FPA
            assert action["armrl_seed"] == SEED == record["seed"]
            assert json.loads(action["armrl_params"]) == record["params"]
            start += len(record["actions"]) * FPA + GAP
        strips = [s for t in rigs[0].animation_data.nla_tracks for s in t.strips]
        assert sorted(s.action["armrl_figure"] for s in strips) == sorted(FIGURES)
        traces = [o for o in bpy.data.objects if o.get("armrl_role") == "trace"]
        assert traces and {t["armrl_figure"] for t in traces} <= set(FIGURES)
        assert all(t.type == 'CURVE' and t.parent == rigs[0] for t in traces)
        scene = bpy.context.scene
        assert scene.frame_end == start - GAP
    finally:
        bpy.ops.wm.read_homefile(use_empty=True)


def test_bvh_holds_the_rigs_bones_over_the_whole_timeline(drawn):
    text = drawn["bvh"].read_text()
    report = json.loads(drawn["report"].read_text())
    assert text.startswith("HIERARCHY\nROOT shoulder_roll") and "JOINT forearm" in text
    assert f"Frames: {report['frame_end']}\n" in text  # frames 1 to the end, one line each
    assert len(text.split("MOTION\n")[1].splitlines()) == 2 + report["frame_end"]
    assert report["outputs"]["bvh"] == str(drawn["bvh"])


def test_fbx_reimports_an_animated_armature_and_whole_traces(drawn, strokes, unit):
    bpy.ops.wm.read_homefile(use_empty=True)
    assert len(bpy.data.objects) == 0
    bpy.ops.import_scene.fbx(filepath=str(drawn["fbx"]))
    armatures = [o for o in bpy.data.objects if o.type == 'ARMATURE']
    assert len(armatures) == 1
    arm = armatures[0]
    assert arm.animation_data is not None and arm.animation_data.action is not None
    # One take of the whole timeline, figure after figure, as the .blend plays it.
    report = json.loads(drawn["report"].read_text())
    keyed = [p.co[0] for c in fcurves_of(arm.animation_data.action) for p in c.keyframe_points]
    assert max(keyed) - min(keyed) >= report["frame_end"] - 2
    bpy.context.view_layer.update()
    for name, stroke in strokes.items():
        obj = bpy.data.objects.get(name)
        assert obj is not None and obj.type == 'MESH', sorted(o.name for o in bpy.data.objects)
        world = np.array([tuple(obj.matrix_world @ v.co) for v in obj.data.vertices])
        assert_whole_stroke(thesis_xy_of_world(world, unit), stroke, name)
        # where the tip touched the board: thesis z (local y = -unit * z) near the stroke's
        assert np.allclose(-world[:, 1] / unit, stroke[:, 2].mean(), atol=CHALK_SLACK)
    bpy.ops.wm.read_homefile(use_empty=True)


def _glb_document(path: Path):
    data = path.read_bytes()
    assert data[:4] == b"glTF"
    length, kind = struct.unpack_from("<I4s", data, 12)
    assert kind == b"JSON"
    doc = json.loads(data[20:20 + length])
    offset = 20 + length
    blength, bkind = struct.unpack_from("<I4s", data, offset)
    assert bkind == b"BIN\x00"
    return doc, data[offset + 8: offset + 8 + blength]


def _glb_positions(doc, binary, mesh):
    accessor = doc["accessors"][mesh["primitives"][0]["attributes"]["POSITION"]]
    view = doc["bufferViews"][accessor["bufferView"]]
    start = view.get("byteOffset", 0) + accessor.get("byteOffset", 0)
    stride = view.get("byteStride", 12)
    assert accessor["componentType"] == 5126 and accessor["type"] == "VEC3"
    rows = [struct.unpack_from("<3f", binary, start + i * stride) for i in range(accessor["count"])]
    return np.array(rows)


def test_glb_holds_the_whole_traces_as_meshes(drawn, strokes, unit):
    doc, binary = _glb_document(drawn["glb"])
    meshes = {m["name"]: m for m in doc.get("meshes", [])}
    nodes = {n["name"]: n for n in doc.get("nodes", [])}
    assert len(doc.get("animations", [])) == 1  # the whole timeline: the alphabet plays in order
    assert "ArmatureRL" in nodes and {"humerus", "forearm"} <= set(nodes)
    for name, stroke in strokes.items():
        assert name in meshes and name in nodes, sorted(meshes)
        assert meshes[name]["primitives"], f"{name} has no primitives"
        gltf = _glb_positions(doc, binary, meshes[name])
        # glTF is Y up: (x, y, z) is Blender's (x, z, -y), so thesis (x, y) is (x, y) / unit
        assert_whole_stroke(gltf[:, :2] / unit, stroke, name)


def _scene_state():
    layer = bpy.context.view_layer
    blocks = {kind: sorted((b.name, b.users) for b in getattr(bpy.data, kind))
              for kind in ("objects", "meshes", "curves", "materials", "actions", "collections", "armatures")}
    objects = sorted((o.name, o.type, o.parent.name if o.parent else None, o.select_get(), o.hide_select,
                      o.data.name if o.data else None, tuple(c.name for c in o.users_collection))
                     for o in bpy.data.objects)
    traces = {}
    for curve in bpy.data.curves:
        ad = curve.animation_data
        traces[curve.name] = (curve.bevel_factor_end, ad.action.name if ad and ad.action else None)
    return blocks, objects, traces, (layer.objects.active.name if layer.objects.active else None,
                                     bpy.context.scene.frame_current)


def test_exports_leave_the_scene_as_it_was(export, drawn, tmp_path):
    bpy.ops.wm.open_mainfile(filepath=str(drawn["blend"]), load_ui=False)
    try:
        scene = bpy.context.scene
        trace = max((o for o in bpy.data.objects if o.get("armrl_role") == "trace"),
                    key=lambda o: o["armrl_last_frame"] - o["armrl_first_frame"])
        first, last = trace["armrl_first_frame"], trace["armrl_last_frame"]
        scene.frame_set(int(np.ceil(first + 0.2 * (last - first))))  # the stroke half drawn
        arm = next(o for o in bpy.data.objects if o.type == 'ARMATURE' and "armrl_rig" in o)
        before = _scene_state()
        export.export_glb(tmp_path / "again.glb", arm)
        assert _scene_state() == before
        export.export_fbx(tmp_path / "again.fbx", arm)
        assert _scene_state() == before
        # the traces still grow: the stroke is part drawn again
        evaluated = trace.evaluated_get(bpy.context.evaluated_depsgraph_get())
        assert 0.0 < evaluated.data.bevel_factor_end < 1.0
    finally:
        bpy.ops.wm.read_homefile(use_empty=True)


def test_render_is_an_image_of_the_requested_size(drawn):
    path = drawn["render"]
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    image = bpy.data.images.load(str(path))
    try:
        assert tuple(image.size) == SIZE
        pixels = np.empty(SIZE[0] * SIZE[1] * 4, dtype=np.float32)
        image.pixels.foreach_get(pixels)
    finally:
        bpy.data.images.remove(image)
    rgb = pixels.reshape(-1, 4)[:, :3]
    assert rgb.std(axis=0).max() > 0.02  # not one flat colour
    assert len(np.unique(np.round(rgb, 2), axis=0)) > 3


def test_reports_and_alphabet_agree(prefix, drawn, alphabet):
    report = json.loads(drawn["report"].read_text())
    assert report["command"] == "draw"
    assert report["bake"]["timing"] == "FRAMES"
    assert report["bake"]["frames_per_action"] == FPA and report["bake"]["gap_frames"] == GAP
    assert [r["figure"]["name"] for r in alphabet["figures"]] == list(FIGURES)
    assert [r["figure"]["name"] for r in report["figures"]] == list(FIGURES)
    for mine, theirs in zip(report["figures"], alphabet["figures"]):
        assert mine["actions"] == theirs["actions"]
        assert mine["metrics"] == theirs["metrics"]
        assert mine["poses"] == theirs["poses"]
    assert set(report["outputs"]) >= {"blend", "fbx", "glb", "render", "alphabet", "report_md", "curves"}
    assert Path(report["outputs"]["blend"]) == drawn["blend"].resolve()
    markdown = drawn["report_md"].read_text()
    for record in alphabet["figures"]:
        row = next(line for line in markdown.splitlines() if line.startswith(f"| {record['figure']['name']} |"))
        assert f"`{record['actions']}`" in row
        assert f"{record['metrics']['max_vertex_error']:.2f}" in row
        assert f"| {record['metrics']['steps']} |" in row
    # the engine's own reader takes the alphabet back
    records = importlib.import_module(prefix + ".armature_rl.files.records")
    assert [r["actions"] for r in records.load_alphabet(drawn["save_alphabet"])] == \
        [r["actions"] for r in alphabet["figures"]]


def test_curves_svg_is_xml(drawn):
    root = ET.parse(drawn["curves"]).getroot()
    assert root.tag.endswith("svg")
    assert len(list(root.iter())) > 5


# ---------------------------------------------------------------------------
# bake and render on the drawn file

def test_bake_onto_the_drawn_file(batch, drawn, alphabet, tmp_path, capfd):
    out = tmp_path / "baked.blend"
    code = run(batch, "bake", "--from", drawn["save_alphabet"], "--blend", drawn["blend"], "--out", out,
               "--figures", "vline", "--motion", "learned", "--timing", "FRAMES", "--frames-per-action", 2, "--gap-frames", 0,
               "--bvh", tmp_path / "baked.bvh")
    captured = capfd.readouterr()
    assert code == 0, captured.err
    assert "vline" in captured.out and "wrote blend" in captured.out and "wrote bvh" in captured.out
    vline_actions = next(r for r in json.loads(drawn["save_alphabet"].read_text())["figures"]
                         if r["figure"]["name"] == "vline")["actions"]
    assert f"Frames: {1 + 2 * len(vline_actions)}\n" in (tmp_path / "baked.bvh").read_text()
    bpy.ops.wm.open_mainfile(filepath=str(out), load_ui=False)
    try:
        arm = next(o for o in bpy.data.objects if o.type == 'ARMATURE' and "armrl_rig" in o)
        strips = [s for t in arm.animation_data.nla_tracks for s in t.strips]
        assert [s.action["armrl_figure"] for s in strips] == ["vline"]
        assert strips[0].action["armrl_frames_per_action"] == 2
        vline = next(r for r in alphabet["figures"] if r["figure"]["name"] == "vline")
        assert bpy.context.scene.frame_end == 1 + 2 * len(vline["actions"])
        # the quarter circle is no longer on the track: its trace went with it
        traces = [o["armrl_figure"] for o in bpy.data.objects if o.get("armrl_role") == "trace"]
        assert set(traces) <= {"vline"}
    finally:
        bpy.ops.wm.read_homefile(use_empty=True)


def test_bake_refuses_an_alphabet_of_another_geometry(batch, drawn, tmp_path, capfd):
    document = json.loads(drawn["save_alphabet"].read_text())
    for record in document["figures"]:
        record["rig"]["links"] = [80.0, 50.0]
    other = tmp_path / "other.json"
    other.write_text(json.dumps(document))
    out = tmp_path / "baked.blend"
    line = one_error_line(capfd, run(batch, "bake", "--from", other, "--blend", drawn["blend"], "--out", out))
    assert "learned on rig" in line and "80" in line
    assert not out.exists()


def test_render_command_and_a_short_log(batch, drawn, tmp_path, capfd):
    out = tmp_path / "again.png"
    code = run(batch, "render", "--blend", drawn["blend"], "--out", out, "--width", 40, "--height", 30,
               "--samples", 2, "--frame", 1)
    captured = capfd.readouterr()
    assert code == 0, captured.err
    image = bpy.data.images.load(str(out))
    try:
        assert tuple(image.size) == (40, 30)
    finally:
        bpy.data.images.remove(image)
    assert "wrote render" in captured.out
    # no per-sample status lines ("Fra:1 Mem:... | Sample 1/2") in the log
    assert not [line for line in captured.out.splitlines() if line.startswith("Fra:")]
    workbench = tmp_path / "workbench.png"
    assert run(batch, "render", "--blend", drawn["blend"], "--out", workbench, "--engine", "WORKBENCH",
               "--width", 40, "--height", 30) == 0
    assert workbench.is_file()
    bpy.ops.wm.read_homefile(use_empty=True)


def test_draw_from_an_alphabet_of_other_links(batch, tmp_path, capfd):
    """--from rebuilds the rig the records were learned on (here links 80,50, not the preset's)."""
    learned = tmp_path / "links.json"
    code = run(batch, "draw", "--figures", "quartercircle", "--episodes", EPISODES, "--links", "80,50",
               "--blend", tmp_path / "first.blend", "--save-alphabet", learned)
    assert code in (0, 1), capfd.readouterr().err
    capfd.readouterr()
    complete = json.loads(learned.read_text())["figures"][0]["metrics"]["complete"]
    again = tmp_path / "again.blend"
    code = run(batch, "draw", "--from", learned, "--blend", again)
    captured = capfd.readouterr()
    assert code == (0 if complete else 1) and "Traceback" not in captured.err, captured.err
    bpy.ops.wm.open_mainfile(filepath=str(again), load_ui=False)
    try:
        arm = next(o for o in bpy.data.objects if o.type == 'ARMATURE' and "armrl_rig" in o)
        assert sorted(json.loads(arm["armrl_rig"])["links"].values()) == [50.0, 80.0]
    finally:
        bpy.ops.wm.read_homefile(use_empty=True)
    # --links that contradict the records are refused
    line = one_error_line(capfd, run(batch, "draw", "--from", learned, "--links", "85,55",
                                     "--blend", tmp_path / "third.blend"))
    assert "learned on rig" in line


def test_draw_with_a_figure_not_completed_writes_and_fails(batch, tmp_path, capfd):
    files = {"blend": tmp_path / "x.blend", "report": tmp_path / "x.json", "save-alphabet": tmp_path / "a.json",
             "glb": tmp_path / "x.glb"}
    options = [str(a) for kind, path in files.items() for a in (f"--{kind}", path)]
    # The thesis's learner with one episode and no restart (fine's second ways and the segments' second
    # way would complete it): the figure is not reached.
    code = run(batch, "draw", "--figures", "quartercircle", "--preset", "thesis", "--episodes", 1, "--restarts", 0,
               *options)
    captured = capfd.readouterr()
    assert code == 1, captured.err
    assert "not completed: quartercircle" in captured.err
    assert all(path.is_file() for path in files.values())
    report = json.loads(files["report"].read_text())
    assert report["figures"][0]["metrics"]["complete"] is False


# ---------------------------------------------------------------------------
# user mistakes: exit 2, one line on stderr, nothing touched

def test_unknown_figure_lists_the_known_ones(batch, tmp_path, capfd):
    line = one_error_line(capfd, run(batch, "draw", "--figures", "pentagram", "--blend", tmp_path / "x.blend"))
    assert "pentagram" in line and "quartercircle" in line and "circle" in line
    assert not (tmp_path / "x.blend").exists()


def test_missing_from_file(batch, drawn, tmp_path, capfd):
    line = one_error_line(capfd, run(batch, "bake", "--from", tmp_path / "nope.json", "--blend", drawn["blend"],
                                     "--out", tmp_path / "o.blend"))
    assert "nope.json" in line
    line = one_error_line(capfd, run(batch, "draw", "--from", tmp_path / "nope.json",
                                     "--blend", tmp_path / "o.blend"))
    assert "nope.json" in line


def test_bake_needs_blend(batch, drawn, tmp_path, capfd):
    line = one_error_line(capfd, run(batch, "bake", "--from", drawn["save_alphabet"], "--out", tmp_path / "o.blend"))
    assert "--blend" in line
    line = one_error_line(capfd, run(batch, "bake", "--from", drawn["save_alphabet"],
                                     "--blend", tmp_path / "none.blend", "--out", tmp_path / "o.blend"))
    assert "none.blend" in line


@pytest.mark.parametrize("command", ["draw", "bake", "render"])
def test_existing_output_is_left_alone_without_force(batch, drawn, tmp_path, capfd, command):
    existing = tmp_path / ("taken.png" if command == "render" else "taken.blend")
    existing.write_bytes(b"do not touch \x00\x01")
    argv = {
        "draw": ["draw", "--figures", "quartercircle", "--blend", existing],
        "bake": ["bake", "--from", drawn["save_alphabet"], "--blend", drawn["blend"], "--out", existing],
        "render": ["render", "--blend", drawn["blend"], "--out", existing],
    }[command]
    line = one_error_line(capfd, run(batch, *argv))
    assert "exists" in line and "--force" in line
    assert existing.read_bytes() == b"do not touch \x00\x01"


def test_existing_text_output_is_left_alone(batch, tmp_path, capfd):
    report = tmp_path / "r.json"
    report.write_text("mine")
    line = one_error_line(capfd, run(batch, "draw", "--figures", "quartercircle", "--blend", tmp_path / "x.blend",
                                     "--report", report))
    assert "exists" in line
    assert report.read_text() == "mine" and not (tmp_path / "x.blend").exists()


@pytest.mark.parametrize("argv, words", [
    (["--blend", "{missing}/x.blend"], ["does not exist"]),
    (["--blend", "{tmp}/x.blend", "--glb", "{missing}/x.glb"], ["does not exist"]),
    (["--blend", "{tmp}/x.blend", "--frames-per-action", "0"], ["--frames-per-action 0", "from 1 to 1000"]),
    (["--blend", "{tmp}/x.blend", "--timing", "FRAMES", "--interpolation", "BEZIER"],
     ["--timing, --interpolation apply to the learned motion", "--motion learned"]),
    (["--blend", "{tmp}/x.blend", "--seed", "abc"], ["--seed", "abc"]),
    (["--blend", "{tmp}/x.blend", "--glb", "{tmp}/x.fbx"], [".glb"]),
    (["--blend", "{tmp}/x.txt"], [".blend"]),
    (["--blend", "{tmp}/x.blend", "--render", "{tmp}/x.png", "--width", "0"], ["--width"]),
    (["--blend", "{tmp}/x.blend", "--report", "{tmp}/same.json", "--save-alphabet", "{tmp}/same.json"],
     ["same file"]),
    (["--blend", "{tmp}/x.blend", "--from", "{tmp}/a.json", "--curves", "{tmp}/c.svg"], ["--curves"]),
    (["--blend", "{tmp}/x.blend", "--render", "{tmp}/x.png", "--width", "99999999999"], ["--width", "16384"]),
    (["--blend", "{tmp}/x.blend", "--samples", "4294967296"], ["--samples"]),
    (["--blend", "{tmp}/x.blend", "--speed", "0"], ["--speed 0", "[1, 100000]"]),
    (["--blend", "{tmp}/x.blend", "--video", "{tmp}/v.mp4", "--video-step", "0"], ["--video-step"]),
    (["--blend", "{tmp}/x.blend", "--video-figure", "circle"], ["--video"]),
    (["--blend", "{tmp}/x.blend", "--video", "{tmp}/v.mp4", "--video-figure", "circle"], ["not among"]),
    (["--blend", "{tmp}/x.blend", "--sheet", "{tmp}/s.jpg"], [".png"]),
])
def test_bad_draw_arguments(batch, tmp_path, capfd, argv, words):
    argv = [a.format(tmp=tmp_path, missing=tmp_path / "missing") for a in argv]
    line = one_error_line(capfd, run(batch, "draw", "--figures", "quartercircle", *argv))
    for word in words:
        assert word in line
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_render_refuses_a_frame_outside_the_animation(batch, drawn, tmp_path, capfd):
    line = one_error_line(capfd, run(batch, "render", "--blend", drawn["blend"], "--out", tmp_path / "f.png",
                                     "--frame", "99999"))
    assert "outside" in line and not (tmp_path / "f.png").exists()


def test_relative_paths_mean_the_folder_the_command_ran_in(batch, drawn, tmp_path, monkeypatch):
    """Opening a .blend elsewhere must not move a relative output (Blender resolves // against the file)."""
    monkeypatch.chdir(tmp_path)
    assert run(batch, "bake", "--from", drawn["save_alphabet"], "--blend", drawn["blend"], "--out", "here.blend") == 0
    assert (tmp_path / "here.blend").is_file()


def test_help_prints_usage(batch, capfd):
    for argv, word in ((["--help"], "draw"), (["draw", "--help"], "--frames-per-action"),
                       (["bake", "--help"], "--out"), (["render", "--help"], "--engine")):
        code = run(batch, *argv)
        captured = capfd.readouterr()
        assert code == 0 and "usage:" in captured.out and word in captured.out, argv
        assert captured.err == ""


# ---------------------------------------------------------------------------
# registration (last: it disables and enables the add-on again)

def test_cli_command_registered_while_enabled(prefix, batch):
    assert hasattr(bpy.utils, "register_cli_command")
    assert batch._handle is not None
    for _ in range(2):
        addon_utils.disable(prefix, default_set=True)
        assert importlib.import_module(prefix + ".batch")._handle is None
        reenable(prefix)
        assert importlib.import_module(prefix + ".batch")._handle is not None
    assert hasattr(bpy.types.Scene, "armrl")  # the rest of the add-on is back too


# ---------------------------------------------------------------------------
# files open as they were made (issue 11)

def test_the_drawn_blend_is_an_armature_rl_scene_for_the_panel(drawn):
    assert drawn["code"] == 0
    bpy.ops.wm.open_mainfile(filepath=str(drawn["blend"]))
    props = bpy.context.scene.armrl
    assert props.armature is not None and props.armature.get("armrl_rig")
    assert [item.name for item in props.alphabet] == list(FIGURES)
    assert all(item.frame_end > item.frame_start > 0 for item in props.alphabet)
    assert props.episodes == int(EPISODES) and props.seed == SEED
    assert props.timing == "FRAMES" and props.frames_per_action == FPA and props.gap_frames == GAP
    # So Train, Bake and Preview work on it as they are, with no second rig.
    active = props.alphabet[props.alphabet_index]
    assert bpy.ops.armrl.preview(at='END') == {'FINISHED'}
    assert bpy.context.scene.frame_current == active.frame_end  # the baked figure's own last frame
    assert bpy.ops.armrl.bake(all_figures=True) == {'FINISHED'}
    assert len([o for o in bpy.data.objects if o.type == 'ARMATURE']) == 1
    strips = props.armature.animation_data.nla_tracks["Armature RL"].strips
    assert [s.action["armrl_figure"] for s in strips] == list(FIGURES)


def test_the_fbx_is_one_take_over_the_whole_timeline(drawn):
    bpy.ops.wm.open_mainfile(filepath=str(drawn["blend"]))
    first, last = bpy.context.scene.frame_start, bpy.context.scene.frame_end
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.import_scene.fbx(filepath=str(drawn["fbx"]), anim_offset=0.0)
    armature_actions = [a for a in bpy.data.actions if a.name.startswith("ArmatureRL")]
    assert len(armature_actions) == 1
    start, end = armature_actions[0].frame_range
    assert start == pytest.approx(first, abs=1) and end == pytest.approx(last, abs=1)


def test_the_svg_holds_what_the_chalk_drew_per_figure(drawn, alphabet):
    root = ET.parse(drawn["svg"]).getroot()
    groups = {g.get("id"): g for g in root.iter("{http://www.w3.org/2000/svg}g")}
    assert set(groups) == set(FIGURES)
    vline = [p for p in groups["vline"].iter("{http://www.w3.org/2000/svg}polyline")]
    assert vline, "the vertical line touches the board, so it has strokes"
    points = np.array([[float(c) for c in pair.split(",")] for p in vline for pair in p.get("points").split()])
    # Near thesis x = 55, where the vertical line is, which a viewer behind the character sees on the left.
    assert np.all(np.abs(points[:, 0] + 55.0) < 15.0)


def test_the_contact_sheet_has_a_tile_per_figure(drawn):
    """A tile per figure side by side, each a picture (not blank) of its own figure (not another's)."""
    image = bpy.data.images.load(str(drawn["sheet"]), check_existing=False)
    try:
        width, height = image.size
        pixels = np.empty(width * height * 4, dtype=np.float32)
        image.pixels.foreach_get(pixels)
    finally:
        bpy.data.images.remove(image)
    tile = (SIZE[0] // 3, SIZE[1] // 3)
    assert (width, height) == (tile[0] * len(FIGURES), tile[1])
    rgb = pixels.reshape(height, width, 4)[:, :, :3]
    tiles = [rgb[:, k * tile[0]:(k + 1) * tile[0]] for k in range(len(FIGURES))]
    for k, picture in enumerate(tiles):
        # Not blank: the render (board, body, chalk, label) varies across the tile.
        assert picture.std() > 0.02 and np.ptp(picture) > 0.2, (FIGURES[k], picture.std())
    # Each tile its own figure: the chalk and the label differ from tile to tile.
    for a in range(len(tiles)):
        for b in range(a + 1, len(tiles)):
            assert np.abs(tiles[a] - tiles[b]).max() > 0.1, (FIGURES[a], FIGURES[b])


def test_baking_more_figures_onto_a_blend_keeps_every_guide(batch, drawn, tmp_path, prefix):
    """The .blend has the guides of its two figures; baking a third adds its guide and keeps the others."""
    engine = importlib.import_module(prefix + ".armature_rl.files.records")
    figures = importlib.import_module(prefix + ".armature_rl.drawing.figures")
    rig = importlib.import_module(prefix + ".armature_rl.core.rig_file").load_rig("arm4")
    job = importlib.import_module(prefix + ".armature_rl.drawing.job")
    params = importlib.import_module(prefix + ".armature_rl.core.params").LearningParams(solver="planner")
    world = importlib.import_module(prefix + ".armature_rl.core.world").GridWorld(rig)
    record = engine.figure_record(job.learn_figure(world, figures.load_figure("hline"), params), rig)
    single = tmp_path / "hline.json"
    single.write_text(engine.dumps(record))  # one record, as learn --json writes it
    out = tmp_path / "more.blend"
    assert run(batch, "bake", "--from", single, "--blend", drawn["blend"], "--out", out) == 0
    bpy.ops.wm.open_mainfile(filepath=str(out))
    guides = sorted(o["armrl_figure"] for o in bpy.data.objects if o.get("armrl_role") == "guide")
    assert guides == sorted([*FIGURES, "hline"])


def test_a_log_gets_a_line_per_figure(batch, tmp_path, capfd):
    code = run(batch, "learn", "--preset", "tuned", "--alphabet", "--solver", "planner", "--out", tmp_path / "a.json")
    err = capfd.readouterr().err
    assert code == 0
    assert [line.split()[1] for line in err.splitlines() if line.startswith("learning ")] == \
        ["circle", "semicircle", "quartercircle", "hline", "vline", "sline", "bsline"]
