"""The `fine` results are pinned: the fine alphabet's, "HELLO WORLD"'s and a corridor reach's action
strings for seed 0 stay those of `pinned_fine.json` (written by `tools/pin_results.py` before the
corridor search was made one function), unless a change of `fine` is meant and the file is written again."""

import json
from pathlib import Path

import pytest

from tools.pin_results import pinned

PINNED = json.loads((Path(__file__).parent / "pinned_fine.json").read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def learned():
    return pinned()


@pytest.mark.parametrize("part", ["alphabet", "hello_world", "reach"])
def test_fine_learns_the_pinned_strings(learned, part):
    assert learned[part] == PINNED[part]
