"""Make the demo's character scene headless: Rigify's human metarig, a mannequin mesh it deforms, a board.

    python tools/character.py out/character_scene.blend      (the bpy module from PyPI)

The scene a user would bring: an armature (Rigify's human metarig, which ships in the bpy wheel),
a simple mannequin (a capsule per body bone, a ball for the head, all one mesh whose vertices each
follow one bone through an Armature modifier and a vertex group per bone: no downloaded asset, no
automatic weights, which need a 3D View), and a dark board standing in front of its right arm.  No
camera and no light: `make demo` then writes "HI" on the board with the right arm through
``write --open ... --chain upper_arm.R:hand.R``, a user's path, and our camera behind the shoulder
frames it.  Development only: not in the extension's zip.
"""

from __future__ import annotations

import math
import os
import sys

import bpy  # first: the bpy module makes addon_utils, bmesh and mathutils importable

import addon_utils  # noqa: E402
import bmesh  # noqa: E402
from mathutils import Matrix, Vector  # noqa: E402

# Body bones of the metarig and the mannequin's radius along each, in metres (the fingers and the
# face are left out: the hand is one flat capsule).
RADII = {
    "spine": 0.13, "spine.001": 0.13, "spine.002": 0.14, "spine.003": 0.15, "spine.004": 0.05,
    "spine.005": 0.045, "shoulder.L": 0.05, "shoulder.R": 0.05,
    "upper_arm.L": 0.045, "upper_arm.R": 0.045, "forearm.L": 0.038, "forearm.R": 0.038,
    "hand.L": 0.03, "hand.R": 0.03, "thigh.L": 0.075, "thigh.R": 0.075, "shin.L": 0.055, "shin.R": 0.055,
    "foot.L": 0.04, "foot.R": 0.04, "toe.L": 0.03, "toe.R": 0.03,
}
HEAD = "spine.006"
HEAD_RADIUS = 0.11
# The board: in front of the right shoulder (the character faces -Y), a little below it.
BOARD_SIZE = (0.9, 0.7)
BOARD_AHEAD, BOARD_DROP, BOARD_ASIDE = 0.32, 0.12, -0.12


def material(name: str, colour: tuple, roughness: float = 0.8) -> bpy.types.Material:
    made = bpy.data.materials.new(name)
    made.diffuse_color = (*colour, 1.0)  # what Workbench shows
    if made.node_tree is None:  # 5.0 always uses nodes and deprecates the switch; 4.x needs it on
        made.use_nodes = True
    bsdf = made.node_tree.nodes.get("Principled BSDF")
    if bsdf is not None:
        bsdf.inputs["Base Color"].default_value = (*colour, 1.0)
        bsdf.inputs["Roughness"].default_value = roughness
    return made


def mannequin(armature) -> bpy.types.Object:
    """One mesh: a capsule along each bone of RADII and a ball on the head, each part weighted
    fully to its bone, deformed by ``armature`` through an Armature modifier."""
    mesh = bmesh.new()
    # Each part's vertices get their bone's weight as they are made (a deform layer): not by index
    # ranges, since a sphere's ops free vertices whose slots later parts reuse, so the mesh's
    # vertex order is not the order they were made in (the arms' capsules followed other bones).
    weights = mesh.verts.layers.deform.verify()
    names = list(RADII) + [HEAD]
    bones = armature.data.bones
    for group, name in enumerate(names):
        bone = bones[name]
        made = []
        if name == HEAD:
            centre = Matrix.Translation(bone.head_local.lerp(bone.tail_local, 0.5))
            made += bmesh.ops.create_uvsphere(mesh, u_segments=16, v_segments=10, radius=HEAD_RADIUS,
                                              matrix=centre)["verts"]
        else:
            # A cylinder along the bone's y (its length), capped by two balls: a capsule.
            radius, length = RADII[name], bone.length
            along = bone.matrix_local.to_3x3().to_4x4()
            flat = Matrix.Diagonal((1.0, 1.0, 0.45, 1.0)) if name.startswith("hand") else Matrix.Identity(4)
            place = Matrix.Translation(bone.head_local) @ along @ Matrix.Rotation(-math.pi / 2, 4, 'X') @ flat
            made += bmesh.ops.create_cone(mesh, cap_ends=True, segments=12, radius1=radius, radius2=radius * 0.9,
                                          depth=length,
                                          matrix=place @ Matrix.Translation((0, 0, length / 2)))["verts"]
            for end, size in ((bone.head_local, radius), (bone.tail_local, radius * 0.9)):
                made += bmesh.ops.create_uvsphere(mesh, u_segments=12, v_segments=6, radius=size,
                                                  matrix=Matrix.Translation(end) @ along @ flat)["verts"]
        for vertex in made:
            vertex[weights][group] = 1.0
    data = bpy.data.meshes.new("Mannequin")
    mesh.to_mesh(data)
    mesh.free()
    for polygon in data.polygons:
        polygon.use_smooth = True
    data.materials.append(material("Mannequin", (0.72, 0.66, 0.58), 0.6))
    body = bpy.data.objects.new("Mannequin", data)
    bpy.context.scene.collection.objects.link(body)
    body.matrix_world = armature.matrix_world
    for name in names:  # in the deform layer's order: group k is names[k]
        body.vertex_groups.new(name=name)
    for bone in bones:  # rigid parts: a B-Bone's curve would bend a forearm toward a turned hand
        bone.bbone_segments = 1
    modifier = body.modifiers.new("Armature", 'ARMATURE')
    modifier.object = armature
    body.parent = armature
    return body


def board(armature) -> bpy.types.Object:
    shoulder = armature.matrix_world @ armature.pose.bones["upper_arm.R"].head
    mesh = bpy.data.meshes.new("Board")
    w, h = BOARD_SIZE[0] / 2, BOARD_SIZE[1] / 2
    mesh.from_pydata([(-w, -h, 0), (w, -h, 0), (w, h, 0), (-w, h, 0)], [], [(0, 1, 2, 3)])
    mesh.materials.append(material("Blackboard", (0.02, 0.07, 0.04), 0.95))
    obj = bpy.data.objects.new("Board", mesh)
    bpy.context.scene.collection.objects.link(obj)
    # Standing upright in front of the character, its face toward it.
    obj.location = shoulder + Vector((BOARD_ASIDE, -BOARD_AHEAD, -BOARD_DROP))
    obj.rotation_euler = (math.radians(90), 0.0, 0.0)
    return obj


def main(path: str) -> None:
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.context.preferences.filepaths.save_version = 0
    addon_utils.enable("rigify", default_set=True)
    try:
        bpy.ops.object.armature_human_metarig_add()
        armature = bpy.context.active_object
        mannequin(armature)
        board(armature)
        scene = bpy.context.scene
        scene.display.shading.color_type = 'MATERIAL'  # Workbench shows the materials' colours
        world = bpy.data.worlds.new("World")
        world.color = (0.2, 0.2, 0.22)
        scene.world = world
        bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(path))
        print(f"wrote the character scene: {path}")
    finally:
        addon_utils.disable("rigify", default_set=True)  # a registered add-on makes the bpy module hang at exit


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "out/character_scene.blend")
    sys.stdout.flush()
    os._exit(0)  # the bpy module may hang or crash while closing down
