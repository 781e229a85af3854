"""A stateful test of the operators (issue 14): seeded random sequences of what a user does (create
rigs, rename and delete bones, edit the rig's properties, import good and bad alphabets, train,
bake all or the active figure, preview, rename and remove figures, save and reload) checked after
every step:

- no Python exception escapes an operator other than the RuntimeError of its error report (and
  that report is a message, not a traceback);
- an operator that failed left the scene as it was;
- an operator that succeeded had its effect: a new rig (and its board), the file's figures in the
  alphabet, the trained figure stored, the bake's action or NLA strips with the items' frames, the
  preview's frame or pose, the removed figure gone and the others kept, the preset's settings;
- no data-block the extension did not make is removed, and a user's action keeps a user.

``make test`` runs a few hundred steps; ``make fuzz`` sets ARMRL_FUZZ_STEPS (and ARMRL_FUZZ_SEEDS,
comma separated) to run it much longer.  A failure names the seed and the steps that led to it.
"""

from __future__ import annotations

import json
import os
import random

import bpy
import numpy as np
import pytest

from _helpers import props, scene_state

STEPS = int(os.environ.get("ARMRL_FUZZ_STEPS", "100"))
SEEDS = [int(s) for s in os.environ.get("ARMRL_FUZZ_SEEDS", "1,2,3,4").split(",") if s.strip()]
FIGURES = ("quartercircle", "vline", "hline")
# Per operator, the successes whose effect was checked, over the seeds run so far (and which ran).
SUCCEEDED: dict[str, int] = {}
RAN: set = set()


class Fuzz:
    """One random sequence: the scene, the user's own data-blocks and the steps so far."""

    def __init__(self, ext, rng: random.Random, files: dict, folder):
        self.ext, self.rng, self.files, self.folder = ext, rng, files, folder
        self.log: list[str] = []
        self.user_objects: set[str] = set()
        self.user_actions: set[str] = set()
        self.saved_rig: dict[str, str] = {}
        self.succeeded: dict[str, int] = {}  # per operator, how many successes had their effect checked
        self.user_data()

    # -- the user's own data ------------------------------------------------------------
    def user_data(self) -> None:
        """A user's object with its hand-keyed action, and an empty, made before anything of ours."""
        mesh = bpy.data.meshes.new("User Mesh")
        cube = bpy.data.objects.new("User Cube", mesh)
        bpy.context.scene.collection.objects.link(cube)
        cube.keyframe_insert("location", index=0, frame=1)
        cube.location.x = 3.0
        cube.keyframe_insert("location", index=0, frame=30)
        cube.animation_data.action.name = "User Slide"
        empty = bpy.data.objects.new("User Empty", None)
        bpy.context.scene.collection.objects.link(empty)
        self.user_objects |= {"User Cube", "User Empty"}
        self.user_actions.add("User Slide")

    def check_user_data(self) -> None:
        missing = sorted(self.user_objects - set(bpy.data.objects.keys()))
        assert not missing, self.failure(f"the user's objects {missing} were removed")
        for name in sorted(self.user_actions):
            action = bpy.data.actions.get(name)
            assert action is not None, self.failure(f"the user's action {name!r} was removed")
            assert action.users >= 1, self.failure(f"the user's action {name!r} has no user left (gone on reload)")

    def failure(self, what: str) -> str:
        return f"{what}\nsteps:\n  " + "\n  ".join(self.log[-40:])

    # -- the pieces of a step -----------------------------------------------------------------
    def rigs(self) -> list:
        return [o for o in bpy.context.scene.objects if o.type == 'ARMATURE' and o.get("armrl_rig")]

    def a_rig(self):
        rigs = self.rigs()
        return self.rng.choice(rigs) if rigs else None

    def operator(self, name: str, call, effect=None, **kwargs) -> bool:
        """Run an operator; a failure must be its report and change nothing, a success must have
        ``effect``: called with the scene's state before, it returns what is wrong (None: nothing).
        True when the operator succeeded."""
        before = scene_state()
        self.log.append(f"{name}({', '.join(f'{k}={v!r}' for k, v in kwargs.items())})")
        try:
            result = call(**kwargs)
        except RuntimeError as error:
            text = str(error)
            assert "Traceback" not in text and "Python:" not in text, self.failure(f"{name} crashed: {text}")
            self.log[-1] += f" -> refused: {text.strip()[:120]}"
            after = scene_state()
            assert after == before, self.failure(f"{name} failed but changed the scene:\n  before {before}"
                                                 f"\n  after  {after}")
            return False
        except Exception as error:  # noqa: BLE001 - the point: nothing else may escape
            raise AssertionError(self.failure(f"{name} let {type(error).__name__} escape: {error}")) from error
        assert result == {'FINISHED'}, self.failure(f"{name} returned {result}")
        wrong = effect(before) if effect is not None else None
        assert wrong is None, self.failure(f"{name} succeeded without its effect: {wrong}")
        self.succeeded[name] = self.succeeded.get(name, 0) + 1
        return True

    def edit_bones(self, obj, change) -> None:
        bpy.context.view_layer.objects.active = obj
        bpy.ops.object.mode_set(mode='EDIT')
        try:
            change(obj.data.edit_bones)
        finally:
            bpy.ops.object.mode_set(mode='OBJECT')

    # -- the steps -------------------------------------------------------------------------
    def create_rig(self) -> None:
        preset = props().rig_preset = self.rng.choice(["arm4", "arm4", "arm2"])
        with_board = self.rng.random() < 0.7

        def effect(before):
            # A new armature, or ours of the same name rebuilt (its bones those of the preset).
            obj = props().armature
            if obj is None or obj.type != 'ARMATURE' or json.loads(obj["armrl_rig"])["id"] != preset:
                return f"the chosen rig is {obj!r}, not an armature of {preset!r}"
            bones = [j.bone for j in self.ext.rig.rig_of_object(obj).joints]
            if not set(bones) <= set(obj.data.bones.keys()):
                return f"the rig's bones {sorted(obj.data.bones.keys())} are not the preset's {bones}"
            if obj.name in before["objects"] and bpy.data.objects[obj.name].get("armrl_role") != "rig":
                return f"a user's object {obj.name!r} was taken for the rig"
            boards = [o for o in obj.children if o.get("armrl_role") == "board"]
            if with_board and preset == "arm4" and len(boards) != 1:
                return f"the new rig has {len(boards)} boards, not 1"
            return None

        self.operator("create_rig", bpy.ops.armrl.create_rig, effect, with_board=with_board)

    def choose_rig(self) -> None:
        obj = self.a_rig()
        self.log.append(f"choose rig {obj.name if obj else None!r}")
        props().armature = obj

    def rename_rig(self) -> None:
        obj = self.a_rig()
        if obj is not None:
            obj.name = f"Renamed {self.rng.randrange(100)}"
            self.log.append(f"rename rig -> {obj.name!r}")

    def rename_bone(self) -> None:
        obj = self.a_rig()
        if obj is not None and obj.data.bones:
            bone = self.rng.choice(list(obj.data.bones)).name
            self.log.append(f"rename bone {bone!r} of {obj.name!r}")
            self.edit_bones(obj, lambda bones: setattr(bones[bone], "name", bone + ".renamed"))

    def delete_bone(self) -> None:
        obj = self.a_rig()
        if obj is not None and obj.data.bones:
            bone = self.rng.choice(list(obj.data.bones)).name
            self.log.append(f"delete bone {bone!r} of {obj.name!r}")
            self.edit_bones(obj, lambda bones: bones.remove(bones[bone]))

    def edit_rig_property(self) -> None:
        obj = self.a_rig()
        if obj is None:
            return
        self.saved_rig.setdefault(obj.name, obj["armrl_rig"])
        choice = self.rng.randrange(5)
        if choice == 0:
            obj["armrl_rig"] = "{not json"
        elif choice == 1:
            obj["armrl_rig"] = json.dumps({"id": "arm4", "joints": "not a list"})
        elif choice == 2:
            obj["armrl_rig"] = 7
        elif choice == 3:
            obj["armrl_unit"] = self.rng.choice(["text", 0, -1.0, float("nan")])
        else:
            obj["armrl_rig"] = self.saved_rig[obj.name]
            if "armrl_unit" in obj:
                del obj["armrl_unit"]
        self.log.append(f"edit the properties of {obj.name!r} ({choice})")

    def user_keys_rig(self) -> None:
        obj = self.a_rig()
        if obj is None or not obj.pose.bones:
            return
        bone = obj.pose.bones[0]
        bone.rotation_euler = (0.0, 0.0, 0.2)
        bone.keyframe_insert("rotation_euler", index=2, frame=1)
        bone.rotation_euler = (0.0, 0.0, 0.5)
        bone.keyframe_insert("rotation_euler", index=2, frame=15)
        action = obj.animation_data.action
        if action is not None and not action.get("armrl_made") and action.name not in self.user_actions:
            action.name = f"User Wave {len(self.user_actions)}"
            self.user_actions.add(action.name)
            self.log.append(f"the user keys {obj.name!r}: {action.name!r}")

    def delete_rig(self) -> None:
        obj = self.a_rig()
        if obj is None:
            return
        self.log.append(f"the user deletes {obj.name!r}")
        animation = obj.animation_data
        # The user's own act: the actions only this rig used are theirs to lose.
        for track in (animation.nla_tracks if animation else []):
            for strip in track.strips:
                if strip.action is not None and strip.action.users <= 1:
                    self.user_actions.discard(strip.action.name)
        if animation and animation.action is not None and animation.action.users <= 1:
            self.user_actions.discard(animation.action.name)
        bpy.data.objects.remove(obj)

    def import_alphabet(self) -> None:
        name = self.rng.choice(sorted(self.files))
        replace_all = self.rng.random() < 0.3

        def effect(before):
            document = json.loads(self.files[name].read_text())
            imported = {r["figure"]["name"]: r for r in document["figures"]}
            old = [entry for entry in before["alphabet"] if entry[0] not in imported]
            # Replaced in place, new ones after, in the file's order; or the file's figures alone.
            kept = [] if replace_all else old
            expected = [] if replace_all else [entry[0] for entry in before["alphabet"]]
            expected += [n for n in imported if n not in expected]
            names = [item.name for item in props().alphabet]  # names may repeat (a user's renaming)
            if names != expected:
                return f"the alphabet is {names}, not {expected}"
            for figure, record in imported.items():
                if json.loads(props().alphabet[figure].record_json)["actions"] != record["actions"]:
                    return f"{figure!r} is not the file's"
            if [e for e in alphabet_entries() if e[0] in {k[0] for k in kept}] != kept:
                return "the figures the file does not name were changed"
            return None

        self.operator("import_alphabet", bpy.ops.armrl.import_alphabet, effect, filepath=str(self.files[name]),
                      replace_all=replace_all)

    def train(self) -> None:
        tuned = self.ext.engine.params.load_params("tuned")
        self.operator("apply_preset", bpy.ops.armrl.apply_preset,
                      lambda before: None if props().learning_params() == tuned else "the settings are not tuned's",
                      preset="tuned")
        p = props()
        p.solver, p.episodes = 'planner', 10
        if p.task in {'FIGURE', 'ALPHABET'} or self.rng.random() < 0.7:  # a user picks a figure again
            p.task = 'FIGURE'
            p.figure = self.rng.choice(FIGURES)
        stored = {'FIGURE': p.figure, 'CURSOR': "reach_cursor"}.get(p.task, f"reach_{getattr(p.target, 'name', '')}")

        def effect(before):
            names = [item.name for item in p.alphabet]
            if stored not in names:
                return f"{stored!r} is not in the alphabet {names}"
            rig = json.loads(p.armature["armrl_rig"])["id"]
            record = json.loads(p.alphabet[stored].record_json)
            if record["rig"]["id"] != rig or not record["actions"]:
                return f"{stored!r} is a record of {record['rig']['id']!r} with actions {record['actions']!r}"
            others = [e for e in alphabet_entries() if e[0] != stored]
            if others != [e for e in before["alphabet"] if e[0] != stored]:
                return "training changed the other figures"
            return None

        self.operator("train", bpy.ops.armrl.train, effect)

    def bake(self) -> None:
        all_figures = self.rng.random() < 0.5

        def effect(before):
            p, scene = props(), bpy.context.scene
            obj = p.armature
            items = list(p.alphabet) if all_figures else [p.alphabet[p.alphabet_index]]
            animation = obj.animation_data
            if all_figures:
                track = animation.nla_tracks.get("Armature RL") if animation else None
                baked = [s.action.get("armrl_figure") if s.action else None for s in track.strips] if track else []
            else:
                baked = [animation.action.get("armrl_figure")] if animation and animation.action else []
            if baked != [item.name for item in items]:
                return f"baked {baked}, not {[item.name for item in items]}"
            frames = [(item.frame_start, item.frame_end) for item in items]
            if not all(0 < a < b for a, b in frames) or any(b >= c for (_, b), (c, _) in zip(frames, frames[1:])):
                return f"the items' frames are {frames}"
            if not scene.frame_start <= frames[0][0] or frames[-1][1] > scene.frame_end:
                return f"the scene's range {scene.frame_start}..{scene.frame_end} does not hold the bake {frames}"
            if scene.frame_current != frames[0][0]:
                return f"the frame is {scene.frame_current}, not the bake's first {frames[0][0]}"
            return None

        self.operator("bake", bpy.ops.armrl.bake, effect, all_figures=all_figures)

    def preview(self) -> None:
        at = self.rng.choice(['END', 'START'])
        p = props()
        item = p.alphabet[p.alphabet_index] if 0 <= p.alphabet_index < len(p.alphabet) else None
        animation = p.armature.animation_data if p.armature else None
        animated = animation is not None and (animation.action is not None or len(animation.nla_tracks) > 0)
        baked = item is not None and item.frame_end > 0 and animated

        def effect(before):
            scene, obj = bpy.context.scene, p.armature
            if baked:
                frame = item.frame_end if at == 'END' else item.frame_start
                return None if scene.frame_current == frame else f"the frame is {scene.frame_current}, not {frame}"
            record = json.loads(item.record_json)
            rig = self.ext.rig.rig_of_object(obj)
            pose = record["poses"][-1 if at == 'END' else 0]
            shown = [np.degrees(obj.pose.bones[j.bone].rotation_euler[2]) for j in rig.joints]
            return None if np.allclose(shown, pose, atol=1e-3) else f"the pose is {shown}, not {pose}"

        self.operator("preview", bpy.ops.armrl.preview, effect, at=at)

    def choose_figure(self) -> None:
        p = props()
        if len(p.alphabet):
            p.alphabet_index = self.rng.randrange(len(p.alphabet))

    def rename_figure(self) -> None:
        p = props()
        if len(p.alphabet):
            item = p.alphabet[self.rng.randrange(len(p.alphabet))]
            item.name = self.rng.choice([*FIGURES, "mine", "x" * 70])
            self.log.append(f"rename a figure -> {item.name!r}")

    def remove_figure(self) -> None:
        p = props()
        index = p.alphabet_index

        def effect(before):
            expected = before["alphabet"][:index] + before["alphabet"][index + 1:]
            if alphabet_entries() != expected:
                return f"the alphabet is {[e[0] for e in alphabet_entries()]}, not {[e[0] for e in expected]}"
            if len(p.alphabet) and not 0 <= p.alphabet_index < len(p.alphabet):
                return f"the active index {p.alphabet_index} is outside the list"
            return None

        self.operator("remove_figure", bpy.ops.armrl.remove_figure, effect)

    def frame_range(self) -> None:
        scene = bpy.context.scene
        scene.frame_start, scene.frame_end = sorted(self.rng.sample(range(0, 400), 2))

    def scrub(self) -> None:
        """The user moves the playhead (so a bake's or a preview's frame is not the one already shown)."""
        frame = self.rng.randrange(0, 400)
        self.log.append(f"scrub to {frame}")
        bpy.context.scene.frame_set(frame)

    def save_and_reload(self) -> None:
        path = self.folder / "fuzz.blend"
        self.log.append("save and reload")
        bpy.ops.wm.save_as_mainfile(filepath=str(path))
        bpy.ops.wm.open_mainfile(filepath=str(path))

    STEPS = (("create_rig", 3), ("choose_rig", 2), ("rename_rig", 1), ("rename_bone", 1), ("delete_bone", 1),
             ("edit_rig_property", 2), ("user_keys_rig", 2), ("delete_rig", 0.5), ("import_alphabet", 4),
             ("train", 2), ("bake", 5), ("preview", 2), ("choose_figure", 2), ("rename_figure", 1),
             ("remove_figure", 1), ("frame_range", 1), ("scrub", 1), ("save_and_reload", 1))

    def step(self) -> None:
        names, weights = zip(*self.STEPS)
        getattr(self, self.rng.choices(names, weights)[0])()
        self.check_user_data()


def alphabet_entries() -> list:
    """The alphabet as `scene_state` shows it."""
    return scene_state()["alphabet"]


@pytest.fixture
def alphabet_files(ext, records, tmp_path):
    """Good and bad alphabet files: the session's two figures, one of them, and files the loader refuses."""
    save = ext.engine.records.save_alphabet
    good = save(tmp_path / "good.json", records)
    one = save(tmp_path / "one.json", records[:1])
    text = good.read_text()
    bad = {"truncated": text[: len(text) // 2],
           "surrogate": text.replace('"quartercircle"', '"quarter\\ud800"', 1),
           "twice": text.replace('"vline"', '"quartercircle"'),
           "version": text.replace('"version": 1', '"version": 9', 1),
           "string rig": text.replace('"step_deg": 10.0', '"step_deg": "10"', 1)}
    files = {"good": good, "one": one}
    for name, content in bad.items():
        files[name] = tmp_path / f"{name}.json"
        files[name].write_text(content, encoding="utf-8", errors="surrogatepass")
    return files


@pytest.mark.parametrize("seed", SEEDS)
def test_random_sequences_of_operators(ext, alphabet_files, tmp_path, seed):
    fuzz = Fuzz(ext, random.Random(seed), alphabet_files, tmp_path)
    fuzz.log.append(f"seed {seed}")
    for _ in range(STEPS):
        fuzz.step()
    for name, count in fuzz.succeeded.items():
        SUCCEEDED[name] = SUCCEEDED.get(name, 0) + count
    RAN.add(seed)


def test_every_operator_succeeded_and_was_checked_in_some_sequence():
    """Effects are checked only on successes: some sequence must have had each operator succeed
    (with make test's four seeds of 100 steps every one does)."""
    if RAN != set(SEEDS):
        pytest.skip("not every seed ran")
    operators = {"create_rig", "apply_preset", "import_alphabet", "train", "bake", "preview", "remove_figure"}
    assert operators <= set(SUCCEEDED), SUCCEEDED
