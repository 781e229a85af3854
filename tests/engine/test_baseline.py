"""The learned strings are pinned: the thesis and tuned presets on seeds 0 to 4
learn the strings recorded before the engine was split into modules."""

import json
from pathlib import Path

import pytest

from armature_rl.drawing.figures import THESIS_FIGURES, load_figure
from armature_rl.drawing.job import learn_figures
from armature_rl.core.params import load_params

PINNED = json.loads((Path(__file__).parent / "baseline_strings.json").read_text(encoding="utf-8"))["strings"]


@pytest.mark.parametrize("preset", ["thesis", "tuned"])
@pytest.mark.parametrize("seed", range(5))
def test_the_alphabet_learns_the_pinned_strings(world4, preset, seed):
    results = learn_figures(world4, [load_figure(name) for name in THESIS_FIGURES], load_params(preset), seed)
    learned = {r.figure.name: {"actions": r.actions, "segments": [s.actions for s in r.segments]}
               for r in results}
    assert learned == PINNED[preset][str(seed)]
