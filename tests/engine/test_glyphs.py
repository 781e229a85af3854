import copy
import json
import math

import numpy as np
import pytest

from armature_rl.common.errors import ArmatureRLError
from armature_rl.writing.glyphs import (REQUIRED_CHARS, Arc, Line, glyph_set, glyph_set_from_dict, glyph_set_names,
                                glyph_strokes)
from armature_rl.common.presets import SHIPPED_PRESETS, read_json_file

SHIPPED = SHIPPED_PRESETS / "glyphs" / "single_stroke.json"


@pytest.fixture(scope="module")
def glyphs():
    return glyph_set()


def test_every_required_character_has_a_glyph(glyphs):
    assert glyph_set_names() == ["single_stroke"]
    assert set(REQUIRED_CHARS) <= set(glyphs.chars())
    assert all(glyphs[c].strokes for c in REQUIRED_CHARS if c != " ")
    assert glyphs[" "].strokes == () and glyphs[" "].advance > 0
    assert (glyphs.cap_height, glyphs.x_height, glyphs.descender) == (1.0, 0.6, -0.3)


def test_every_glyph_lies_inside_its_cell(glyphs):
    for char, glyph in glyphs.glyphs.items():
        for stroke in glyph_strokes(glyph, 0.005):
            assert stroke[:, 0].min() >= 0 and stroke[:, 0].max() <= glyph.advance, char
            assert stroke[:, 1].min() >= -0.35 and stroke[:, 1].max() <= 1.05, char


def test_capitals_and_digits_stand_on_the_baseline_and_reach_the_cap_height(glyphs):
    for char in "ABCDEFGHIJKLMNOPRSTUVWXYZ0123456789":
        ink = np.concatenate(glyph_strokes(glyphs[char], 0.005))
        assert ink[:, 1].min() == pytest.approx(0, abs=0.01), char
        assert ink[:, 1].max() == pytest.approx(1, abs=0.01), char
    for char in "acemnorsuvwxz":
        assert np.concatenate(glyph_strokes(glyphs[char], 0.005))[:, 1].max() == pytest.approx(0.6, abs=0.01), char


def test_the_shipped_strokes_are_continuous_to_1e_6():
    # Read the raw file: the loader's own join tolerance is looser, for hand-written sets.
    for char, glyph in glyph_set_from_dict(read_json_file(SHIPPED)).glyphs.items():
        for s, stroke in enumerate(glyph.strokes):
            for before, after in zip(stroke[:-1], stroke[1:]):
                assert math.dist(before.end, after.start) < 1e-6, (char, s)


def test_glyphs_stay_drawable_at_the_arms_accuracy(glyphs):
    # ~1 unit accuracy at heights of 25 to 40: nothing below a tenth of the cap height.
    primitives = [p for g in glyphs.glyphs.values() for s in g.strokes for p in s]
    assert min(p.radius for p in primitives if isinstance(p, Arc)) >= 0.15
    assert min(p.length() for p in primitives) >= 0.1 - 1e-9
    assert max(len(g.strokes) for g in glyphs.glyphs.values()) <= 3
    strokes = [len(glyphs[c].strokes) for c in REQUIRED_CHARS if c != " "]
    assert sum(strokes) / len(strokes) < 1.5
    assert {c for c in "OoCcSsIl0123456789" if len(glyphs[c].strokes) == 1} == set("OoCcSsIl0123456789")


def test_stroke_sampling_keeps_the_corners_and_the_spacing(glyphs):
    for char in "BMSg8":
        glyph = glyphs[char]
        (stroke,) = glyph_strokes(glyph, 0.05)
        gaps = np.linalg.norm(np.diff(stroke, axis=0), axis=1)
        assert gaps.max() <= 0.05 + 1e-12 and gaps.min() > 1e-6  # no point repeated at a join
        for primitive in glyph.strokes[0]:
            assert np.min(np.linalg.norm(stroke - primitive.end, axis=1)) < 1e-12, char
        np.testing.assert_allclose(stroke[0], glyph.strokes[0][0].start, atol=1e-12)
        length = gaps.sum()
        assert length == pytest.approx(glyph.length(), rel=2e-3)
    arc = Arc((0.3, 0.3), 0.3, 0, -360)
    points = arc.sample(0.01)
    np.testing.assert_allclose(np.hypot(points[:, 0] - 0.3, points[:, 1] - 0.3), 0.3)
    assert points[1, 1] < 0.3  # end_deg < start_deg turns clockwise
    assert Line((0, 0), (0, 1)).sample(0.3).shape == (5, 2)
    with pytest.raises(ArmatureRLError, match="positive"):
        glyph_strokes(glyphs["A"], 0)


def _set_with(glyph: dict) -> dict:
    data = copy.deepcopy(read_json_file(SHIPPED))
    data["glyphs"] = {"X": glyph}
    return data


@pytest.mark.parametrize("glyph,message", [
    ({"advance": 0.8, "strokes": [[["line", [0, 0], [1, 1]], ["line", [0.5, 1], [0, 0]]]]},
     r"glyph 'X', stroke 1, primitive 2: starts 0.5 away"),
    ({"advance": 0.8, "strokes": [[["line", [0, 0], [1, 1]]], [["curve", [0, 0]]]]},
     r"glyph 'X', stroke 2, primitive 1: a primitive is"),
    ({"advance": 0.8, "strokes": [[["arc", [0, 0], 0, 0, 90]]]}, r"stroke 1, primitive 1: the radius must be positive"),
    ({"advance": 0.8, "strokes": [[["arc", [0, 0], 1, 0, 400]]]}, r"at most 360 degrees, this one by 400"),
    ({"advance": 0.8, "strokes": [[["arc", [0, 0], 1, 0]]]}, r"an arc is"),
    ({"advance": 0.8, "strokes": [[["line", [0, 0], [0, "1"]]]]}, r"glyph 'X', stroke 1, primitive 1: the end must"),
    ({"advance": 0.8, "strokes": [[["line", [0, 0], [0, 0]]]]}, r"the same point"),
    ({"advance": 0.8, "strokes": [[["line", [0, 0], [0, 1e300]]]]}, r"too large"),
    ({"advance": 0.8, "strokes": [[]]}, r"glyph 'X', stroke 1: must be a non-empty list"),
    ({"advance": -1, "strokes": []}, r"glyph 'X': 'advance' must be positive"),
    ({"advance": True, "strokes": []}, r"'advance' must be a number"),
    ({"advance": 0.8}, r"'strokes' must be a list"),
])
def test_bad_glyphs_are_refused_naming_the_glyph_and_stroke(glyph, message):
    with pytest.raises(ArmatureRLError, match=message) as error:
        glyph_set_from_dict(_set_with(glyph))
    assert "glyph set 'single_stroke'" in str(error.value) and "\n" not in str(error.value)


def test_bad_sets_are_refused():
    good = read_json_file(SHIPPED)
    for change, message in (
        ({"format": "armature_rl.alphabet"}, "'format' must be"),
        ({"version": 2}, "version 2 is not known"),
        ({"glyphs": {"XY": {"advance": 1, "strokes": []}}}, "'XY' is not one character"),
        ({"glyphs": []}, "'glyphs' must be an object"),
        ({"descender": 0.2}, "descender < 0"),
        ({"name": ""}, "'name'"),
    ):
        with pytest.raises(ArmatureRLError, match=message):
            glyph_set_from_dict(dict(good, **change))
    with pytest.raises(ArmatureRLError, match="must be a JSON object"):
        glyph_set_from_dict([])


def test_a_user_set_is_found_first_and_unknown_names_list_the_known(tmp_path):
    folder = tmp_path / "glyphs"
    folder.mkdir()
    data = _set_with({"advance": 0.5, "strokes": [[["line", [0.1, 0], [0.1, 1]]]]})
    (folder / "single_stroke.json").write_text(json.dumps(data), encoding="utf-8")
    assert glyph_set(extra=[tmp_path]).chars() == "X"
    assert glyph_set().chars() != "X"
    with pytest.raises(ArmatureRLError, match="unknown glyph set 'cursive'; known: single_stroke"):
        glyph_set("cursive")
