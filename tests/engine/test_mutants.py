"""Tests a review's one-line mutants survived (issue 19): each fails on its mutant.

`make mutants` (tools/mutants.py) applies those mutants, and more, one at a time and runs the test
files named for each; this file holds the engine's share."""

import os
from pathlib import Path

import numpy as np
import pytest

from armature_rl.core.rig_file import _similarity
from armature_rl.drawing.chalk import _brute_distances, distances_to_segments, pen_at_frames
from armature_rl.common.errors import ArmatureRLError
from armature_rl.writing.glyphs import glyph_set
from armature_rl.common.safe_io import check_output_path, write_text_safely
from armature_rl.writing.text_layout import TextDoesNotFit, _line_width, check_reachable, layout_text

from .oracles import disc_reach


@pytest.mark.parametrize("scale", [(1, 2, 1), (2, 1, 1), (1, 1, 0.5)])
def test_a_chain_frame_with_a_non_uniform_scale_is_refused(scale):
    frame = np.diag([*scale, 1.0])
    with pytest.raises(ArmatureRLError, match="uniform scale"):
        _similarity(frame, "frame")
    _similarity(np.diag([2.0, 2.0, 2.0, 1.0]), "frame")  # uniform: kept
    turned = np.eye(4)
    turned[:3, :3] = [[0, -3, 0], [3, 0, 0], [0, 0, 3]]
    _similarity(turned, "frame")
    with pytest.raises(ArmatureRLError):
        _similarity(np.diag([-1.0, -1.0, -1.0, 1.0]), "frame")  # a mirror is no rotation


def test_distances_to_segments_equal_brute_force_on_long_segments():
    """A property test over seeded random cases: long segments (up to 60 units) among short ones,
    points near and far, in 2 and 3 dimensions; the cells must hold every segment in reach."""
    rng = np.random.default_rng(19)
    for case in range(60):
        dims = 2 + case % 2
        count = int(rng.integers(1, 40))
        starts = rng.uniform(-50, 50, (count, dims))
        lengths = np.where(rng.random(count) < 0.3, rng.uniform(20, 60, count), rng.uniform(0, 3, count))
        directions = rng.normal(size=(count, dims))
        directions /= np.linalg.norm(directions, axis=1, keepdims=True)
        ends = starts + directions * lengths[:, None]
        points = np.concatenate([rng.uniform(-70, 70, (80, dims)),
                                 starts + rng.normal(scale=2.0, size=(count, dims)),
                                 0.5 * (starts + ends) + rng.normal(scale=3.0, size=(count, dims))])
        radius = float(rng.choice([1.0, 4.0, 10.0]))
        got = distances_to_segments(points, starts, ends, radius=radius)
        want = _brute_distances(points, starts, ends, 1 << 16)
        np.testing.assert_allclose(got, want, atol=1e-9, err_msg=f"case {case}")


def test_pen_at_frames_at_the_first_frame_and_between_poses():
    pose_frames = np.array([1.0, 5.0, 9.0, 13.0])
    pen = [True, True, False, True]
    at = pen_at_frames(pen, pose_frames, np.array([1.0, 3.0, 5.0, 7.0, 9.0, 11.0, 13.0]))
    # a pose's own frame is down when the pose is (the first's too); between poses only when both ends are
    assert at.tolist() == [True, True, True, False, False, False, True]
    assert pen_at_frames([False, True], np.array([1.0, 5.0]), np.array([1.0]))[0] == False  # noqa: E712
    assert pen_at_frames([True, False], np.array([1.0, 5.0]), np.array([1.0]))[0] == True  # noqa: E712
    assert pen_at_frames(None, pose_frames, pose_frames) is None


def test_word_wrap_at_exactly_the_line_width_keeps_the_words_on_one_line():
    glyphs = glyph_set("single_stroke")
    width = _line_width("HI HI", glyphs, 0.0) * 20.0
    assert layout_text("HI HI", glyphs, 20.0, max_width=width).lines == ("HI HI",)
    assert layout_text("HI HI", glyphs, 20.0, max_width=width - 1e-6).lines == ("HI", "HI")


def test_a_failed_replace_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    target = tmp_path / "out.json"
    target.write_text("old")

    def fail(_source, _target):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError):
        write_text_safely(target, "new", force=True)
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.json"]
    monkeypatch.undo()
    write_text_safely(target, "new", force=True)
    assert target.read_text() == "new" and sorted(p.name for p in tmp_path.iterdir()) == ["out.json"]


def test_a_folder_that_is_not_writable_is_refused(tmp_path, monkeypatch):
    """Tests run as root, who may write anywhere: os.access is made to say no for this folder."""
    real = os.access
    monkeypatch.setattr(os, "access", lambda path, mode: False if Path(path) == tmp_path else real(path, mode))
    with pytest.raises(ArmatureRLError, match="is not writable"):
        check_output_path(tmp_path / "x.json")
    with pytest.raises(ArmatureRLError, match="is not writable"):
        write_text_safely(tmp_path / "x.json", "text")
    assert not (tmp_path / "x.json").exists()


def test_the_largest_height_that_fits_is_the_largest_multiple_of_the_resolution():
    """A reach the arm's length does not bound (a disc of radius 25): the search's own checks decide,
    and it ends on the largest multiple of 0.1 that fits (one more does not)."""
    layout = layout_text("HI", glyph_set("single_stroke"), 40.0, centre=(0.0, 0.0), spacing=1.0)
    reach = disc_reach(25.0)

    def fits(height):
        return bool((reach(layout.at_height(height).points()) <= 1.0).all())

    with pytest.raises(TextDoesNotFit) as error:
        check_reachable(layout, reach, tolerance=1.0, bound=lambda points: np.full(len(points), -1.0))
    largest = error.value.largest_height
    assert round(largest * 10, 6).is_integer() and 0 < largest < 40
    assert fits(largest) and not fits(round(largest + 0.1, 6))


@pytest.mark.parametrize("radius,largest", [(5.0, 8.7), (7.3, 12.0), (12.0, 18.9), (15.0, 23.3), (25.0, 37.8)])
def test_the_search_stops_on_the_largest_step_that_fits_not_one_below(radius, largest):
    """The bisection ends where one step of 0.1 separates a height that fits from one that does not
    (docs/writing.md: the largest fitting letter height, a multiple of 0.1). Pinned against a scan of every
    step: a search stopping two steps apart ends one step low on some reaches (7.3, 12, 15 here)."""
    layout = layout_text("HI", glyph_set("single_stroke"), 40.0, centre=(0.0, 0.0), spacing=1.0)
    reach = disc_reach(radius)
    steps = 0  # the scan: the disc is centred on the anchor, so fitting is monotone in the height
    while (reach(layout.at_height((steps + 1) / 10).points()) <= 1.0).all():
        steps += 1
    assert round(steps / 10, 6) == largest
    with pytest.raises(TextDoesNotFit) as error:
        check_reachable(layout, reach, tolerance=1.0, bound=lambda points: np.full(len(points), -1.0))
    assert error.value.largest_height == largest
    assert f"the largest height that fits is {largest:g}" in str(error.value)
