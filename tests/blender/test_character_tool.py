"""tools/character.py (the demo's character, a development tool outside the zip): each part of the
mannequin follows its own bone, at rest and posed; the arms' capsules once followed other bones, so
the writing arm rendered as slabs stretched across the body."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import bpy
import numpy as np
from mathutils import Euler

from .test_chain import rigify  # noqa: F401 - a fixture

TOOL = Path(__file__).resolve().parents[2] / "tools" / "character.py"


def load_tool():
    spec = importlib.util.spec_from_file_location("armrl_character_tool", TOOL)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def farthest_from_bones(tool, body, armature) -> dict:
    """Per part, the farthest deformed vertex from its posed bone's segment, less the part's radius."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    evaluated = body.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    points = np.array([tuple(body.matrix_world @ v.co) for v in mesh.vertices])
    evaluated.to_mesh_clear()
    names = {g.index: g.name for g in body.vertex_groups}
    parts = np.array([names[v.groups[0].group] for v in body.data.vertices])
    beyond = {}
    for name, radius in tool.RADII.items():
        bone = armature.pose.bones[name]
        head, tail = np.array(armature.matrix_world @ bone.head), np.array(armature.matrix_world @ bone.tail)
        mine = points[parts == name]
        along = np.clip((mine - head) @ (tail - head) / np.dot(tail - head, tail - head), 0.0, 1.0)
        distances = np.linalg.norm(mine - (head + along[:, None] * (tail - head)), axis=1)
        beyond[name] = float(distances.max() - radius)
    return beyond


def test_each_part_of_the_mannequin_follows_its_bone(rigify, tmp_path):  # noqa: F811
    tool = load_tool()
    path = tmp_path / "character.blend"
    tool.main(str(path))
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.wm.open_mainfile(filepath=str(path))
    armature, body = bpy.data.objects["metarig"], bpy.data.objects["Mannequin"]
    assert all(len(v.groups) == 1 for v in body.data.vertices)
    rest = farthest_from_bones(tool, body, armature)
    assert max(rest.values()) <= 1e-4, rest
    for name, turn in (("upper_arm.L", (40, 0, -30)), ("forearm.L", (70, 0, 0)), ("upper_arm.R", (-30, 20, 10))):
        bone = armature.pose.bones[name]
        bone.rotation_mode = 'XYZ'
        bone.rotation_euler = Euler([math.radians(a) for a in turn])
    bpy.context.view_layer.update()
    posed = farthest_from_bones(tool, body, armature)
    assert max(posed.values()) <= 1e-4, posed
