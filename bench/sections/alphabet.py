"""2. Time to the whole alphabet from a cold start (the FK table included); its records are left in
``shared["records_by_seed"]`` for the quality (section 3)."""

from __future__ import annotations

import statistics

from harness import cold_alphabet, figures, load_rig, params_for, status, timed
from settings import TARGETS

from armature_rl.files import records as knowledge


def run(cfg: dict, shared: dict) -> dict:
    params = params_for("tuned", cfg)
    records_by_seed = shared.setdefault("records_by_seed", {})
    runs = []
    for seed in cfg["alphabet_seeds"]:
        seconds, (world, results) = timed(cold_alphabet, params, seed)
        runs.append({"seed": seed, "seconds": seconds,
                     "complete": sum(r.complete for r in results), "figures": len(results)})
        records_by_seed[seed] = [knowledge.figure_record(r, world.rig) for r in results]

    def fk_table():
        return load_rig("arm4").hand_positions()

    fk_seconds = [timed(fk_table)[0] for _ in range(3)]
    median = statistics.median(r["seconds"] for r in runs)
    return {
        "title": "Time to the whole alphabet",
        "status": status(median <= TARGETS["alphabet_seconds_max"]),
        "target": f"<= {TARGETS['alphabet_seconds_max']:g} s",
        "rig": "arm4", "grid_step_deg": 10, "preset": "tuned", "episodes": params.episodes,
        "figures": list(figures.THESIS_FIGURES), "seeds": cfg["alphabet_seeds"],
        "includes": "load_rig + GridWorld + FK table + learn_figures (imports excluded)",
        "runs": runs,
        "seconds_median": median,
        "fk_table_seconds_median": statistics.median(fk_seconds),
    }


def summary(a: dict) -> list:
    return [f"| 2. Whole alphabet, cold | {a['seconds_median']:.3f} s | <= 1.0 s | {a['status']} |"]


def markdown(a: dict) -> list:
    out = ["## 2. Time to the whole alphabet", "",
           f"`arm4`, 10 degree grid, `tuned` (episodes {a['episodes']}), the seven figures, cold start: "
           f"{a['includes']}. Seeds {a['seeds']}, one run each.", "",
           "| Seed | Seconds | Figures complete |", "|---|---|---|"]
    for r in a["runs"]:
        out.append(f"| {r['seed']} | {r['seconds']:.3f} | {r['complete']} / {r['figures']} |")
    return out + ["", f"Median **{a['seconds_median']:.3f} s** (target <= 1.0 s): **{a['status']}**. "
                  f"Building the FK table alone (load_rig + GridWorld + hands): "
                  f"{a['fk_table_seconds_median'] * 1000:.0f} ms.", ""]
