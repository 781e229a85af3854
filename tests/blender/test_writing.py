"""``blender --command armature_rl write`` end to end against real Blender (the installed
extension's batch `main`): a short word learned, baked, its chalk laid only where the pen is
down, saved, and its record and SVG written.

One ``write "HI"`` is made for the module; its .blend is then reopened and read back.  The
chalk is checked against the record the command wrote: each stroke of chalk lies within the
frames where the record's pen is down (from the pen flags and the frames the bake gave each
pose) and within 1.5 thesis units of the text's strokes, and there is one stroke of chalk per
pen-down run that touches the board.
"""

from __future__ import annotations

import importlib
import json
import xml.etree.ElementTree as ET

import bpy
import numpy as np
import pytest

from .conftest import Modules

TEXT = "HI"
SEED = 0
NEAR = 1.5  # thesis units: the chalk's distance from the text's strokes
SVG = "{http://www.w3.org/2000/svg}"


@pytest.fixture(scope="module")
def prefix(addon):
    return addon


@pytest.fixture(scope="module")
def engine(prefix):
    """The installed copy's engine modules by name: ``engine("chalk")``."""
    return lambda name: getattr(Modules(f"{prefix}.armature_rl"), name)


@pytest.fixture(scope="module")
def written(prefix, tmp_path_factory):
    """One ``write "HI"`` with a .blend, an SVG, the record and a report; {kind: path} and the exit code."""
    bpy.context.preferences.filepaths.save_version = 0
    batch = importlib.import_module(prefix + ".batch")
    out = tmp_path_factory.mktemp("write")
    files = {"blend": out / "hi.blend", "svg": out / "hi.svg", "json": out / "hi.json", "report": out / "report.json",
             "bvh": out / "hi.bvh"}
    options = [value for kind, path in files.items() for value in (f"--{kind}", str(path))]
    code = batch.main(["write", TEXT, "--seed", str(SEED), "--motion", "learned", *options])  # the learned keys
    bpy.ops.wm.read_homefile(use_empty=True)
    return {"code": code, **files}


@pytest.fixture(scope="module")
def record(written):
    return json.loads(written["json"].read_text())


@pytest.fixture(scope="module")
def rig(engine, record):
    return engine("records").record_rig(record, engine("rig_file").load_rig("arm4"))


@pytest.fixture(scope="module")
def scene(written, prefix, rig):
    """What the reopened .blend holds: its traces (name, first and last frame, points in the thesis
    frame), its action's armrl_* properties, its alphabet's record and the scene's frame rate."""
    convention = importlib.import_module(prefix + ".scene.convention")
    bpy.ops.wm.open_mainfile(filepath=str(written["blend"]), load_ui=False)
    try:
        traces = sorted(
            ({"name": o.name, "figure": o["armrl_figure"], "stroke": o["armrl_stroke"],
              "first": float(o["armrl_first_frame"]), "last": float(o["armrl_last_frame"]),
              "type": o.type, "parent": o.parent.name if o.parent else None,
              "points": convention.to_thesis([p.co[:3] for p in o.data.splines[0].points], rig.unit)}
             for o in bpy.data.objects if o.get("armrl_role") == "trace"), key=lambda t: t["first"])
        actions = [{key: a[key] for key in a.keys() if key.startswith("armrl_")}
                   for a in bpy.data.actions if a.get("armrl_role") == "action"]
        rigs = [o.name for o in bpy.data.objects if o.type == 'ARMATURE' and "armrl_rig" in o]
        props = bpy.context.scene.armrl
        alphabet = {item.name: (json.loads(item.record_json), item.frame_start, item.frame_end)
                    for item in props.alphabet}
        render = bpy.context.scene.render
        fps = render.fps / render.fps_base
        frames = (bpy.context.scene.frame_start, bpy.context.scene.frame_end)
    finally:
        bpy.ops.wm.read_homefile(use_empty=True)
    return {"traces": traces, "actions": actions, "rigs": rigs, "alphabet": alphabet, "fps": fps, "frames": frames}


@pytest.fixture(scope="module")
def pose_frames(prefix, scene, record, rig):
    """The frame of each pose, as the bake timed it (from the action's armrl_* properties)."""
    timeline = importlib.import_module(prefix + ".armature_rl.motion.timeline")
    records = importlib.import_module(prefix + ".armature_rl.files.records")
    (action,) = scene["actions"]
    options = timeline.BakeOptions(timing=action["armrl_timing"], speed=action["armrl_speed"],
                                   frames_per_action=action["armrl_frames_per_action"])
    poses = np.array(record["poses"], dtype=float)
    return action["armrl_start_frame"] + timeline.pose_frames(rig, poses, options, scene["fps"], records.FigureRecord(record))


def pen_down_spans(pen, frames) -> list:
    """(first frame, last frame, first pose, last pose) of each run of moves with the pen down
    (a move is down when the poses at both its ends are)."""
    spans, begin = [], None
    moves = [a and b for a, b in zip(pen[:-1], pen[1:])] + [False]
    for k, down in enumerate(moves):
        if down and begin is None:
            begin = k
        elif not down and begin is not None:
            spans.append((float(frames[begin]), float(frames[k]), begin, k))
            begin = None
    return spans


def ideal_segments(record):
    """The text's strokes as board-plane segments (starts, ends)."""
    strokes = [np.asarray(s, dtype=float)[:, :2] for letter in record["letters"] for s in letter["strokes"]]
    return np.concatenate([s[:-1] for s in strokes]), np.concatenate([s[1:] for s in strokes])


def test_write_makes_every_file(written, record):
    assert written["code"] == 0
    for kind in ("blend", "svg", "json", "report", "bvh"):
        assert written[kind].is_file() and written[kind].stat().st_size > 0, kind
    assert not written["blend"].with_suffix(".blend1").exists()
    assert record["text"] == TEXT and record["metrics"]["complete"] is True
    assert len(record["pen"]) == len(record["actions"]) + 1
    report = json.loads(written["report"].read_text())
    assert report["command"] == "write" and report["failed_outputs"] == []
    assert [r["actions"] for r in report["figures"]] == [record["actions"]]


def test_the_blend_reopens_with_the_rig_its_action_and_the_record(scene, record):
    assert len(scene["rigs"]) == 1
    (action,) = scene["actions"]
    assert action["armrl_figure"] == record["figure"]["name"] == TEXT
    assert action["armrl_actions"] == record["actions"]
    assert action["armrl_seed"] == SEED == record["seed"]
    assert json.loads(action["armrl_params"]) == record["params"]
    assert action["armrl_start_frame"] == 1 and action["armrl_timing"] == "HUMAN"
    stored, first, last = scene["alphabet"][TEXT]
    assert stored["pen"] == record["pen"] and stored["actions"] == record["actions"]  # the pen is kept to bake again
    assert (first, last) == scene["frames"]


def test_the_bake_times_the_poses_as_the_scene_says(scene, pose_frames):
    _, first, last = scene["alphabet"][TEXT]
    assert pose_frames[0] == first
    assert last == int(np.ceil(pose_frames[-1] - 1e-9))


def test_chalk_only_where_the_pen_is_down(scene, record, pose_frames):
    traces = scene["traces"]
    spans = pen_down_spans(record["pen"], pose_frames)
    assert traces and spans
    for trace in traces:
        assert trace["figure"] == TEXT and trace["type"] == 'CURVE' and trace["parent"] == scene["rigs"][0]
        inside = [s for s in spans if s[0] - 1e-6 <= trace["first"] <= trace["last"] <= s[1] + 1e-6]
        assert len(inside) == 1, (trace["name"], trace["first"], trace["last"], spans)
    # One stroke of chalk per pen-down run: no run draws twice, none is left out.
    owners = [next(k for k, s in enumerate(spans) if s[0] - 1e-6 <= t["first"] <= s[1] + 1e-6) for t in traces]
    assert owners == sorted(set(owners))


def test_as_many_chalk_strokes_as_pen_down_runs_touching_the_board(scene, record, pose_frames, rig, engine):
    drawing = engine("chalk")
    k = drawing.SAMPLES_PER_STEP
    poses = np.array(record["poses"], dtype=float)
    contact = record["params"]["contact"]
    touching = 0
    for _first, _last, begin, end in pen_down_spans(record["pen"], pose_frames):
        hand = rig.forward_kinematics(drawing.interpolated_poses(poses[begin:end + 1], k))
        touching += bool(np.any(np.abs(hand[:, 2] - rig.board_z) <= contact))
    strokes = sum(len(letter["strokes"]) for letter in record["letters"])
    assert len(scene["traces"]) == touching == strokes == 4  # H three strokes, I one


def test_the_chalk_lies_on_the_texts_strokes(scene, record, rig, engine):
    distances = engine("chalk").distances_to_segments
    starts, ends = ideal_segments(record)
    contact = record["params"]["contact"]
    chalk = []
    for trace in scene["traces"]:
        points = trace["points"]
        assert len(points) >= 2
        assert np.all(np.abs(points[:, 2] - rig.board_z) <= contact + 1e-3), trace["name"]  # on the board
        assert distances(points[:, :2], starts, ends).max() <= NEAR, trace["name"]
        chalk.append(points[:, :2])
    # And the whole text is drawn: every point of its strokes near the chalk.
    path_starts = np.concatenate([c[:-1] for c in chalk])
    path_ends = np.concatenate([c[1:] for c in chalk])
    ideal = np.concatenate([np.asarray(s, dtype=float)[:, :2]
                            for letter in record["letters"] for s in letter["strokes"]])
    assert distances(ideal, path_starts, path_ends).max() <= NEAR


def test_the_svg_draws_the_pen_down_strokes_as_read_from_behind(written, scene, record, engine):
    root = ET.parse(written["svg"]).getroot()
    assert root.tag == f"{SVG}svg"
    (group,) = root.iter(f"{SVG}g")
    assert group.get("id") == TEXT
    lines = [np.array([[float(v) for v in pair.split(",")] for pair in p.get("points").split()])
             for p in group.iter(f"{SVG}polyline")]
    assert len(lines) == len(scene["traces"])
    starts, ends = ideal_segments(record)
    for line in lines:
        # SVG (x, y) is the board read from behind the character: thesis (-x, -y).
        thesis = line * [-1.0, -1.0]
        assert engine("chalk").distances_to_segments(thesis, starts, ends).max() <= NEAR
