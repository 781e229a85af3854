import math

import numpy as np
import pytest

from armature_rl.common.errors import ArmatureRLError
from armature_rl.writing.glyphs import glyph_set
from armature_rl.writing.text_layout import TextDoesNotFit, check_reachable, largest_height_within, layout_text, to_thesis

from .oracles import disc_reach, to_board

A1, A2, C = 85.0, 55.0, 63.0
MARGIN = 2.0
RADIUS = math.sqrt((A1 + A2) ** 2 - C ** 2) - MARGIN  # the hand's disc on the board z = c, less a margin
REACH = f"a disc of radius {RADIUS:.0f} on the board"


@pytest.fixture(scope="module")
def glyphs():
    return glyph_set()


def test_letters_follow_each_other_by_their_advance(glyphs):
    layout = layout_text("HEL", glyphs, 30, origin=(-50, 10), align="left", letter_spacing=0.1)
    assert [letter.char for letter in layout.letters] == list("HEL")
    origins = [letter.origin for letter in layout.letters]
    assert origins[0] == (-50, 10)
    assert origins[1][0] == pytest.approx(-50 + (glyphs["H"].advance + 0.1) * 30)
    assert origins[2][0] == pytest.approx(origins[1][0] + (glyphs["E"].advance + 0.1) * 30)
    h = layout.letters[0]
    ink = np.concatenate(h.strokes_uv)
    assert ink[:, 1].min() == pytest.approx(10) and ink[:, 1].max() == pytest.approx(40)  # baseline, cap height
    assert len(h.strokes_uv) == len(glyphs["H"].strokes)


def test_a_space_moves_on_without_chalk(glyphs):
    layout = layout_text("I I", glyphs, 20, origin=(0, 0), align="left")
    assert [letter.char for letter in layout.letters] == ["I", "I"]
    gap = layout.letters[1].origin[0] - layout.letters[0].origin[0]
    assert gap == pytest.approx((glyphs["I"].advance + glyphs[" "].advance) * 20)


def test_the_board_reads_unmirrored_from_behind_the_character(glyphs):
    layout = layout_text("AB", glyphs, 30, board_z=C)
    for letter in layout.letters:
        for uv, xyz in zip(letter.strokes_uv, letter.strokes):
            np.testing.assert_array_equal(xyz[:, 0], -uv[:, 0])
            np.testing.assert_array_equal(xyz[:, 1], uv[:, 1])
            assert np.all(xyz[:, 2] == C)
    a, b = layout.letters
    assert a.strokes[0][:, 0].min() > b.strokes[0][:, 0].max()  # reading order runs toward thesis -x
    np.testing.assert_array_equal(to_board(to_thesis(a.strokes_uv[0], C)), a.strokes_uv[0])


def test_line_breaks_and_alignment(glyphs):
    height, pitch = 25, 1.5
    for align in ("left", "centre", "right"):
        layout = layout_text("HELLO\nW", glyphs, height, origin=(5, 0), line_spacing=pitch, align=align)
        assert layout.lines == ("HELLO", "W")
        first = [l for l in layout.letters if l.line == 0]
        (second,) = [l for l in layout.letters if l.line == 1]
        assert second.origin[1] == pytest.approx(-pitch * height)
        assert all(l.origin[1] == 0 for l in first)
        width0 = sum(glyphs[c].advance for c in "HELLO") * height
        width1 = glyphs["W"].advance * height
        start0, start1 = first[0].origin[0], second.origin[0]
        expected = {"left": (5, 5), "centre": (5 - width0 / 2, 5 - width1 / 2), "right": (5 - width0, 5 - width1)}
        assert (start0, start1) == pytest.approx(expected[align])


def test_the_centre_places_the_block_from_cap_height_to_last_baseline(glyphs):
    layout = layout_text("HI\nHI", glyphs, 20, centre=(10, -5), line_spacing=2.0)
    tops = [np.concatenate(l.strokes_uv)[:, 1].max() for l in layout.letters if l.line == 0]
    bottoms = [np.concatenate(l.strokes_uv)[:, 1].min() for l in layout.letters if l.line == 1]
    assert (max(tops) + min(bottoms)) / 2 == pytest.approx(-5)
    u0, _, u1, _ = layout.bounds()
    block = sum(glyphs[c].advance for c in "HI") * 20
    assert layout.letters[0].origin[0] == pytest.approx(10 - block / 2)
    assert u0 > 10 - block / 2 and u1 < 10 + block / 2


def test_word_wrap_at_the_maximum_width(glyphs):
    layout = layout_text("the quick brown fox jumps", glyphs, 20, max_width=150, align="left")
    assert layout.lines == ("the quick", "brown fox", "jumps")
    for number in range(3):
        ink = np.concatenate([s for l in layout.letters if l.line == number for s in l.strokes_uv])
        assert ink[:, 0].max() - layout.letters[0].origin[0] <= 150
    assert layout_text("ab\ncd ef", glyphs, 20, max_width=1000).lines == ("ab", "cd ef")
    with pytest.raises(ArmatureRLError, match=r"the word 'jumps' is .* wider than the maximum line width 50"):
        layout_text("fox jumps", glyphs, 20, max_width=50)


def test_strokes_are_sampled_at_the_spacing(glyphs):
    layout = layout_text("Sg", glyphs, 30, spacing=2.0)
    for stroke in layout.strokes():
        assert np.linalg.norm(np.diff(stroke, axis=0), axis=1).max() <= 2.0 + 1e-9
    assert len(layout.points()) == sum(len(s) for s in layout.strokes())


@pytest.mark.parametrize("kwargs,message", [
    (dict(text="héllo"), r"no glyph for 'é' \(character 2 of 'héllo'\)"),
    (dict(text=" \n "), "nothing to write"),
    (dict(height=0), "letter height must be a positive number"),
    (dict(align="middle"), "align must be one of left, centre, right"),
    (dict(centre=(0, 0), origin=(0, 0)), "not both"),
    (dict(origin=(0, "x")), r"origin must be a board point"),
    (dict(spacing=1e-9), "stroke points at spacing"),
    (dict(text=7), "must be a string"),
])
def test_layout_mistakes_are_refused(glyphs, kwargs, message):
    args = dict(text="hello", height=30)
    args.update(kwargs)
    with pytest.raises(ArmatureRLError, match=message):
        layout_text(args.pop("text"), glyphs, args.pop("height"), **args)


def test_text_within_the_arms_disc_passes(glyphs):
    check_reachable(layout_text("HELLO\nWORLD", glyphs, 30, spacing=2.0), disc_reach(RADIUS), tolerance=0.0)


def test_text_too_large_says_its_size_and_the_largest_height_that_fits(glyphs):
    reach = disc_reach(RADIUS)
    layout = layout_text("HELLO WORLD", glyphs, 30, spacing=2.0)
    with pytest.raises(TextDoesNotFit) as error:
        check_reachable(layout, reach, tolerance=0.0, reach=REACH)
    width, height = layout.size()
    message = str(error.value)
    assert message.startswith(f"'HELLO WORLD' at height 30 needs {width:.0f} x {height:.0f} units; ")
    assert "beyond a disc of radius 123 on the board: the largest height that fits is " in message
    largest = error.value.largest_height
    assert message.endswith(f"is {largest:g}") and 20 < largest < 30
    check_reachable(layout.at_height(largest), reach, tolerance=0.0)  # it really fits
    with pytest.raises(TextDoesNotFit):  # and a hair bigger does not
        check_reachable(layout.at_height(largest + 0.1), reach, tolerance=0.0)
    # The text scales about its centre, the disc's: its farthest point is at most 0.1 / height inside.
    farthest = np.hypot(*layout.at_height(largest).points()[:, :2].T).max()
    assert RADIUS * largest / (largest + 0.1) < farthest <= RADIUS


def test_a_tolerance_admits_points_just_out_of_reach(glyphs):
    layout = layout_text("HELLO WORLD", glyphs, 30, spacing=2.0)
    farthest = disc_reach(RADIUS)(layout.points()).max()
    check_reachable(layout, disc_reach(RADIUS), tolerance=farthest + 1e-9)
    with pytest.raises(TextDoesNotFit):
        check_reachable(layout, disc_reach(RADIUS), tolerance=farthest - 0.1)


def test_text_placed_out_of_reach_fits_at_no_height(glyphs):
    layout = layout_text("Hi", glyphs, 20, centre=(200, 0))
    with pytest.raises(TextDoesNotFit, match="no letter height fits there") as error:
        check_reachable(layout, disc_reach(RADIUS))
    assert error.value.largest_height == 0




@pytest.mark.parametrize("unit_width, max_width, height", [(0.25, 0.3, 1.2), (1.0, 0.3, 0.3), (3.0, 0.7, 0.2)])
def test_the_largest_height_within_a_line_is_the_rounded_one_that_fits(unit_width, max_width, height):
    """The height tested is the one returned: 12 * 0.1 * 0.25 overflows 0.3, round(1.2, 6) * 0.25 does not
    (issue 36, 15: it said 1.1)."""
    from armature_rl.writing.text_layout import largest_height_within

    assert largest_height_within(unit_width, max_width) == height
    assert height * unit_width <= max_width < round(height + 0.1, 6) * unit_width


@pytest.mark.parametrize("unit_width,height", [(0.025, 4.3), (0.025, 10.7), (0.6, 6.9), (0.6, 7.1)])
def test_a_line_exactly_as_wide_as_the_word_gets_that_height_as_written(unit_width, height):
    """A word ``unit_width`` letter heights wide on a line exactly ``height`` letters' width: the largest
    height is ``height`` itself (the float division's 0.99999... is not a step less), and it is the
    decimal the message prints (not 10.700000000000001)."""
    largest = largest_height_within(unit_width, height * unit_width)
    assert largest == height and f"{largest}" == f"{height}"


@pytest.mark.parametrize("unit_width,max_width", [(1.0, 0.05), (3.0, 0.2)])
def test_a_line_narrower_than_the_smallest_height_fits_none(unit_width, max_width):
    """Under one step of HEIGHT_RESOLUTION the word does not fit at any height: 0, not the smallest step."""
    assert largest_height_within(unit_width, max_width) == 0.0
