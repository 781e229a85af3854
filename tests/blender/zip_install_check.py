"""Run in its own process by test_zip_install.py: the built zip as a user installs it.

Builds nothing itself: argv[1] is the zip Blender's builder made.  Installs
it with Blender's own operator into the default user repository, then does
what the README's newcomer does: create the arm and the board, train the
quarter circle, bake it, and check the hand passes the vertices.
"""

import atexit
import os
import shutil
import sys
import tempfile

os.environ["BLENDER_USER_RESOURCES"] = tempfile.mkdtemp(prefix="armrl_zip_user_")
atexit.register(shutil.rmtree, os.environ["BLENDER_USER_RESOURCES"], True)  # after bpy's handlers

import bpy  # noqa: E402  (only now: it reads BLENDER_USER_RESOURCES when imported)
import addon_utils  # noqa: E402  (on the path once bpy is imported)
import numpy as np  # noqa: E402

MODULE = "bl_ext.user_default.armature_rl"


def main(zip_path: str) -> int:
    result = bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default",
                                                      enable_on_install=True)
    assert result == {'FINISHED'}, result
    assert MODULE in {m.__name__ for m in addon_utils.modules()}, "not installed"
    installed = os.path.join(bpy.utils.user_resource('EXTENSIONS'), "user_default", "armature_rl")
    shipped = sorted(os.listdir(installed))
    for left_out in ("tests", "bench", "docs", "Makefile", ".ci"):
        assert left_out not in shipped, f"{left_out} is in the zip: {shipped}"
    try:
        bpy.ops.wm.read_homefile(use_empty=True)
        scene = bpy.context.scene
        scene.armrl.figure = 'quartercircle'
        assert bpy.ops.armrl.create_rig() == {'FINISHED'}
        props = scene.armrl
        props.episodes = 120
        props.motion = 'LEARNED'  # the learned poses, as the record holds them (the smooth motion has its own tests)
        props.timing = 'FRAMES'  # every action the same frames: pose k is at start + k * frames_per_action
        assert bpy.ops.armrl.train() == {'FINISHED'}
        assert len(props.alphabet) == 1, "training stored no figure"
        assert bpy.ops.armrl.bake() == {'FINISHED'}
        rig_module = sys.modules[MODULE + ".scene.rig"]
        store = sys.modules[MODULE + ".scene.store"]
        arm_obj = props.armature
        rig_module.rig_of_object(arm_obj)  # the rig is readable back from the object
        record = store.item_record(props.alphabet[0])
        frames_per_action = props.frames_per_action
        start = props.start_frame
        for k, expected in enumerate(record["hand"]):
            scene.frame_set(start + k * frames_per_action)
            hand = rig_module.evaluated_hand(arm_obj)
            assert np.allclose(hand, expected, atol=1e-3), (k, hand, expected)
        print("zip install check: ok,", record["figure"]["name"], record["actions"])
        return 0
    finally:
        addon_utils.disable(MODULE, default_set=True)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
