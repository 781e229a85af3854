"""A generated Rigify rig (generation runs headless in the bpy module): the left arm's FK controls
(upper_arm_fk.L to forearm_fk.L: shoulder 3 DOF, elbow 1) learn and bake, the limb's FK/IK switch is
set to FK, and the deform bones follow the keys as the rig was generated."""

from __future__ import annotations

import importlib
import json

import addon_utils
import bpy
import numpy as np
import pytest

from .test_chain import chain_module, metarig, posing_module, rigify  # noqa: F401 - a fixture

FK_CHAIN = "upper_arm_fk.L:forearm_fk.L"
DEFORM_TIP = "DEF-forearm.L.001"  # the forearm's second deform segment: its tail is the wrist


def remove_face(obj) -> None:
    """The metarig without its face: the bone "face" and every bone under it (92 of the human
    metarig's 159). Nearly all of the generation is the face rig: 4.7 to 6.1 s with it, 0.25 s
    without it in bpy 4.2, 4.5 and 5.0 (410 bones generated instead of 706). These tests read only
    the left arm, its FK/IK switch and its deform bones, which the face does not touch; the
    generated rig keeps its spine, arms, hands and legs."""
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode='EDIT')
    bones = obj.data.edit_bones
    for bone in [b for b in bones if b.name == "face" or any(p.name == "face" for p in b.parent_recursive)]:
        bones.remove(bone)
    bpy.ops.object.mode_set(mode='OBJECT')


@pytest.fixture(scope="module")
def _generated_file(addon, tmp_path_factory):
    """Rigify's human metarig, without its face (`remove_face`), generated once for the module,
    saved to a .blend: (the generated rig's name, the file)."""
    addon_utils.enable("rigify", default_set=True)
    try:
        bpy.ops.wm.read_homefile(use_empty=True)
        remove_face(metarig())
        bpy.ops.pose.rigify_generate()
        obj = next(o for o in bpy.data.objects if o.type == 'ARMATURE' and o.data.get("rig_id") is not None)
        name, rig_id = obj.name, obj.data["rig_id"]
        path = tmp_path_factory.mktemp("rigify") / "generated.blend"
        bpy.ops.wm.save_as_mainfile(filepath=str(path))
    finally:
        addon_utils.disable("rigify", default_set=True)
    yield name, path, rig_id
    # Generation runs the rig's UI script, which registers its panels and operators (named after the
    # rig's id); a class still registered at exit makes the bpy module hang (blender-notes).
    unregister_rig_ui(rig_id)


def unregister_rig_ui(rig_id: str) -> None:
    for type_name in [n for n in dir(bpy.types) if rig_id in n]:
        bpy.utils.unregister_class(getattr(bpy.types, type_name))


@pytest.fixture
def generated(_generated_file, rigify, ext):
    """The generated rig, as generated: the module's file opened afresh (name, path)."""
    name, path, rig_id = _generated_file
    bpy.ops.wm.open_mainfile(filepath=str(path))
    yield name, path
    unregister_rig_ui(rig_id)  # in case opening the file ran the rig's UI script again


def deform_tip_in_task(obj, rig) -> np.ndarray:
    tip = np.array(obj.matrix_world @ obj.pose.bones[DEFORM_TIP].tail)
    return (np.linalg.inv(np.array(obj.matrix_world) @ np.asarray(rig.chain.frame)) @ np.append(tip, 1.0))[:3]


def test_fk_controls_are_the_deform_bones_kinematics_with_the_switch_at_fk(generated, ext):
    name, _path = generated
    obj = bpy.data.objects[name]
    module = chain_module(ext)
    rig = module.read_chain(obj, FK_CHAIN, step=10.0)
    assert [j.name for j in rig.joints] == ["upper_arm_fk.L.x", "upper_arm_fk.L.y", "upper_arm_fk.L.z",
                                            "forearm_fk.L.x"]
    rigify_module = importlib.import_module(f"{ext.module}.scene.rigify")
    assert rigify_module.set_fk_switches(obj, [b.name for b in rig.chain.bones]) == ['upper_arm_parent.L["IK_FK"]']
    rng = np.random.default_rng(3)
    for _ in range(6):
        pose = [rng.uniform(j.minimum, j.maximum) for j in rig.joints]
        posing_module(ext).set_chain_pose(obj, rig, pose)
        bpy.context.view_layer.update()
        engine = rig.forward_kinematics(np.array([pose]))[0]
        assert np.linalg.norm(deform_tip_in_task(obj, rig) - engine) < 1e-4 * rig.chain.length()


def test_draw_on_the_fk_controls_plays_in_the_generated_rig(generated, ext, tmp_path):
    name, path = generated
    out, alphabet = tmp_path / "drawn.blend", tmp_path / "a.json"
    assert ext.batch.main(["draw", "--open", str(path), "--armature", name, "--chain", FK_CHAIN,
                           "--figures", "quartercircle", "--preset", "tuned", "--motion", "learned",  # its poses
                           "--blend", str(out), "--save-alphabet", str(alphabet)]) == 0
    record, = json.loads(alphabet.read_text())["figures"]
    bpy.ops.wm.open_mainfile(filepath=str(out))
    obj = bpy.data.objects[name]
    assert obj.pose.bones["upper_arm_parent.L"]["IK_FK"] == 1.0
    rig = chain_module(ext).read_chain(obj, FK_CHAIN, step=10.0)
    action, = [a for a in bpy.data.actions if a.get("armrl_role") == "action"]
    first = int(action["armrl_start_frame"])
    scene = bpy.context.scene
    scene.frame_set(first)
    start = deform_tip_in_task(obj, rig)
    assert np.linalg.norm(start - np.asarray(record["hand"][0])) < 1e-3 * rig.chain.length()
    scene.frame_set(scene.frame_end)
    end = deform_tip_in_task(obj, rig)
    assert np.linalg.norm(end - np.asarray(record["hand"][-1])) < 1e-3 * rig.chain.length()
