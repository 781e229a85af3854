import os
import stat

import pytest

from armature_rl.common.errors import ArmatureRLError
from armature_rl.common.safe_io import check_output_folder, check_output_path, write_text_safely


def test_writes_whole_and_keeps_an_existing_file_unless_forced(tmp_path):
    target = tmp_path / "out.json"
    assert write_text_safely(target, "one") == target and target.read_text() == "one"
    with pytest.raises(ArmatureRLError, match="exists and is kept; allow overwriting"):
        write_text_safely(target, "two")
    assert target.read_text() == "one"
    write_text_safely(target, "two", force=True)
    assert target.read_text() == "two"
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~_umask()
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"]  # no temporary left


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@pytest.mark.parametrize("target,message", [
    (lambda t: t / "a_file" / "x.json", "is a file, not a folder"),
    (lambda t: t / "missing" / "x.json", "does not exist"),
    (lambda t: str(t / "nul\x00.json"), "NUL"),
    (lambda t: t, "is a folder"),
])
def test_bad_targets_are_refused_before_writing(tmp_path, target, message):
    (tmp_path / "a_file").write_text("")
    with pytest.raises(ArmatureRLError, match=message):
        check_output_path(target(tmp_path), force=True)
    with pytest.raises(ArmatureRLError, match=message):
        write_text_safely(target(tmp_path), "x", force=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


def test_suffixes_and_home(tmp_path):
    with pytest.raises(ArmatureRLError, match="must end with .json or .txt"):
        check_output_path(tmp_path / "x.csv", suffixes=(".json", ".txt"))
    assert check_output_path(tmp_path / "X.JSON", suffixes=(".json",)) == tmp_path / "X.JSON"
    assert check_output_path("~/x.json", force=True) == check_output_path(os.path.expanduser("~/x.json"), True)


def test_a_fifo_is_never_replaced_even_with_force(tmp_path):
    fifo = tmp_path / "pipe.json"
    os.mkfifo(fifo)
    for force in (False, True):
        with pytest.raises(ArmatureRLError, match="is not a regular file.*never replaced"):
            write_text_safely(fifo, "x", force=force)
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)


def test_a_device_node_is_never_replaced(tmp_path):
    with pytest.raises(ArmatureRLError, match="/dev/null is not a regular file"):
        check_output_path("/dev/null", force=True)


def test_a_symbolic_link_is_never_replaced_even_with_force(tmp_path):
    real = tmp_path / "real.json"
    real.write_text("mine")
    link, dangling = tmp_path / "link.json", tmp_path / "dangling.json"
    link.symlink_to(real)
    dangling.symlink_to(tmp_path / "nowhere.json")
    for target in (link, dangling):
        for force in (False, True):
            with pytest.raises(ArmatureRLError, match="is a symbolic link and is kept"):
                write_text_safely(target, "x", force=force)
        assert target.is_symlink()
    assert real.read_text() == "mine" and not (tmp_path / "nowhere.json").exists()


def test_a_folder_that_refuses_files_is_refused_whatever_its_mode_says(unwritable_folder):
    """Root passes every mode check, and a read-only mount says no only when a file is made: the check
    makes one (issue 36, 14: --bvh into such a folder failed after the learning)."""
    with pytest.raises(ArmatureRLError, match="is not writable"):
        check_output_path(unwritable_folder / "x.bvh", suffixes=(".bvh",))
    assert not (unwritable_folder / "x.bvh").exists()


@pytest.mark.parametrize("target,message", [
    (lambda t: "", "--out is an empty name: name a folder"),
    (lambda t: " ", "--out is an empty name: name a folder"),
    (lambda t: t / "a_file", "--out names a file, not a folder"),
    (lambda t: t / "a_file" / "runs", "--out cannot be made: .*a_file is a file, not a folder"),
])
def test_an_output_folder_is_a_named_writable_folder(tmp_path, target, message):
    (tmp_path / "a_file").write_text("")
    with pytest.raises(ArmatureRLError, match=message):
        check_output_folder(target(tmp_path), "--out")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


def test_an_output_folder_to_be_made_is_checked_where_it_would_be(tmp_path, unwritable_folder):
    assert check_output_folder(tmp_path / "new" / "runs") == tmp_path / "new" / "runs"
    assert check_output_folder(tmp_path) == tmp_path
    assert not (tmp_path / "new").exists() and not list(tmp_path.glob(".armrl-probe-*"))
    for folder in (unwritable_folder, unwritable_folder / "new"):
        with pytest.raises(ArmatureRLError, match="is not writable"):
            check_output_folder(folder)
