"""1. Learner throughput: the shipped Q-learning (``segments.learn_segment``) against a plain one written
from Fig. 3.2 (bench/reference_qlearning.py), on the first segments of the circle."""

from __future__ import annotations

import statistics
from dataclasses import replace

import reference_qlearning as reference
from harness import GridWorld, figures, load_rig, params_for, status, timed
from settings import TARGETS

from armature_rl.core.segments import learn_segment

SEED = 0


def circle_segments(world: GridWorld, count: int, params) -> list:
    """(start state, goal) of the circle's first ``count`` segments, each from where the last one ended."""
    vertices = figures.load_figure("circle").vertices(world.rig.board_z)
    state = world.nearest_state(vertices[0])[0]
    segments = []
    for goal in vertices[1:1 + count]:
        result = learn_segment(world, state, goal, params, SEED)
        segments.append((state, tuple(float(g) for g in goal)))
        state = result.end_state
    return segments


def time_pairs(world: GridWorld, segments: list, params, repeats: int) -> dict:
    """The shipped and the reference learner's seconds, run in interleaved pairs so load hits both alike."""
    # Precomputed once per world, outside the reference's timing.
    table_seconds, table = timed(reference.next_state_table, world)
    hands = world.rig.hand_positions()
    # The shipped call also computes the breadth-first optimum of the segment;
    # the same call with solver "planner" does that part alone (diagnostic).
    planner_params = replace(params, solver="planner")

    def shipped():
        return [learn_segment(world, s, g, params, SEED) for s, g in segments]

    def plain():
        return [reference.learn_segment(hands, table, s, g, params, SEED) for s, g in segments]

    def setup_only():
        return [learn_segment(world, s, g, planner_params, SEED) for s, g in segments]

    times = {"shipped": [], "reference": [], "setup": [], "table_seconds": table_seconds}
    for _ in range(repeats):
        seconds, times["shipped_results"] = timed(shipped)
        times["shipped"].append(seconds)
        seconds, times["reference_results"] = timed(plain)
        times["reference"].append(seconds)
        times["setup"].append(timed(setup_only)[0])
    return times


def run(cfg: dict, shared: dict) -> dict:
    # One attempt per segment in both, so both run exactly `episodes` episodes.
    params = params_for("tuned", cfg, restarts=0)
    world = GridWorld(load_rig("arm4"))
    segments = circle_segments(world, cfg["throughput_segments"], params)
    times = time_pairs(world, segments, params, cfg["throughput_repeats"])
    shipped_seconds, reference_seconds = times["shipped"], times["reference"]
    shipped_results, reference_results = times["shipped_results"], times["reference_results"]
    shipped_transitions = sum(r.train_steps for r in shipped_results)
    reference_transitions = sum(r["train_steps"] for r in reference_results)
    shipped_rate = shipped_transitions / statistics.median(shipped_seconds)
    reference_rate = reference_transitions / statistics.median(reference_seconds)
    ratio = shipped_rate / reference_rate
    # Each interleaved pair's own ratio: how much the ratio moves from pair to pair (the machine's phases).
    paired = sorted((shipped_transitions / a) / (reference_transitions / b)
                    for a, b in zip(shipped_seconds, reference_seconds))
    quartiles = statistics.quantiles(paired, n=4) if len(paired) > 1 else [paired[0]] * 3
    setup_median = statistics.median(times["setup"])
    return {
        "title": "Learner throughput",
        "status": status(ratio >= TARGETS["throughput_ratio_min"]),
        "target": f"shipped >= {TARGETS['throughput_ratio_min']:g} x reference transitions/s",
        "rig": "arm4", "grid_step_deg": 10, "states": world.state_count,
        "preset": "tuned", "restarts": 0, "episodes": params.episodes, "step_cap": params.step_cap,
        "seed": SEED, "figure": "circle", "segments_count": len(segments),
        "repeats": cfg["throughput_repeats"],
        "shipped": {
            "transitions": shipped_transitions,
            "seconds_runs": shipped_seconds,
            "seconds_median": statistics.median(shipped_seconds),
            "transitions_per_second": shipped_rate,
            "segments_reached": sum(bool(r.reached) for r in shipped_results),
            "setup_seconds_median": setup_median,
            "learning_only_transitions_per_second":
                shipped_transitions / max(statistics.median(shipped_seconds) - setup_median, 1e-9),
        },
        "reference": {
            "transitions": reference_transitions,
            "seconds_runs": reference_seconds,
            "seconds_median": statistics.median(reference_seconds),
            "transitions_per_second": reference_rate,
            "segments_reached": sum(bool(r["reached"]) for r in reference_results),
            "next_state_table_seconds": times["table_seconds"],
        },
        "ratio": ratio,
        "paired_ratio_quartiles": quartiles,
        "paired_ratio_range": [paired[0], paired[-1]],
        "segments": [
            {"start_state": int(s), "goal": [round(c, 6) for c in g],
             "shipped_train_steps": a.train_steps, "shipped_reached": bool(a.reached),
             "reference_train_steps": b["train_steps"], "reference_reached": bool(b["reached"])}
            for (s, g), a, b in zip(segments, shipped_results, reference_results)
        ],
    }


def summary(t: dict) -> list:
    return [f"| 1. Learner throughput | {t['ratio']:.2f} x reference "
            f"({t['shipped']['transitions_per_second']:,.0f} vs "
            f"{t['reference']['transitions_per_second']:,.0f} transitions/s) | >= 3 x | {t['status']} |"]


def markdown(t: dict) -> list:
    out = ["## 1. Learner throughput", "",
           f"The first {t['segments_count']} segments of the circle on `arm4` (10 degree grid, "
           f"{t['states']:,} states), chained from the grid pose nearest v1, `tuned` preset with "
           f"restarts = 0 so both run exactly {t['episodes']} episodes of at most {t['step_cap']} steps "
           f"per segment, seed {t['seed']}; median of {t['repeats']} interleaved runs.",
           "The shipped time is the wall time of `segments.learn_segment` (which also does the "
           "breadth-first optimum and the greedy walk); the reference (`bench/reference_qlearning.py`: "
           "dense numpy Q, numpy next-state table, both indexed per step) includes its distances, "
           f"Q initialisation and greedy walk; its next-state table is built once outside the timing "
           f"({t['reference']['next_state_table_seconds'] * 1000:.0f} ms).", "",
           "| | Transitions | Seconds (median) | Transitions/s | Segments reached |", "|---|---|---|---|---|"]
    for name in ("shipped", "reference"):
        r = t[name]
        out.append(f"| {name} | {r['transitions']:,} | {r['seconds_median']:.4f} | "
                   f"{r['transitions_per_second']:,.0f} | {r['segments_reached']} / {t['segments_count']} |")
    q, span = t["paired_ratio_quartiles"], t["paired_ratio_range"]
    out += ["", f"Ratio **{t['ratio']:.2f}** (target >= 3): **{t['status']}**. Each interleaved pair's own "
            f"ratio: median {q[1]:.2f}, quartiles {q[0]:.2f} to {q[2]:.2f}, all between {span[0]:.2f} and "
            f"{span[1]:.2f}.", "",
            f"Diagnostic (not the measure above): of the shipped time, "
            f"{t['shipped']['setup_seconds_median'] * 1000:.0f} ms is per-segment setup "
            "(distances, and the breadth-first optimum the reference does not compute; timed as the same calls with "
            "solver = planner); without it the shipped loop runs about "
            f"{t['shipped']['learning_only_transitions_per_second']:,.0f} transitions/s.", ""]
    return out
