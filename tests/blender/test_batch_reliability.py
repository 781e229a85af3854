"""The batch command's fourth reliability round (issue 36): short strokes bake with the human timing,
the learning survives whatever fails after it, every output and the start frame are checked before
any learning, the video has the size asked for and a fast hand draws each stroke once.

Blender's own failures (a render or an export that raises, as a full disk makes them) are stood in
for by making the batch command's call of that output raise RuntimeError, what bpy.ops raise; the
bake's failure is a real one (a start frame the learned path does not fit after).
"""

from __future__ import annotations

import importlib
import json
import os
import tempfile
from pathlib import Path

import bpy
import pytest
from _helpers import create_rig, op_error, props

from .test_chain import metarig, rigify  # noqa: F401 - a fixture

MAX_FRAME = 1048574


@pytest.fixture(scope="module")
def batch(addon):
    return importlib.import_module(addon + ".batch")


@pytest.fixture(scope="module")
def modules(addon):
    return {name: importlib.import_module(f"{addon}.{name}")
            for name in ("batch.commands", "armature_rl.files.records", "scene.store")}


def run(batch, *argv) -> int:
    return batch.main([str(a) for a in argv])


def traces(path: Path) -> list:
    """The chalk strokes of a written .blend (their names)."""
    bpy.ops.wm.open_mainfile(filepath=str(path), load_ui=False)
    try:
        return sorted(o.name for o in bpy.data.objects if o.get("armrl_role") == "trace")
    finally:
        bpy.ops.wm.read_homefile(use_empty=True)


@pytest.fixture(scope="module")
def written_hi(batch, tmp_path_factory):
    """"hi" written with the defaults (the human timing): its folder, .blend and record."""
    out = tmp_path_factory.mktemp("hi")
    code = run(batch, "write", "hi", "--blend", out / "hi.blend", "--json", out / "hi.json")
    assert code == 0
    return out, out / "hi.blend", json.loads((out / "hi.json").read_text())


@pytest.fixture
def unwritable_folder(tmp_path):
    """A folder no file can be made in: read-only by its mode, or, for root (whom a mode does not
    stop), sysfs, where nobody creates files."""
    folder = tmp_path / "read-only"
    folder.mkdir()
    folder.chmod(0o555)
    try:
        os.close(tempfile.mkstemp(dir=folder)[0])
    except OSError:
        yield folder
    else:
        yield Path("/sys/kernel")
    folder.chmod(0o755)


def no_traceback(capfd) -> tuple[str, str]:
    captured = capfd.readouterr()
    assert "Traceback" not in captured.err + captured.out, captured.err
    return captured.out, captured.err


# -- 1: strokes and pen-up moves under 9 units ------------------------------------------------------------
@pytest.mark.parametrize("argv", [["i"], ["HI", "--letter-height", "6"]], ids=["i", "HI at 6"])
def test_short_strokes_bake_with_the_human_timing(batch, tmp_path, capfd, argv):
    """The smoothing's kernel is wider than these strokes and moves: the bake raised a traceback after
    the learning, and wrote nothing."""
    code = run(batch, "write", *argv, "--blend", tmp_path / "t.blend")
    out, err = no_traceback(capfd)
    assert code == 0, err
    assert (tmp_path / "t.blend").exists() and len(traces(tmp_path / "t.blend")) >= 2, out


def test_a_figure_at_two_centimetres_bakes_on_a_chain(batch, rigify, ext, tmp_path, capfd):
    name = metarig().name
    scene = tmp_path / "metarig.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(scene))
    code = run(batch, "draw", "--open", scene, "--armature", name, "--chain", "upper_arm.L:hand.L",
               "--figures", "vline", "--size", 0.02, "--blend", tmp_path / "small.blend")
    out, err = no_traceback(capfd)
    assert code == 0, err
    kept = tmp_path / "small.learned.json"
    assert f"wrote alphabet: {kept} (what was learned)" in out and len(traces(tmp_path / "small.blend")) == 1


def test_hi_bakes_and_the_panels_bake_of_it_too(written_hi, ext):
    _out, blend, record = written_hi
    assert len(traces(blend)) >= 3  # h's two strokes and i's
    create_rig()
    ext.store.store_records(props(), [record])
    assert bpy.ops.armrl.bake() == {'FINISHED'}
    assert props().alphabet["hi"].frame_end > props().alphabet["hi"].frame_start


# -- 2: the learning survives -------------------------------------------------------------------------------------
def test_a_bake_that_fails_after_the_learning_keeps_the_record_beside_the_blend(batch, tmp_path, capfd, modules):
    """A start frame the learned path does not fit after (the check before learning lets it through:
    the ideal path is shorter): the bake fails, and the record is on disk, told, and redoes the rest."""
    blend = tmp_path / "late.blend"
    code = run(batch, "write", "hi", "--blend", blend, "--start-frame", MAX_FRAME - 40)
    out, err = no_traceback(capfd)
    assert code == 2 and "past Blender's last frame" in err and not blend.exists(), err
    kept = tmp_path / "late.learned.json"
    assert f"wrote json: {kept}" in out and "draw --from" in out
    record, = modules["armature_rl.files.records"].load_alphabet(kept)
    assert record["text"] == "hi" and record["actions"]
    # ... and the rest is done from it, learning nothing.
    assert run(batch, "draw", "--from", kept, "--blend", blend) == 0
    out, _err = no_traceback(capfd)
    assert "learning" not in out and blend.exists()


def test_the_record_goes_to_json_when_asked_and_a_taken_name_is_kept(batch, tmp_path, capfd):
    (tmp_path / "late.learned.json").write_text("mine")
    code = run(batch, "write", "i", "--blend", tmp_path / "late.blend", "--start-frame", MAX_FRAME - 30)
    assert code == 2 and (tmp_path / "late.learned.json").read_text() == "mine"
    assert (tmp_path / "late-2.learned.json").exists()
    code = run(batch, "write", "i", "--blend", tmp_path / "late.blend", "--json", tmp_path / "i.json",
               "--start-frame", MAX_FRAME - 30)
    out, _err = no_traceback(capfd)
    assert code == 2 and json.loads((tmp_path / "i.json").read_text())["text"] == "i"
    assert not (tmp_path / "late-3.learned.json").exists()


@pytest.mark.parametrize("failing", ["render_still", "export_glb"])
def test_a_render_or_an_export_that_fails_keeps_the_learning(batch, modules, tmp_path, capfd, monkeypatch, failing):
    def fail(*args, **kwargs):
        raise RuntimeError("Error: cannot write (No space left on device)")

    monkeypatch.setattr(modules["batch.commands"], failing, fail)
    blend = tmp_path / "v.blend"
    code = run(batch, "draw", "--figures", "vline", "--preset", "tuned", "--blend", blend,
               "--render", tmp_path / "v.png", "--glb", tmp_path / "v.glb", "--width", 32, "--height", 24,
               "--engine", "WORKBENCH")
    out, err = no_traceback(capfd)
    assert code == 1 and "No space left on device" in err and blend.exists()
    kept = tmp_path / "v.learned.json"
    records = modules["armature_rl.files.records"].load_alphabet(kept)
    assert [r["figure"]["name"] for r in records] == ["vline"] and f"wrote alphabet: {kept}" in out


def test_the_panels_bake_that_fails_keeps_the_learned_records(written_hi, ext):
    _out, _blend, record = written_hi
    create_rig()
    ext.store.store_records(props(), [record])
    before = [(item.name, item.record_json) for item in props().alphabet]
    props().start_frame = MAX_FRAME - 40
    assert "past Blender's last frame" in op_error(bpy.ops.armrl.bake)
    assert [(item.name, item.record_json) for item in props().alphabet] == before
    props().start_frame = 1
    assert bpy.ops.armrl.bake() == {'FINISHED'}


# -- 14: every output, and the start frame, before any learning --------------------------------------------
def refused_before_learning(capfd, code: int) -> str:
    out, err = no_traceback(capfd)
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2 and len(lines) == 1, err
    assert "learning" not in out and "learned" not in out, out
    return lines[0]


@pytest.mark.parametrize("command", [["draw", "--figures", "vline"], ["write", "hi"]], ids=["draw", "write"])
def test_a_bvh_in_a_folder_that_refuses_files_is_refused_before_learning(batch, tmp_path, capfd, command,
                                                                         unwritable_folder):
    code = run(batch, *command, "--blend", tmp_path / "x.blend", "--bvh", unwritable_folder / "x.bvh")
    assert "is not writable" in refused_before_learning(capfd, code)
    assert not (tmp_path / "x.blend").exists()


@pytest.mark.parametrize("command", [["draw", "--figures", "vline"], ["write", "hi"]], ids=["draw", "write"])
def test_a_start_frame_near_the_last_frame_is_refused_before_learning(batch, tmp_path, capfd, command):
    code = run(batch, *command, "--blend", tmp_path / "x.blend", "--start-frame", MAX_FRAME - 5)
    line = refused_before_learning(capfd, code)
    assert f"--start-frame {MAX_FRAME - 5} leaves 5 frames before Blender's last frame" in line
    start = int(line.split("start at frame ")[1].split()[0])
    assert start < MAX_FRAME - 5 and not list(tmp_path.iterdir())


# -- 7: the video's size, a fast hand ----------------------------------------------------------------------------
def test_the_video_has_the_size_asked_for(batch, written_hi, tmp_path):
    _out, _blend, record = written_hi
    (tmp_path / "hi.json").write_text(json.dumps(record))
    for size, expected in (([], (360, 270)), (["--width", 200, "--height", 120], (200, 120))):
        video = tmp_path / f"v{len(size)}.mp4"
        assert run(batch, "draw", "--from", tmp_path / "hi.json", "--blend", tmp_path / f"v{len(size)}.blend",
                   "--video", video, "--video-step", 20, *size) == 0
        clip = bpy.data.movieclips.load(str(video))
        try:
            assert tuple(clip.size) == expected
        finally:
            bpy.data.movieclips.remove(clip)


def test_a_fast_hand_draws_each_stroke_once(batch, written_hi, tmp_path):
    """At --speed 100000 every move took the least time, 0.01 frames: Blender merged keys that close, and
    the played tip left the board mid-stroke (8 strokes for "hi"'s 3)."""
    out, blend, _record = written_hi
    fast = tmp_path / "fast.blend"
    assert run(batch, "bake", "--from", out / "hi.json", "--blend", blend, "--out", fast, "--speed", 100000) == 0
    assert len(traces(fast)) == len(traces(blend))


# -- 6: the key tolerance on a chain ------------------------------------------------------------------------------
def chain_keys(path: Path, bones) -> int:
    """The keys of our actions on the chain's bones, in a written .blend."""
    bpy.ops.wm.open_mainfile(filepath=str(path), load_ui=False)
    try:
        count = 0
        for action in bpy.data.actions:
            if action.get("armrl_role") != "action":
                continue
            curves = ([c for layer in action.layers for strip in layer.strips for bag in strip.channelbags
                       for c in bag.fcurves] if hasattr(action, "layers") else list(action.fcurves))
            count += sum(len(c.keyframe_points) for c in curves if c.group is not None and c.group.name in bones)
        return count
    finally:
        bpy.ops.wm.read_homefile(use_empty=True)


def test_the_key_tolerance_thins_a_chains_keys_by_its_tip(batch, rigify, ext, tmp_path, capfd):
    """A metarig's quaternion arm drawing with `fine`: 0, 0.5 and 2 units gave the same keys, about 3 a
    frame on the upper arm (the chain's action was made before the fit ran); now a larger tolerance keeps
    fewer, and the chalk is drawn in as many strokes."""
    name = metarig().name  # the command opens files: the object's reference goes
    scene, alphabet = tmp_path / "metarig.blend", tmp_path / "arm.json"
    bpy.ops.wm.save_as_mainfile(filepath=str(scene))
    bones = ("upper_arm.L", "forearm.L", "hand.L")
    drawn = tmp_path / "t0.blend"
    code = run(batch, "draw", "--open", scene, "--armature", name, "--chain", "upper_arm.L:hand.L",
               "--figures", "quartercircle", "--blend", drawn, "--key-tolerance", 0, "--save-alphabet", alphabet,
               "--motion", "learned")  # the key tolerance is the learned poses' (the smooth motion fits its own)
    assert code == 0, no_traceback(capfd)
    keys, strokes = {0: chain_keys(drawn, bones)}, {0: len(traces(drawn))}
    for tolerance in (0.5, 2):
        out = tmp_path / f"t{tolerance}.blend"
        code = run(batch, "bake", "--from", alphabet, "--blend", drawn, "--out", out, "--key-tolerance", tolerance,
                   "--motion", "learned")
        assert code == 0, no_traceback(capfd)
        keys[tolerance], strokes[tolerance] = chain_keys(out, bones), len(traces(out))
    assert keys[0] > keys[0.5] > 2 * keys[2], keys
    assert strokes[0.5] == strokes[0] and strokes[2] == strokes[0], strokes
