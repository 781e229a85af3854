import os
import stat

import pytest

from armature_rl.common.errors import ArmatureRLError
from armature_rl.common.safe_io import check_output_path, write_text_safely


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
