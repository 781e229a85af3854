"""What several bpy test modules do the same way: drive the panel, read the scene back."""

from __future__ import annotations

import bpy
import pytest

TOL = 1e-4  # thesis units; Blender's float32 bones give about 4e-5


def props():
    return bpy.context.scene.armrl


def create_rig(preset: str = "arm4"):
    """Create Rig from the panel; the new armature object."""
    props().rig_preset = preset
    assert bpy.ops.armrl.create_rig() == {'FINISHED'}
    obj = props().armature
    assert obj is not None and obj.type == 'ARMATURE'
    return obj


def train(figure: str = "quartercircle", solver: str = "planner", episodes: int = 10, preset: str | None = "tuned"):
    """Train one figure from the panel (the planner by default: exact and quick) on the ``preset``'s
    10 degree grid (None: the panel's own default, fine); its alphabet item."""
    p = props()
    if preset is not None:
        assert bpy.ops.armrl.apply_preset(preset=preset) == {'FINISHED'}
    p.task, p.figure, p.solver, p.episodes = 'FIGURE', figure, solver, episodes
    assert bpy.ops.armrl.train() == {'FINISHED'}
    return p.alphabet[figure]


def op_error(call, **kwargs) -> str:
    """The message of an operator that reports an error (bpy.ops raises it as RuntimeError)."""
    with pytest.raises(RuntimeError) as info:
        call(**kwargs)
    return str(info.value)


def is_training(ext) -> bool:
    """Whether the current scene has a training running (the truth: its session)."""
    return ext.training.session_of(bpy.context.scene) is not None


def alphabet_state() -> list:
    return [(item.name, item.record_json, item.frame_start, item.frame_end) for item in props().alphabet]


def scene_state() -> dict:
    """What a user would see change: objects, data blocks, animation, frames, pose, alphabet."""
    scene = bpy.context.scene
    obj = props().armature
    state = {
        "objects": sorted(o.name for o in scene.objects),
        "actions": sorted(bpy.data.actions.keys()),
        "curves": sorted(bpy.data.curves.keys()),
        "collections": sorted(bpy.data.collections.keys()),
        "frames": (scene.frame_start, scene.frame_end, scene.frame_current),
        "alphabet": alphabet_state(),
    }
    if obj is not None:
        animation = obj.animation_data
        state["active_action"] = None if animation is None or animation.action is None else animation.action.name
        state["tracks"] = [] if animation is None else [(t.name, [s.name for s in t.strips])
                                                        for t in animation.nla_tracks]
        state["pose"] = [tuple(round(v, 6) for v in b.rotation_euler) for b in obj.pose.bones]
    return state


def traces_of_scene() -> list:
    """The figures that have chalk strokes in the scene."""
    return sorted({o["armrl_figure"] for o in bpy.context.scene.objects if o.get("armrl_role") == "trace"})


def our_actions(figure: str | None = None) -> list:
    return [a for a in bpy.data.actions if a.get("armrl_role") == "action"
            and (figure is None or a.get("armrl_figure") == figure)]


def fcurves_of(action) -> list:
    """Every F-curve of an action, legacy (4.2/4.3) or layered (4.4+)."""
    if bpy.app.version < (4, 4):
        return list(action.fcurves)
    curves = []
    for layer in action.layers:
        for strip in layer.strips:
            for bag in strip.channelbags:
                curves.extend(bag.fcurves)
    return curves


def hand_at(ext, scene, obj, frame: int):
    """The hand Blender evaluates at ``frame``, in the thesis frame."""
    scene.frame_set(frame)
    return ext.rig.evaluated_hand(obj)


def reenable(module: str) -> None:
    import addon_utils

    def fail(error):
        raise error

    addon_utils.enable(module, default_set=True, handle_error=fail)
