"""clap: both arms of a Rigify human metarig learn to bring their hands together in front of the chest;
baked onto the armature's own bones, each arm on its own track, the hands meet on one frame."""

from __future__ import annotations

import json

import bpy
import numpy as np

from .test_chain import metarig, rigify  # noqa: F401 - a fixture
from .test_chain_draw import curves_of

LEFT, RIGHT = ("upper_arm.L", "forearm.L", "hand.L"), ("upper_arm.R", "forearm.R", "hand.R")


def test_a_metarig_claps_its_hands_on_one_frame(rigify, ext, tmp_path):
    name = metarig().name
    scene_path, out, report = tmp_path / "metarig.blend", tmp_path / "clap.blend", tmp_path / "clap.json"
    bpy.ops.wm.save_as_mainfile(filepath=str(scene_path))
    assert ext.batch.main(["clap", "--open", str(scene_path), "--armature", name,
                           "--chains", "upper_arm.L:hand.L,upper_arm.R:hand.R",
                           "--blend", str(out), "--json", str(report)]) == 0
    clap = json.loads(report.read_text())
    assert clap["met"] and clap["distance"] <= clap["tolerance"]
    assert all(arm["metrics"]["complete"] for arm in clap["arms"])
    bpy.ops.wm.open_mainfile(filepath=str(out))
    obj = bpy.data.objects[name]
    tracks = [t.name for t in obj.animation_data.nla_tracks]
    assert sorted(tracks) == ["Armature RL upper_arm.L", "Armature RL upper_arm.R"]
    ours = [a for a in bpy.data.actions if a.get("armrl_role") == "action"]
    keyed = {path.split('"')[1] for a in ours for path, _index in curves_of(a)}
    assert keyed <= set(LEFT + RIGHT) and keyed & set(LEFT) and keyed & set(RIGHT)
    # As Blender plays the file: apart at the start, together (within the goal regions) at the frame.
    scene = bpy.context.scene
    tips = []
    for frame in (clap["start_frames"][0], clap["frame"]):
        scene.frame_set(frame)
        tips.append([np.array(obj.matrix_world @ obj.pose.bones[name].tail) for name in ("hand.L", "hand.R")])
    assert np.linalg.norm(tips[0][0] - tips[0][1]) > 0.5
    together = np.linalg.norm(tips[1][0] - tips[1][1])
    assert abs(together - clap["distance"]) < 1e-4 and together <= clap["tolerance"]
    # In front of the chest: toward the character's front (-Y) of both shoulders.
    shoulders = [np.array(obj.matrix_world @ obj.pose.bones[name].head) for name in ("upper_arm.L", "upper_arm.R")]
    assert all(tip[1] < min(s[1] for s in shoulders) - 0.1 for tip in tips[1])


def test_clap_refuses_one_chain_or_shared_bones(rigify, ext, tmp_path, capsys):
    name = metarig().name
    scene_path = tmp_path / "metarig.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(scene_path))
    for chains, message in (("upper_arm.L:hand.L", "--chains takes two"),
                            ("upper_arm.L:hand.L,forearm.L:hand.L", "the two chains share bones")):
        assert ext.batch.main(["clap", "--open", str(scene_path), "--armature", name, "--chains", chains,
                               "--blend", str(tmp_path / "x.blend")]) == 2
        assert message in capsys.readouterr().err
    assert not (tmp_path / "x.blend").exists()


def test_a_clap_whose_bake_fails_after_the_learning_keeps_both_records(rigify, ext, tmp_path, capfd):
    """A start frame so late that the arms' keys would pass Blender's last frame (a real failure of the
    bake, after the learning): the two arms' records are on disk beside --blend first, and told; with
    --json they are the clap's document (without the bake's measures)."""
    name = metarig().name
    scene_path = tmp_path / "metarig.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(scene_path))
    late = ["--start-frame", "1048564"]
    argv = ["clap", "--open", str(scene_path), "--armature", name, "--chains", "upper_arm.L:hand.L,upper_arm.R:hand.R",
            "--blend", str(tmp_path / "clap.blend"), "--seed", "0", *late]
    assert ext.batch.main(argv) == 2
    captured = capfd.readouterr()
    kept = tmp_path / "clap.learned.json"
    assert "Traceback" not in captured.err and "past Blender's last frame" in captured.err, captured.err
    assert f"wrote alphabet: {kept} (what was learned)" in captured.out and not (tmp_path / "clap.blend").exists()
    records = json.loads(kept.read_text())["figures"]
    assert len(records) == 2 and all(r["actions"] and r["metrics"]["complete"] for r in records)
    document = tmp_path / "clap.json"
    assert ext.batch.main(argv + ["--json", str(document)]) == 2
    clap = json.loads(document.read_text())
    assert [r["actions"] for r in clap["arms"]] == [r["actions"] for r in records]  # the same seed, the same
    assert "met" not in clap and "distance" not in clap
    assert not (tmp_path / "clap-2.learned.json").exists()
