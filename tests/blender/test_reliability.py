"""Reliability of the add-on in real Blender: bad input is a report and loses
nothing; undo and reload are safe; big alphabets and long strings stay within memory.

Through the installed copy (`bpy.ops.armrl.*`, ``bl_ext.<repo>.armature_rl``).
What test_operators.py already checks (a deleted rig or board, the basic bad
alphabet files, undo of a bake and a training) and test_training.py (cancel,
errors half way, a deleted rig during training) is not repeated.
"""

from __future__ import annotations

import json
import random
from pathlib import Path

import addon_utils
import bpy
import numpy as np
import pytest
from _helpers import (create_rig, is_training, op_error, our_actions, props, reenable, scene_state,
                      traces_of_scene, train)

def rss_mb() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    raise AssertionError("no VmRSS")


@pytest.fixture
def user_presets(ext):
    """The extension's user preset folder; files written there are removed afterwards."""
    folder = Path(bpy.utils.extension_path_user(ext.module, path="presets", create=True))
    written = []

    def write(kind, name, data):
        (folder / kind).mkdir(exist_ok=True)
        path = folder / kind / f"{name}.json"
        path.write_text(json.dumps(data))
        written.append(path)
        return path

    yield write
    for path in written:
        path.unlink(missing_ok=True)


# -- unknown names, out of reach, ranges -------------------------------------------------
def test_a_vanished_user_preset_is_a_message_listing_the_known_ones(ext, user_presets):
    figure = user_presets("figures", "mine", {"name": "mine", "kind": "polyline", "points": [[0, -90], [20, -90]]})
    rig = user_presets("rigs", "myarm", json.loads(json.dumps(
        ext.engine.rig_file.load_rig("arm4").to_dict() | {"id": "myarm"})))
    create_rig()
    props().figure = "mine"
    props().solver = 'planner'
    assert props().figure == "mine"
    figure.unlink()  # removed from the user folder while the file still names it
    error = op_error(bpy.ops.armrl.train)
    assert "unknown figure" in error and "known: bsline, circle, hline" in error, error
    assert "Traceback" not in error and len(props().alphabet) == 0
    assert not is_training(ext)
    props().rig_preset = "myarm"
    rig.unlink()
    error = op_error(bpy.ops.armrl.create_rig)
    assert "unknown rig" in error and "known: arm2, arm4" in error, error


def test_out_of_reach_user_figure_is_refused_before_training(ext, user_presets):
    user_presets("figures", "far", {"name": "far", "kind": "polyline", "points": [[0, 0], [400, 0]]})
    create_rig()
    train("quartercircle")
    before = scene_state()
    p = props()
    p.figure, p.solver = "far", 'qlearning'
    error = op_error(bpy.ops.armrl.train)
    world = ext.engine.world.GridWorld(ext.rig.rig_of_object(p.armature))
    distance = world.nearest_state([400, 0, 63])[1]
    assert "figure 'far' vertex 2 (400, 0, 63) is out of reach" in error, error
    assert f"{distance:.2f} away" in error and "reaches 140" in error, error
    assert scene_state() == before
    assert not is_training(ext)


# -- alphabet files ---------------------------------------------------------------------------
def test_bad_alphabet_files_keep_the_scene_and_the_saved_file(ext, tmp_path):
    create_rig()
    train("quartercircle")
    train("hline")
    assert bpy.ops.armrl.bake(all_figures=True) == {'FINISHED'}
    good = tmp_path / "good.json"
    assert bpy.ops.armrl.export_alphabet(filepath=str(good)) == {'FINISHED'}
    blend = tmp_path / "kept.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    blend_bytes = blend.read_bytes()
    document = json.loads(good.read_text())
    before = scene_state()

    def variant(change):
        copy = json.loads(json.dumps(document))
        change(copy)
        return json.dumps(copy)

    long_name = "x" * 70
    cases = {
        "not_json.json": ("\x00\x01 not json", "not valid JSON"),
        "empty.json": ("", "not valid JSON at line 1, column 1"),
        "version.json": (variant(lambda d: d.update(version="1")), "unknown alphabet version '1'"),
        "name.json": (variant(lambda d: d["figures"][1]["figure"].update(name=5)),
                      "figures[1].figure.name: expected text, got a number"),
        "steps.json": (variant(lambda d: d["figures"][0]["metrics"].update(steps=10**12)),
                       "figures[0].metrics.steps: must be from 0 to 2147483647"),
        "seed.json": (variant(lambda d: d["figures"][0].update(seed=2**40)), "figures[0].seed: must be from 0"),
        "nan.json": (variant(lambda d: d["figures"][1]["poses"][0].__setitem__(0, float("nan"))),
                     "figures[1].poses[0][0]: expected a finite number"),
        "segments.json": (variant(lambda d: d["figures"][0].update(segments={})),
                          "figures[0].segments: expected a list, got an object"),
        # The first record is good, the second one Blender could not name: nothing is stored.
        "long_name.json": (variant(lambda d: d["figures"][1]["figure"].update(name=long_name)),
                           "longer than Blender's 63 bytes"),
    }
    for name, (content, message) in cases.items():
        bad = tmp_path / name
        bad.write_text(content)
        for replace_all in (False, True):
            error = op_error(bpy.ops.armrl.import_alphabet, filepath=str(bad), replace_all=replace_all)
            assert message in error, (name, error)
            assert "Traceback" not in error, (name, error)
            assert scene_state() == before, name
        assert bad.read_text() == content, name
    assert blend.read_bytes() == blend_bytes
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    assert scene_state() == before


def test_exports_to_unwritable_places_are_messages(ext, tmp_path):
    create_rig()
    train("quartercircle")
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    for target, message in ((blocker / "x.json", "is a file, not a folder"),
                            (tmp_path / "missing" / "x.json", "does not exist")):
        error = op_error(bpy.ops.armrl.export_alphabet, filepath=str(target))
        assert message in error and "Traceback" not in error, error
    error = op_error(bpy.ops.armrl.export_fbx, filepath=str(blocker / "x.fbx"))
    assert "Traceback" not in error, error
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


def test_traces_deleted_by_hand_then_bake_again(ext):
    create_rig()
    train("vline")
    assert bpy.ops.armrl.bake() == {'FINISHED'}
    traces = [o for o in bpy.context.scene.objects if "trace" in o.name]
    count = len(traces)
    assert count
    for obj in traces:
        bpy.data.objects.remove(obj)
    for collection in [c for c in bpy.data.collections if "trace" in c.name.lower()]:
        bpy.data.collections.remove(collection)
    assert bpy.ops.armrl.bake() == {'FINISHED'}
    assert len([o for o in bpy.context.scene.objects if "trace" in o.name]) == count


# -- bake, undo, rebake -------------------------------------------------------------------------
def test_bake_then_undo_restores_the_scene(ext):
    create_rig()
    train("quartercircle")
    train("hline")
    for all_figures in (False, True):
        bpy.ops.ed.undo_push(message="before bake")
        before = scene_state()
        assert bpy.ops.armrl.bake('EXEC_DEFAULT', True, all_figures=all_figures) == {'FINISHED'}
        assert scene_state() != before
        bpy.ops.ed.undo()
        assert scene_state() == before, all_figures


def test_baking_twice_leaves_one_action_per_figure(ext):
    create_rig()
    train("vline")
    train("hline")
    props().alphabet_index = props().alphabet.find("hline")
    for _ in range(2):
        assert bpy.ops.armrl.bake() == {'FINISHED'}
    assert len(our_actions("hline")) == 1 and len(our_actions()) == 1
    for _ in range(2):
        assert bpy.ops.armrl.bake(all_figures=True) == {'FINISHED'}
    assert sorted(a["armrl_figure"] for a in our_actions()) == ["hline", "vline"]
    assert traces_of_scene() == ["hline", "vline"]
    assert [t.name for t in props().armature.animation_data.nla_tracks] == ["Armature RL"]


def test_baking_one_figure_after_all_leaves_no_strip_playing_nothing(ext):
    """Found by the stateful test: the active figure baked after the whole alphabet retired the
    strip's action, and the strip stayed on our track playing nothing (the track, no longer told as
    ours, then stayed beside the next bake-all's own, two tracks named "Armature RL")."""
    obj = create_rig()
    train("vline")
    train("hline")

    def tracks():
        return [(t.name, [s.action.get("armrl_figure") if s.action else None for s in t.strips])
                for t in obj.animation_data.nla_tracks]

    assert bpy.ops.armrl.bake(all_figures=True) == {'FINISHED'}
    assert tracks() == [("Armature RL", ["vline", "hline"])]
    props().alphabet_index = props().alphabet.find("hline")
    assert bpy.ops.armrl.bake() == {'FINISHED'}
    assert tracks() == [("Armature RL", ["vline"])] and obj.animation_data.action["armrl_figure"] == "hline"
    props().alphabet_index = props().alphabet.find("vline")
    assert bpy.ops.armrl.bake() == {'FINISHED'}
    assert tracks() == [] and obj.animation_data.action["armrl_figure"] == "vline"  # the empty track gone
    assert bpy.ops.armrl.bake(all_figures=True) == {'FINISHED'}
    assert tracks() == [("Armature RL", ["vline", "hline"])] and obj.animation_data.action is None
    assert sorted(a["armrl_figure"] for a in our_actions()) == ["hline", "vline"]


# -- reload with the extension disabled ------------------------------------------------------------
def test_blend_opens_with_the_extension_disabled_and_again_enabled(ext, tmp_path, capfd):
    module = ext.module
    create_rig()
    train("quartercircle")
    train("hline")
    assert bpy.ops.armrl.bake(all_figures=True) == {'FINISHED'}
    before = scene_state()
    path = tmp_path / "baked.blend"
    again = tmp_path / "saved_while_disabled.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    capfd.readouterr()

    addon_utils.disable(module, default_set=True)
    try:
        assert not hasattr(bpy.types.Scene, "armrl")
        bpy.ops.wm.open_mainfile(filepath=str(path))
        scene = bpy.context.scene
        assert sorted(bpy.data.actions.keys()) == before["actions"]
        # The add-on's settings without the add-on: plain ID properties (Blender 5.0
        # keeps them apart from the user's custom properties).
        system = scene.bl_system_properties_get() if hasattr(scene, "bl_system_properties_get") else scene
        stored = system.get("armrl")
        assert stored is not None
        names = [item["name"] for item in stored["alphabet"]]
        assert names == ["quartercircle", "hline"]
        record = json.loads(stored["alphabet"][0]["record_json"])
        assert record["figure"]["name"] == "quartercircle"
        bpy.ops.wm.save_as_mainfile(filepath=str(again))  # saved by someone without the extension
    finally:
        reenable(module)
    output = capfd.readouterr()
    # Ours only: Rigify 5.0's load handler (enabled by test_chain's Rigify tests in the same
    # process) prints its own traceback on any file whose armatures lack its properties.
    tracebacks = (output.out + output.err).split("Traceback")[1:]
    assert not [t for t in tracebacks if "rigify" not in t], output

    for file in (path, again):
        bpy.ops.wm.open_mainfile(filepath=str(file))
        assert scene_state() == before, file
        records = [ext.store.item_record(item) for item in props().alphabet]
        assert [r["figure"]["name"] for r in records] == ["quartercircle", "hline"]
    assert bpy.ops.armrl.bake(all_figures=True) == {'FINISHED'}  # and it works on
    strips = props().armature.animation_data.nla_tracks["Armature RL"].strips
    assert [s.action["armrl_figure"] for s in strips] == ["quartercircle", "hline"]
    for item, strip in zip(props().alphabet, strips):  # the items' frames are their strips' (human timing: to a frame)
        assert item.frame_start == strip.frame_start and abs(item.frame_end - strip.frame_end) < 1, item.name


# -- load ---------------------------------------------------------------------------------------------
def random_records(ext, count):
    """``count`` records: ten planned on random reachable polylines, then renamed copies."""
    engine = ext.engine
    rig = engine.rig_file.load_rig("arm4")
    world = engine.world.GridWorld(rig)
    hands = rig.hand_positions()  # every grid pose: 76,000 on this rig
    on_board = np.flatnonzero(np.abs(hands[:, 2] - rig.board_z) < 2.0)
    rng = np.random.default_rng(17)
    figures = []
    for k in range(10):
        points = hands[rng.choice(on_board, size=3, replace=False)][:, :2]
        figures.append(engine.figures.polyline_figure(f"random{k}", points.tolist()))
    job = engine.job.LearningJob(world, [engine.tasks.Task(f) for f in figures],
                                 engine.params.LearningParams(solver="planner"), 0)
    learned = [engine.records.figure_record(r, rig) for r in job.run()]
    records = []
    for k in range(count):
        record = json.loads(json.dumps(learned[k % len(learned)]))
        record["figure"]["name"] = f"figure{k:03d}"
        records.append(record)
    return engine, records


def test_an_alphabet_of_200_figures_bakes_saves_and_reloads(ext, tmp_path):
    create_rig()
    engine, records = random_records(ext, 200)
    path = engine.records.save_alphabet(tmp_path / "big.json", records)
    rss = rss_mb()
    assert bpy.ops.armrl.import_alphabet(filepath=str(path)) == {'FINISHED'}
    assert len(props().alphabet) == 200
    props().build_traces = False  # traces sample every frame: not what this measures
    assert bpy.ops.armrl.bake(all_figures=True) == {'FINISHED'}
    assert len(our_actions()) == 200
    before = scene_state()
    blend = tmp_path / "big.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    assert scene_state() == before
    last = props().alphabet["figure199"]
    assert last.frame_end == bpy.context.scene.frame_end
    assert rss_mb() - rss < 500


def test_a_string_of_100000_actions_replays_and_bakes(ext):
    obj = create_rig()
    rig = ext.rig.rig_of_object(obj)
    rng = random.Random(5)
    actions = "".join(rng.choice("01234567") for _ in range(100_000))
    rss = rss_mb()
    start = [j.minimum for j in rig.joints]
    poses, hand = ext.engine.actions.replay(rig, start, actions)
    assert poses.shape == (100_001, 4)
    record = {"figure": {"name": "long"}, "rig": rig.summary(), "actions": actions, "start_pose": start,
              "poses": poses.tolist(), "hand": hand.tolist(), "seed": 0, "params": {}}
    options = ext.engine.timeline.BakeOptions(timing="FRAMES", start_frame=1, frames_per_action=1, thinning=0.0,
                                       active_action=True, traces=False)
    (action,) = ext.bake_records(bpy.context.scene, obj, rig, [record], options).actions
    assert bpy.context.scene.frame_end == 100_001
    bpy.context.scene.frame_set(50_001)
    np.testing.assert_allclose(ext.rig.evaluated_hand(obj), hand[50_000], atol=1e-3)
    assert action.get("armrl_figure") == "long"
    assert rss_mb() - rss < 500


# -- imported records: poses are replayed, a bad record changes nothing ------------------------------
def test_bake_all_replays_records_without_or_with_wrong_poses(ext, tmp_path):
    obj = create_rig()
    train("quartercircle")
    train("hline")
    good = [ext.store.item_record(item) for item in props().alphabet]
    missing, wrong = json.loads(json.dumps(good))
    del missing["poses"]
    wrong["poses"] = wrong["poses"][::-1]  # contradicts its actions
    path = ext.engine.records.save_alphabet(tmp_path / "edited.json", [missing, wrong])
    assert bpy.ops.armrl.import_alphabet(filepath=str(path), replace_all=True) == {'FINISHED'}
    props().motion, props().timing, props().thinning = 'LEARNED', 'FRAMES', 0.0  # a key per pose, every fpa frames
    assert bpy.ops.armrl.bake(all_figures=True) == {'FINISHED'}
    fpa = props().frames_per_action
    for item, record in zip(props().alphabet, good):
        for k, hand in enumerate(record["hand"]):
            bpy.context.scene.frame_set(item.frame_start + fpa * k)
            np.testing.assert_allclose(ext.rig.evaluated_hand(obj), hand, atol=1e-3)
    # A start pose off the grid (the file is well formed): refused before anything changes.
    off = json.loads(json.dumps(good[1]))
    off["start_pose"][0] += 1.5
    for key, value in ext.store.item_values(off).items():
        setattr(props().alphabet[1], key, value)
    before = scene_state()
    error = op_error(bpy.ops.armrl.bake, all_figures=True)
    assert "not on the grid" in error and "hline" in error and "Traceback" not in error
    assert scene_state() == before
    assert [t.name for t in obj.animation_data.nla_tracks] == ["Armature RL"]
