"""3. Quality per figure (seed 0, from the alphabet's records), and how often each figure completes over
the completion seeds with thesis and tuned."""

from __future__ import annotations

import time

from harness import GridWorld, alphabet, figures, load_rig, log, params_for, record_summary, status, thesis_figures
from settings import TARGETS

from armature_rl.files import records as knowledge


def completion(cfg: dict, records_by_seed: dict, world: GridWorld) -> dict:
    """Per preset: how many seeds complete each figure, how many complete all, each figure's worst excess."""
    figure_names = list(figures.THESIS_FIGURES)
    found = {}
    for preset in ("thesis", "tuned"):
        params = params_for(preset, cfg)
        counts = {name: 0 for name in figure_names}
        all_complete = 0
        worst_excess = {name: 0.0 for name in figure_names}
        for seed in cfg["completion_seeds"]:
            if preset == "tuned" and seed in records_by_seed:
                summaries = [record_summary(r) for r in records_by_seed[seed]]
            else:
                results = alphabet.learn_figures(world, thesis_figures(), params, seed)
                summaries = [record_summary(knowledge.figure_record(r, world.rig)) for r in results]
            for s in summaries:
                counts[s["figure"]] += s["complete"]
                worst_excess[s["figure"]] = max(worst_excess[s["figure"]], s["max_excess_over_grid_limit"])
            all_complete += all(s["complete"] for s in summaries)
        found[preset] = {"complete_counts": counts, "seeds_all_complete": all_complete,
                         "worst_excess_over_grid_limit": worst_excess}
        log(f"completion {preset}: {counts}")
    return found


def run(cfg: dict, shared: dict) -> dict:
    records_by_seed = shared["records_by_seed"]
    per_figure = [record_summary(r) for r in records_by_seed[0]]
    excess_ok = all(f["max_excess_over_grid_limit"] <= TARGETS["vertex_excess_max"] for f in per_figure)
    steps_ok = all(f["steps_ratio"] is not None and f["steps_ratio"] <= TARGETS["steps_ratio_max"]
                   for f in per_figure)
    total_steps = sum(f["steps"] for f in per_figure)
    total_optimal = sum(f["optimal_steps"] or 0 for f in per_figure)
    world = GridWorld(load_rig("arm4"))
    began = time.perf_counter()
    counted = completion(cfg, records_by_seed, world)
    return {
        "title": "Quality per figure",
        "status": status(excess_ok and steps_ok),
        "target": (f"every vertex within its grid limit + {TARGETS['vertex_excess_max']:g}; "
                   f"total steps <= {TARGETS['steps_ratio_max']:g} x breadth-first optimum (per figure)"),
        "vertex_status": status(excess_ok),
        "steps_status": status(steps_ok),
        "preset": "tuned", "seed": 0,
        "figures": per_figure,
        "total_steps": total_steps,
        "total_optimal_steps": total_optimal,
        "total_steps_ratio": total_steps / total_optimal if total_optimal else None,
        "completion_seeds": cfg["completion_seeds"],
        "completion": counted,
        "completion_seconds": time.perf_counter() - began,
    }


def summary(q: dict) -> list:
    worst = max(f["max_excess_over_grid_limit"] for f in q["figures"])
    ratios = [f["steps_ratio"] for f in q["figures"] if f["steps_ratio"] is not None]
    return [f"| 3. Vertex error over grid limit (worst) | {worst:.2f} | <= 2 | {q['vertex_status']} |",
            f"| 3. Steps / optimum (worst figure) | {max(ratios) if ratios else float('nan'):.3f} "
            f"| <= 1.2 | {q['steps_status']} |"]


def markdown(q: dict) -> list:
    out = ["## 3. Quality per figure", "",
           "`tuned`, seed 0. Excess = max over vertices of (vertex error - grid limit), where the grid limit "
           "is the distance from the vertex to the nearest grid pose's hand.", "",
           "| Figure | Complete | Max error | Mean error | Max grid limit | Excess | Steps | Optimum | Ratio |",
           "|---|---|---|---|---|---|---|---|---|"]
    for f in q["figures"]:
        ratio = "-" if f["steps_ratio"] is None else f"{f['steps_ratio']:.3f}"
        out.append(f"| {f['figure']} | {'yes' if f['complete'] else 'no'} | {f['max_vertex_error']:.2f} | "
                   f"{f['mean_vertex_error']:.2f} | {f['max_grid_limit']:.2f} | "
                   f"{f['max_excess_over_grid_limit']:.2f} | {f['steps']} | {f['optimal_steps']} | {ratio} |")
    total_ratio = q["total_steps_ratio"]
    out += ["", f"All figures: {q['total_steps']} steps against an optimum of {q['total_optimal_steps']} "
            f"({'-' if total_ratio is None else f'{total_ratio:.3f}'} x). "
            f"Vertices within grid limit + 2: **{q['vertex_status']}**; "
            f"steps <= 1.2 x optimum for every figure: **{q['steps_status']}**.", "",
            f"Completion over {len(q['completion_seeds'])} seed(s) "
            f"({q['completion_seeds'][0]}..{q['completion_seeds'][-1]}), figures complete out of "
            f"{len(q['completion_seeds'])} (no target; reported):", "",
            "| Figure | thesis | tuned |", "|---|---|---|"]
    for name in figures.THESIS_FIGURES:
        out.append(f"| {name} | {q['completion']['thesis']['complete_counts'][name]} | "
                   f"{q['completion']['tuned']['complete_counts'][name]} |")
    out.append(f"| all seven | {q['completion']['thesis']['seeds_all_complete']} | "
               f"{q['completion']['tuned']['seeds_all_complete']} |")
    return out + [""]
