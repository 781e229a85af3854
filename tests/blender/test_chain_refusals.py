"""What a chain's command refuses before any learning, saying what is wrong and the fix (issue 36): a
rig the ``rig`` command wrote given to ``draw``/``write --rig`` (its chalk floated 1.2 to 1.9 m above
our board), a board beyond the arm's reach or not flat (both said "move the text within the reach"),
a mistyped bone (the first eight bones were listed)."""

from __future__ import annotations

import math
from pathlib import Path

import bpy
import pytest

from .test_chain import metarig, rigify  # noqa: F401 - a fixture


def saved_metarig(tmp_path):
    obj = metarig()
    path = tmp_path / "metarig.blend"
    head = obj.matrix_world @ obj.pose.bones["upper_arm.L"].head
    bpy.ops.mesh.primitive_plane_add(size=0.6, location=(head.x, head.y - 3.0, head.z),
                                     rotation=(math.radians(90), 0, 0))
    bpy.context.active_object.name = "Far"
    bpy.ops.mesh.primitive_uv_sphere_add(radius=0.2, location=(head.x, head.y - 0.35, head.z))
    bpy.context.active_object.name = "Body"
    bpy.ops.mesh.primitive_plane_add(size=0.6, location=(head.x, head.y - 0.3, head.z),
                                     rotation=(math.radians(90), 0, 0))
    bpy.context.active_object.name = "Near"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return obj.name, path


def refused(ext, capsys, argv) -> str:
    assert ext.batch.main([str(a) for a in argv]) == 2, argv
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    return err


def test_a_chains_rig_file_is_refused_by_draw_and_write_on_our_rig_with_the_fix(rigify, ext, tmp_path, capsys):  # noqa: F811
    name, scene = saved_metarig(tmp_path)
    rig = tmp_path / "arm.json"
    assert ext.batch.main(["rig", "--open", str(scene), "--armature", name, "--chain", "upper_arm.L:hand.L",
                           "--out", str(rig)]) == 0
    capsys.readouterr()
    out = tmp_path / "out.blend"
    for argv in (["draw", "--rig", rig, "--figures", "vline", "--blend", out],
                 ["write", "I", "--rig", rig, "--blend", out]):
        err = refused(ext, capsys, argv)
        assert f"is a bone chain of your armature" in err, err
        assert f"--open SCENE.blend --armature {name} --chain upper_arm.L:hand.L" in err, err
        assert "learning" not in err and not out.exists()


def test_a_chain_rig_of_its_own_is_refused_by_draw_and_write_with_the_engines_command(ext, tmp_path, capsys):
    """bench/rigs/arm7.json (a chain rig made outside Blender) on our rig would float as a chain's rig
    does: refused before learning, a sketch too, with the engine's command that learns on it."""
    arm7 = Path(__file__).resolve().parents[2] / "bench" / "rigs" / "arm7.json"
    out = tmp_path / "out.blend"
    svg = tmp_path / "v.svg"
    svg.write_text('<svg xmlns="http://www.w3.org/2000/svg" width="40mm" height="40mm"><path d="M 5 5 L 5 35"/></svg>')
    for argv, engine in ((["draw", "--figures", "vline"], "learn or draw-strokes"), (["write", "I"], "write"),
                         (["draw", "--svg-in", svg], "learn or draw-strokes")):
        err = refused(ext, capsys, argv + ["--rig", arm7, "--blend", out])
        assert "rig 'arm7' is a chain rig no armature of a scene holds" in err, err
        assert f"python -m armature_rl {engine} --rig RIG.json" in err and not out.exists()


def test_a_far_board_a_body_and_a_mistyped_bone_say_what_is_wrong(rigify, ext, tmp_path, capsys):  # noqa: F811
    name, scene = saved_metarig(tmp_path)
    out = tmp_path / "out.blend"
    base = ["write", "I", "--open", scene, "--armature", name, "--blend", out]
    err = refused(ext, capsys, base + ["--chain", "upper_arm.L:hand.L", "--board", "Far"])
    assert "--board 'Far' is 3.00 m from the shoulder 'upper_arm.L'" in err and "m beyond the chain's reach" in err
    assert "move it nearer" in err
    err = refused(ext, capsys, base + ["--chain", "upper_arm.L:hand.L", "--board", "Body"])
    assert "--board 'Body' is not a plane: its mesh reaches 0.200 m off the plane" in err, err
    err = refused(ext, capsys, base + ["--chain", "upperarm.L:hand.L"])
    assert "has no bone 'upperarm.L' (did you mean 'upper_arm.L'?)" in err and "no bone 'hand.L'" not in err, err
    err = refused(ext, capsys, base + ["--chain", "upper_arm.L:hnd.L"])
    assert "has no bone 'hnd.L' (did you mean 'hand.L'?)" in err, err
    assert not out.exists()
    # A flat board within the reach is taken: the chain is read (the panel's field names the same way).
    chain = __import__(f"{ext.module}.scene.chain", fromlist=["read_chain"])
    bpy.ops.wm.open_mainfile(filepath=str(scene))
    rig = chain.read_chain(bpy.data.objects[name], "upper_arm.L:hand.L", board=bpy.data.objects["Near"])
    assert 0 < rig.board_z < 140
    with pytest.raises(ext.errors.ArmatureRLError, match="First Bone 'upperarm.L': .*did you mean 'upper_arm.L'"):
        chain.read_chain(bpy.data.objects[name], ("upperarm.L", "hand.L"), fields=chain.PANEL)
