"""Write tests/engine/pinned_fine.json: the fine alphabet's, HELLO WORLD's and a corridor reach's
action strings for seed 0, so refactors of the corridor can be checked to change nothing.

Run from the checkout: `PYTHONPATH=. python tools/pin_results.py` (a development tool, not in the zip)."""

import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def pinned() -> dict:
    from armature_rl.drawing.figures import THESIS_FIGURES, load_figure
    from armature_rl.drawing.job import learn_figures
    from armature_rl.core.params import load_params
    from armature_rl.core.rig_file import load_rig
    from armature_rl.limbs.two_limbs import corridor_reach, reach_params
    from armature_rl.core.world import GridWorld
    from armature_rl.writing.text_job import plan_text, write_text

    fine = load_params("fine")
    rig = load_rig("arm4").with_step(fine.grid_step)
    world = GridWorld(rig)
    alphabet = learn_figures(world, [load_figure(n) for n in THESIS_FIGURES], fine, 0)
    text = write_text(world, plan_text(rig, "HELLO WORLD"), fine, 0)
    coarse = load_rig("arm4")
    goal = np.asarray(GridWorld(coarse).hand(coarse.state_of_pose([40.0, 30.0, 20.0, 60.0])))
    reach = corridor_reach(GridWorld(coarse), [0.0, 90.0, 0.0, 100.0], goal, reach_params(fine), seed=0)
    return {
        "alphabet": {r.figure.name: [s.actions for s in r.segments] for r in alphabet},
        "hello_world": {"segments": [s.actions for s in text.segments], "pen": text.pen},
        "reach": [s.actions for s in reach.segments],
    }


if __name__ == "__main__":
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "tests/engine/pinned_fine.json"
    out.write_text(json.dumps(pinned(), indent=1) + "\n", encoding="utf-8")
    print(f"wrote {out}")
