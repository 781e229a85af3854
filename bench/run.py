#!/usr/bin/env python
"""The benchmark of Armature RL (``make bench``): speed, quality and scale, measured in one run.

    python bench/run.py [--quick | --smoke] [--out DIR]

Writes DIR/results.md (for people) and DIR/results.json (the same numbers,
for programs); DIR defaults to bench/.  Every timing is the median of
several runs with ``time.perf_counter``.  Sections:

1. learner throughput: the shipped Q-learning (``segments.learn_segment``)
   against a plain one written from Fig. 3.2 (bench/reference_qlearning.py);
2. time to the whole alphabet from a cold start (FK table included);
3. quality per figure, and how often each figure completes over 20 seeds;
4. scale: the alphabet on a 5 degree grid and the arm2 reach task, each in
   its own process so its peak memory is its own;
5. baking 10,000 keyframes per curve in the bpy module (when it imports);
6. fine drawing: the ``fine`` preset (1 degree grid, a vertex every 2 units,
   coarse to fine) on the whole alphabet, cold, in its own process (per
   figure: complete, path to figure max / mean, figure to path max, contact
   share, deepest penetration, steps, steps / A* optimum, seconds; the
   alphabet's time and peak RSS), the 5 degree alphabet with the same
   method (`FIVE_DEGREE_FINE`), and thesis / tuned / fine side by side on
   the drawing metrics;
7. writing 'HELLO WORLD', learned and baked in the bpy module;
8. your own armature (issue 12): a 7-DOF human arm (bench/rigs/arm7.json:
   shoulder 3, elbow 1, forearm twist 1, wrist 2, on its 10 degree grid of
   234 million states) learning one figure with ``tuned``, cold, in its own
   process, several times: seconds (best and median), peak RSS, complete,
   the drawing metrics and the memory estimate shown before it starts;
   against <= 30 s and 1 GB for `ARM7_TARGET_FIGURE`; the other figures
   (`ARM7_FIGURES`) and ``fine`` are reported.

``--only throughput``, ``--only fine``, ``--only writing`` and ``--only arm7`` run sections 1,
6, 7 and 8 alone (and ``--only`` the others listed by ``--help``).

``--quick`` runs a tiny setting (few episodes, one seed, one figure on the
5 degree grid, a small bake) to check that the harness works; its numbers
are not comparable to the targets.  ``--smoke`` is lighter still, for the
test that the harness runs end to end (tests/engine/test_bench.py): the quick
setting with fewer and smaller cases where a section's code is the same
whatever the size (a short word, a shorter bake, one curved figure and one
letter for the motion).  Only numpy and the standard library are
used, and only the engine's public functions (docs/CONTRACT.md).
"""

from __future__ import annotations

import argparse
import gc
import importlib.util
import json
import math
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

BENCH = Path(__file__).resolve().parent
ROOT = BENCH.parent
for _path in (str(BENCH), str(ROOT)):
    if _path not in sys.path:
        sys.path.insert(0, _path)

import numpy as np  # noqa: E402

import robust  # noqa: E402

from armature_rl.drawing import figures  # noqa: E402
from armature_rl.drawing import job as alphabet  # noqa: E402
from armature_rl.core import params as learning  # noqa: E402
from armature_rl.research import processes  # noqa: E402
from armature_rl.files import records as knowledge  # noqa: E402
from armature_rl.core.segments import learn_segment  # noqa: E402
from armature_rl.core.rig import load_rig  # noqa: E402
from armature_rl.core.world import GridWorld  # noqa: E402

import reference_qlearning as reference  # noqa: E402

PASS, SHORT, SKIPPED, ERROR = "PASS", "FALLS SHORT", "SKIPPED", "ERROR"

FULL = {
    "episodes": None,              # None: the presets' own episode counts
    "throughput_segments": 6,
    # Each side's run takes about 0.1 s (shipped) and 0.4 s (reference) here: 5 pairs gave ratios of 2.6
    # to 4.0 minutes apart; the median of 21 interleaved pairs moves much less (README, round 8).
    "throughput_repeats": 21,
    "alphabet_seeds": [0, 1, 2, 3, 4],
    "completion_seeds": list(range(20)),
    "scale5_runs": 3,
    "scale5_figures": list(figures.THESIS_FIGURES),
    "reach_runs": 5,
    "bake_keys": 10_000,
    "bake_repeats": 5,
    "fine_figures": list(figures.THESIS_FIGURES),
    "arm7_figures": None,          # None: ARM7_FIGURES
    "arm7_runs": 3,
    "arm7_fine": True,
    "corpus_texts": None,          # None: every text of robust.CORPUS
    "corpus_glyphs": None,         # None: every glyph of the set
    "corpus_words": 50,
    "chain_cases": None,           # None: every case of robust.CHAIN_CASES
    "motion_cases": "all",         # the fine circle, the fine alphabet and HELLO WORLD
    "bake_lengths": [4000, 24000], # section 7's bake of the extension, frames
    "writing_text": "HELLO WORLD",
    "arm7_episodes": None,         # None: the presets' own
}
QUICK = {
    "episodes": 20,
    "throughput_segments": 2,
    "throughput_repeats": 3,
    "alphabet_seeds": [0],
    "completion_seeds": [0],
    "scale5_runs": 1,
    "scale5_figures": ["quartercircle"],
    "reach_runs": 3,
    "bake_keys": 1_000,
    "bake_repeats": 3,
    "fine_figures": ["quartercircle"],
    "arm7_figures": ["vline"],     # about 3 s
    "arm7_runs": 1,
    "arm7_fine": False,
    "corpus_texts": 0,
    "corpus_glyphs": 1,
    "corpus_words": 1,
    "chain_cases": 0,
    "motion_cases": "quick",       # the circle learned alone, "HI": the harness in a tenth of the time
    "bake_lengths": [4000, 24000],
    "writing_text": "HELLO WORLD",
    "arm7_episodes": None,         # the presets' own even here (see section_arm7)
}
# The test's setting (`--smoke`): the quick one with the cases each section runs the same code on,
# only smaller (about 20 s instead of 50 here); its numbers say nothing but that the harness runs.
SMOKE = {
    **QUICK,
    "episodes": 5,                 # sections 1 to 4 learn with the same code whatever the episodes
    "corpus_words": 0,             # the glyph alone: a word is written by the same function
    "motion_cases": "smoke",       # the quarter circle alone and "J" (a curve pen down, a move pen up)
    "bake_lengths": [400, 2400],   # the same two bakes, a tenth as long
    "writing_text": "HI",          # two letters, a pen-up move between: learned and baked as HELLO WORLD is
    "arm7_episodes": 30,           # arm7's vertical line completes with 30 (2 s instead of 4.5 s here)
}

TARGETS = {
    "throughput_ratio_min": 3.0,
    "alphabet_seconds_max": 1.0,
    "vertex_excess_max": 2.0,
    "steps_ratio_max": 1.2,
    "scale5_seconds_max": 15.0,
    "scale5_peak_bytes_max": 1_000_000_000,
    "bake_seconds_max": 0.1,
    "fine_path_max": 1.5,          # pen-down path to figure, and figure to path (goal 1.0)
    "fine_contact_share_min": 0.95,  # goal 1.0
    "fine_seconds_max": 10.0,      # whole alphabet, cold (goal 2 s)
    "fine_peak_bytes_max": 500 * 2**20,  # goal 200 MB
    "writing_seconds_max": 10.0,   # 'HELLO WORLD' learned and baked (goal 3 s)
    "arm7_seconds_max": 30.0,      # one figure on the 7-DOF arm's 10 degree grid, cold
    "arm7_peak_bytes_max": 1_000_000_000,
}
# Section 8: the 7-DOF arm, the figure the target is judged on and the others reported.
ARM7_RIG = BENCH / "rigs" / "arm7.json"
ARM7_TARGET_FIGURE = "quartercircle"
ARM7_FIGURES = ["quartercircle", "vline", "hline"]
# The fine method on the 5 degree grid: one action moves the hand up to 12
# units there (2.4 at 1 degree), so the lengths scale with the step: vertex
# spacing x 5, the contact band and the tube x 5; the posture weight, per
# degree, / 5; and tuned's episodes, step cap and slack, since a segment is
# no longer one or two actions long.
FIVE_DEGREE_FINE = {"grid_step": 5.0, "vertex_spacing": 10.0, "contact": 6.0, "corridor_tube": 6.0,
                    "posture_weight": 0.3, "episodes": 300, "step_cap": 100, "slack": 2.0}

# The arm2 reach task: from every joint at 0 to 2 units off the hand of pose (60, 90).
REACH_START_POSE = [0.0, 0.0]
REACH_GOAL_POSE = [60.0, 90.0]
REACH_GOAL_OFFSET = [2.0, -1.0, 0.0]


# ---------------------------------------------------------------------------
# helpers

def log(message: str) -> None:
    print(f"[bench] {message}", file=sys.stderr, flush=True)


def status(ok: bool) -> str:
    return PASS if ok else SHORT


def params_for(name: str, cfg: dict, **changes) -> learning.LearningParams:
    params = learning.load_params(name)
    if cfg["episodes"] is not None:
        changes.setdefault("episodes", cfg["episodes"])
    return replace(params, **changes).validate() if changes else params


def timed(function, *args):
    gc.collect()
    began = time.perf_counter()
    value = function(*args)
    return time.perf_counter() - began, value


def peak_rss_bytes() -> int:
    """This process's peak resident set (VmHWM), falling back to ru_maxrss."""
    try:
        with open("/proc/self/status", encoding="ascii") as stream:
            for line in stream:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss) * 1024


def machine() -> dict:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as stream:
            for line in stream:
                if line.lower().startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    memory = None
    try:
        with open("/proc/meminfo", encoding="ascii") as stream:
            for line in stream:
                if line.startswith("MemTotal:"):
                    memory = int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = os.cpu_count()
    return {
        "cpu_model": cpu,
        "cores": os.cpu_count(),
        "usable_cores": usable,
        "memory_bytes": memory,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "platform": platform.platform(),
    }


def load_average() -> list:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return []


def record_summary(record: dict) -> dict:
    m = record["metrics"]
    excess = max(e - g for e, g in zip(m["vertex_errors"], m["grid_limits"]))
    optimal = m["optimal_steps"]
    return {
        "figure": record["figure"]["name"],
        "complete": bool(m["complete"]),
        "max_vertex_error": m["max_vertex_error"],
        "mean_vertex_error": m["mean_vertex_error"],
        "max_grid_limit": m["max_grid_limit"],
        "max_excess_over_grid_limit": round(excess, 6),
        "steps": m["steps"],
        "optimal_steps": optimal,
        "steps_ratio": None if not optimal else round(m["steps"] / optimal, 4),
        "train_steps": m["train_steps"],
    }


def drawing_summary(record: dict, seconds: float) -> dict:
    """One figure's chalk metrics, steps and optimum, from its record."""
    m, d = record["metrics"], record["metrics"]["drawing"]
    optimal = m["optimal_steps"]
    return {"figure": record["figure"]["name"], "complete": bool(m["complete"]),
            "segments": len(record["segments"]),
            "unreached": sum(not s["reached"] for s in record["segments"]),
            "path_to_figure_max": d["path_to_figure_max"], "path_to_figure_mean": d["path_to_figure_mean"],
            "figure_to_path_max": d["figure_to_path_max"], "contact_share": d["contact_share"],
            "deepest": d["deepest"], "steps": m["steps"], "optimal_steps": optimal,
            "optimal_reason": m["optimal_reason"],
            "steps_ratio": None if not optimal else round(m["steps"] / optimal, 4),
            "corridor_states": m["corridor_states"], "seconds": seconds}


def thesis_figures() -> list:
    return [figures.load_figure(name) for name in figures.THESIS_FIGURES]


# ---------------------------------------------------------------------------
# 1. learner throughput

def section_throughput(cfg: dict) -> dict:
    seed = 0
    # One attempt per segment in both, so both run exactly `episodes` episodes.
    params = params_for("tuned", cfg, restarts=0)
    world = GridWorld(load_rig("arm4"))
    circle = figures.load_figure("circle")
    vertices = circle.vertices(world.rig.board_z)
    state = world.nearest_state(vertices[0])[0]
    segments = []
    for goal in vertices[1:1 + cfg["throughput_segments"]]:
        result = learn_segment(world, state, goal, params, seed)
        segments.append((state, tuple(float(g) for g in goal)))
        state = result.end_state

    # Precomputed once per world, outside the reference's timing.
    table_seconds, table = timed(reference.next_state_table, world)
    hands = world.rig.hand_positions()

    def shipped():
        return [learn_segment(world, s, g, params, seed) for s, g in segments]

    def plain():
        return [reference.learn_segment(hands, table, s, g, params, seed) for s, g in segments]

    # The shipped call also computes the breadth-first optimum of the segment;
    # the same call with solver "planner" does that part alone (diagnostic).
    planner_params = replace(params, solver="planner")

    def setup_only():
        return [learn_segment(world, s, g, planner_params, seed) for s, g in segments]

    shipped_seconds, reference_seconds, setup_seconds = [], [], []
    shipped_results = reference_results = None
    for _ in range(cfg["throughput_repeats"]):  # interleaved, so load hits all alike
        seconds, shipped_results = timed(shipped)
        shipped_seconds.append(seconds)
        seconds, reference_results = timed(plain)
        reference_seconds.append(seconds)
        setup_seconds.append(timed(setup_only)[0])

    shipped_transitions = sum(r.train_steps for r in shipped_results)
    reference_transitions = sum(r["train_steps"] for r in reference_results)
    shipped_rate = shipped_transitions / statistics.median(shipped_seconds)
    reference_rate = reference_transitions / statistics.median(reference_seconds)
    ratio = shipped_rate / reference_rate
    # Each interleaved pair's own ratio: how much the ratio moves from pair to pair (the machine's phases).
    paired = sorted((shipped_transitions / a) / (reference_transitions / b)
                    for a, b in zip(shipped_seconds, reference_seconds))
    quartiles = statistics.quantiles(paired, n=4) if len(paired) > 1 else [paired[0]] * 3
    return {
        "title": "Learner throughput",
        "status": status(ratio >= TARGETS["throughput_ratio_min"]),
        "target": f"shipped >= {TARGETS['throughput_ratio_min']:g} x reference transitions/s",
        "rig": "arm4", "grid_step_deg": 10, "states": world.state_count,
        "preset": "tuned", "restarts": 0, "episodes": params.episodes, "step_cap": params.step_cap,
        "seed": seed, "figure": "circle", "segments_count": len(segments),
        "repeats": cfg["throughput_repeats"],
        "shipped": {
            "transitions": shipped_transitions,
            "seconds_runs": shipped_seconds,
            "seconds_median": statistics.median(shipped_seconds),
            "transitions_per_second": shipped_rate,
            "segments_reached": sum(bool(r.reached) for r in shipped_results),
            "setup_seconds_median": statistics.median(setup_seconds),
            "learning_only_transitions_per_second":
                shipped_transitions / max(statistics.median(shipped_seconds) - statistics.median(setup_seconds),
                                          1e-9),
        },
        "reference": {
            "transitions": reference_transitions,
            "seconds_runs": reference_seconds,
            "seconds_median": statistics.median(reference_seconds),
            "transitions_per_second": reference_rate,
            "segments_reached": sum(bool(r["reached"]) for r in reference_results),
            "next_state_table_seconds": table_seconds,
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


# ---------------------------------------------------------------------------
# 2. time to the whole alphabet, and 3. quality

def cold_alphabet(params, seed: int, step=None, names=None):
    """GridWorld (FK table included) plus every figure, from nothing."""
    world = GridWorld(load_rig("arm4") if step is None else load_rig("arm4", step=step))
    chosen = thesis_figures() if names is None else [figures.load_figure(n) for n in names]
    results = alphabet.learn_figures(world, chosen, params, seed)
    return world, results


def section_alphabet(cfg: dict, records_by_seed: dict) -> dict:
    params = params_for("tuned", cfg)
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


def section_quality(cfg: dict, records_by_seed: dict) -> dict:
    figure_names = list(figures.THESIS_FIGURES)
    per_figure = [record_summary(r) for r in records_by_seed[0]]
    excess_ok = all(f["max_excess_over_grid_limit"] <= TARGETS["vertex_excess_max"] for f in per_figure)
    steps_ok = all(f["steps_ratio"] is not None and f["steps_ratio"] <= TARGETS["steps_ratio_max"]
                   for f in per_figure)
    total_steps = sum(f["steps"] for f in per_figure)
    total_optimal = sum(f["optimal_steps"] or 0 for f in per_figure)

    world = GridWorld(load_rig("arm4"))
    completion = {}
    began = time.perf_counter()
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
        completion[preset] = {"complete_counts": counts, "seeds_all_complete": all_complete,
                              "worst_excess_over_grid_limit": worst_excess}
        log(f"completion {preset}: {counts}")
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
        "completion": completion,
        "completion_seconds": time.perf_counter() - began,
    }


# ---------------------------------------------------------------------------
# 4. scale, in child processes

def child_main(spec: dict) -> dict:
    baseline = peak_rss_bytes()
    cfg = {"episodes": spec.get("episodes")}
    params = params_for(spec["preset"], cfg)
    if spec["case"] == "alphabet":
        seconds, (world, results) = timed(cold_alphabet, params, spec["seed"], spec.get("step"),
                                          spec.get("figures"))
        summaries = [record_summary(knowledge.figure_record(r, world.rig)) for r in results]
        return {"seconds_runs": [seconds], "states": world.state_count, "figures": summaries,
                "baseline_rss_bytes": baseline, "peak_rss_bytes": peak_rss_bytes()}
    if spec["case"] == "drawing":
        params = replace(learning.load_params(spec["preset"]), **spec.get("changes", {})).validate()
        began = time.perf_counter()
        world = GridWorld(load_rig("arm4", step=params.grid_step))
        job = alphabet.LearningJob(world, [alphabet.Task(figures.load_figure(n)) for n in spec["figures"]],
                                   params, spec["seed"])
        workers = spec.get("workers", 1)
        results = processes.run_in_processes(job, workers)  # 1: `job.run()`, the panel's one process
        seconds = time.perf_counter() - began
        rows = [drawing_summary(knowledge.figure_record(r, world.rig), r.seconds) for r in results]
        # With workers, the largest worker's peak (the parent holds the job, not what is learned).
        children = int(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss) * 1024 if workers > 1 else None
        return {"seconds": seconds, "states": world.state_count, "figures": rows, "workers": workers,
                "actions": [r.actions for r in results], "worker_peak_rss_bytes": children,
                "baseline_rss_bytes": baseline, "peak_rss_bytes": peak_rss_bytes()}
    if spec["case"] == "arm7":
        # Cold: the rig file, the world, the reach checks (IK on its 234 million state grid) and learning.
        began = time.perf_counter()
        world = GridWorld(load_rig(str(ARM7_RIG), step=params.grid_step))  # fine: its 1 degree grid
        job = alphabet.LearningJob(world, [alphabet.Task(figures.load_figure(spec["figure"]))], params,
                                   spec["seed"])
        note = job.memory_note()  # what the command line shows before it starts
        estimate = None if job.corridor else alphabet.memory_estimate(world, params, job.total_segments, 1)
        result = job.run()[0]
        seconds = time.perf_counter() - began
        record = knowledge.figure_record(result, world.rig)
        row = drawing_summary(record, result.seconds)
        row.update(max_vertex_error=record["metrics"]["max_vertex_error"],
                   train_steps=record["metrics"]["train_steps"], backtracks=result.backtracks)
        return {"seconds": seconds, "states": world.state_count, "note": note,
                "estimate_visited": None if estimate is None else estimate[0],
                "estimate_bytes": None if estimate is None else estimate[1],
                "cached_states": world.cached_states, "figure": row,
                "baseline_rss_bytes": baseline, "peak_rss_bytes": peak_rss_bytes()}
    if spec["case"] == "reach":
        runs, summary, goal, states = [], None, None, None
        for _ in range(spec["runs"]):
            gc.collect()
            began = time.perf_counter()
            world = GridWorld(load_rig("arm2"))
            goal = np.array(world.hand(world.rig.state_of_pose(REACH_GOAL_POSE))) + np.asarray(REACH_GOAL_OFFSET)
            task = alphabet.reach_task(world, REACH_START_POSE, goal)
            results = alphabet.LearningJob(world, [task], params, spec["seed"]).run()
            runs.append(time.perf_counter() - began)
            record = knowledge.figure_record(results[0], world.rig)
            states = world.state_count
            summary = {"complete": bool(record["metrics"]["complete"]),
                       "final_distance": float(np.linalg.norm(np.asarray(record["hand"][-1]) - goal)),
                       "steps": record["metrics"]["steps"],
                       "optimal_steps": record["metrics"]["optimal_steps"],
                       "train_steps": record["metrics"]["train_steps"]}
        return {"seconds_runs": runs, "states": states, "goal": [round(float(g), 6) for g in goal],
                "result": summary, "baseline_rss_bytes": baseline, "peak_rss_bytes": peak_rss_bytes()}
    raise SystemExit(f"unknown child case {spec['case']!r}")


def run_child(spec: dict, timeout: float = 300.0) -> dict:
    command = [sys.executable, str(BENCH / "run.py"), "--child", json.dumps(spec)]
    done = subprocess.run(command, capture_output=True, text=True, timeout=timeout, cwd=str(ROOT))
    if done.returncode != 0:
        raise RuntimeError(f"child {spec['case']} failed ({done.returncode}): {done.stderr.strip()[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def section_scale(cfg: dict) -> dict:
    spec = {"case": "alphabet", "preset": "tuned", "step": 5, "seed": 0,
            "figures": cfg["scale5_figures"], "episodes": cfg["episodes"]}
    runs = []
    for k in range(cfg["scale5_runs"]):
        log(f"5 degree alphabet, run {k + 1} of {cfg['scale5_runs']}")
        runs.append(run_child(spec))
    seconds = [r["seconds_runs"][0] for r in runs]
    peak = max(r["peak_rss_bytes"] for r in runs)
    median = statistics.median(seconds)
    five = {
        "rig": "arm4", "grid_step_deg": 5, "states": runs[0]["states"], "preset": "tuned", "seed": 0,
        "figures": cfg["scale5_figures"], "episodes": cfg["episodes"] or learning.load_params("tuned").episodes,
        "processes": len(runs),
        "seconds_runs": seconds, "seconds_median": median,
        "peak_rss_bytes": peak, "baseline_rss_bytes": min(r["baseline_rss_bytes"] for r in runs),
        "time_status": status(median <= TARGETS["scale5_seconds_max"]),
        "memory_status": status(peak <= TARGETS["scale5_peak_bytes_max"]),
        "quality": runs[0]["figures"],
    }
    reach = run_child({"case": "reach", "preset": "tuned", "seed": 0, "runs": cfg["reach_runs"],
                       "episodes": cfg["episodes"]})
    reach.update({"rig": "arm2", "grid_step_deg": 10, "preset": "tuned", "seed": 0,
                  "start_pose": REACH_START_POSE, "goal_pose": REACH_GOAL_POSE,
                  "goal_offset": REACH_GOAL_OFFSET,
                  "seconds_median": statistics.median(reach["seconds_runs"])})
    return {
        "title": "Scale",
        "status": status(five["time_status"] == PASS and five["memory_status"] == PASS),
        "target": (f"5 degree alphabet <= {TARGETS['scale5_seconds_max']:g} s and peak RSS <= "
                   f"{TARGETS['scale5_peak_bytes_max'] / 1e9:g} GB"),
        "memory_method": "VmHWM of /proc/self/status in a fresh child process per case",
        "alphabet_5deg": five,
        "reach_arm2": reach,
    }


# ---------------------------------------------------------------------------
# 5. baking keyframes in bpy

def run_bpy_script(script: str, arguments: list, timeout: float) -> dict:
    """A bench script run with the bpy module in its own process (BLENDER_USER_RESOURCES in a
    temporary folder): the JSON object of its last line, or {"status", "reason"} when it could not run."""
    if importlib.util.find_spec("bpy") is None:
        return {"status": SKIPPED, "reason": "bpy does not import in this Python"}
    with tempfile.TemporaryDirectory(prefix="armrl-bench-") as folder:
        env = dict(os.environ, BLENDER_USER_RESOURCES=folder)
        command = [sys.executable, str(BENCH / script), *map(str, arguments)]
        try:
            done = subprocess.run(command, capture_output=True, text=True, timeout=timeout, env=env, cwd=folder)
        except subprocess.TimeoutExpired:
            return {"status": ERROR, "reason": "the bpy child timed out"}
    if done.returncode != 0:
        return {"status": ERROR, "reason": done.stderr.strip()[-2000:] or done.stdout.strip()[-2000:]}
    measured = json.loads(done.stdout.strip().splitlines()[-1])
    if "skipped" in measured:
        return {"status": SKIPPED, "reason": measured["skipped"]}
    return measured


def section_bake(cfg: dict) -> dict:
    base = {"title": "Baking keyframes in bpy",
            "target": f"3 F-curves x 10,000 keys <= {TARGETS['bake_seconds_max']:g} s",
            "keys_per_curve": cfg["bake_keys"], "curves": 3}
    measured = run_bpy_script("bake_bpy.py", [cfg["bake_keys"], cfg["bake_repeats"]], 180)
    if "status" in measured:
        return {**base, **measured}
    note = ("scene/keys.py bakes the same way (new_channels, fill); "
            "this benchmark stays standalone and does not import the extension")
    return {**base, **measured, "note": note,
            "status": status(measured["seconds_median"] <= TARGETS["bake_seconds_max"])}


def section_writing(cfg: dict) -> dict:
    """'HELLO WORLD' on two lines, learned and baked in the bpy module (the writing issue's target)."""
    base = {"title": "Writing a word",
            "target": (f"'HELLO WORLD' (two lines) learned and baked <= {TARGETS['writing_seconds_max']:g} s (goal 3 s), "
                       f"pen-down path within {TARGETS['fine_path_max']:g} of the strokes (goal 1.0), no chalk "
                       f"while the pen is up, every letter complete")}
    measured = run_bpy_script("write_word.py", [cfg["writing_text"]], 300)
    if "status" in measured:
        return {**base, **measured}
    drawing = measured["drawing"]
    ok = (measured["complete"] and len(measured["lines"]) == 2 and measured["total_seconds"] <= TARGETS["writing_seconds_max"]
          and drawing["path_to_figure_max"] is not None and drawing["path_to_figure_max"] <= TARGETS["fine_path_max"]
          and not drawing["stray_chalk"] and measured["strokes_drawn"] == measured["strokes"])
    return {**base, **measured, "status": status(ok)}


def section_bake_length(cfg: dict) -> dict:
    """The extension's bake (keys and chalk) of 4,000 and 24,000 frames: linear means about 6 times."""
    base = {"title": "The extension's bake against the animation's length",
            "target": "24,000 frames take about 6 x the time of 4,000 (linear)"}
    measured = run_bpy_script("bake_extension.py", cfg["bake_lengths"], 300)
    if "status" in measured:
        return {**base, **measured}
    # Linear, with room for the strokes: a longer random walk leaves the board more often.
    return {**base, **measured, "status": status(measured["ratio"] <= 1.5 * measured["length_ratio"])}


def section_motion(cfg: dict) -> dict:
    """Issue 23's measures on what Blender plays, HUMAN timing against the constant speed."""
    base = {"title": "Motion that reads as human",
            "target": ("pen-down exponent in [-0.38, -0.28] with R2 >= 0.6 (goal 0.8) on HELLO WORLD and the "
                       "circle; pen-up R2 >= 0.9 against minimum jerk; max speed <= 3 x mean; chalk within 0.05 "
                       "of the constant speed's; duration within 20 %")}
    measured = run_bpy_script("motion_bpy.py", [cfg["motion_cases"]], 900)
    if "status" in measured:
        return {**base, **measured}
    ok = True
    for name, m in measured.items():
        ok &= m["max_over_mean_speed"] <= 3.0 and abs(m["seconds"] / m["seconds_constant"] - 1) <= 0.2
        ok &= m["chalk_gap_max"] <= 0.05 and m["contact_share_change_max"] <= 0.05
        if name in ("circle", "HELLO WORLD", "HI"):
            ok &= -0.38 <= m["exponent"] <= -0.28 and m["r2"] >= 0.6
        if m["pen_up_moves"]:
            ok &= m["pen_up_r2_min"] >= 0.9
    return {**base, "cases": measured, "status": status(bool(ok))}


def markdown_throughput(t: dict) -> list:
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
            f"{t['shipped']['learning_only_transitions_per_second']:,.0f} transitions/s."]
    return out


def markdown_motion(m: dict) -> list:
    lines = [f"## {m['title']}", "", f"Target: {m['target']}. Status: **{m['status']}**", ""]
    if "cases" not in m:
        return lines + [f"({m.get('reason', '')})", ""]
    lines += ["| case | exponent (R²) | exponent, curvature >= 0.02 (R²) | pen-up R² min / median (moves) | "
              "max / mean speed | keys / s / joint: human linear, human Bezier, constant; the staircase | "
              "duration human / constant | chalk metrics' largest change against the constant speed; against the "
              "staircase; contact share's |", "|---|---|---|---|---|---|---|---|"]
    for name, c in m["cases"].items():
        up = (f"{c['pen_up_r2_min']:.3f} / {c['pen_up_r2_median']:.3f} ({c['pen_up_moves']})"
              if c["pen_up_moves"] else "-")
        gap = f"{c['chalk_gap_max']:.3f}"
        lines.append(f"| {name} | {c['exponent']:.3f} ({c['r2']:.3f}) | {c['exponent_curved']:.3f} ({c['r2_curved']:.3f}) "
                     f"| {up} | {c['max_over_mean_speed']:.2f} | {c['keys_per_second_per_joint']:.1f}, "
                     f"{c['keys_per_second_per_joint_bezier']:.1f}, {c['keys_per_second_per_joint_constant']:.1f}; "
                     f"{c['keys_per_second_per_joint_staircase']:.1f} "
                     f"| {c['seconds']:.2f} / {c['seconds_constant']:.2f} s | {gap}; {c['chalk_gap_staircase_max']:.3f}; "
                     f"{c['contact_share_change_max']:.3f} |")
    return lines + [""]


# ---------------------------------------------------------------------------
# report

def mib(value) -> str:
    return f"{value / 2**20:.0f} MiB"


def markdown(doc: dict) -> str:
    m, s = doc["machine"], doc["sections"]
    out = ["# Armature RL benchmark", ""]
    flag = {"full": "", "quick": " --quick", "smoke": " --smoke"}[doc["setting"]]
    if doc["setting"] == "smoke":
        out += ["**Smoke setting** (`--smoke`): the quick setting with smaller cases, to check that the harness "
                "runs end to end; the numbers are not comparable to the targets.", ""]
    elif doc["quick"]:
        out += ["**Quick setting** (`--quick`): tiny episode counts and one seed, to check the harness; "
                "the numbers are not comparable to the targets.", ""]
    out += [f"Measured in one run of `python bench/run.py{flag}` on "
            f"{doc['date']}, {doc['total_seconds']:.1f} s in all.", "",
            f"- Machine: {m['cpu_model']}, {m['cores']} cores ({m['usable_cores']} usable), "
            f"{(m['memory_bytes'] or 0) / 2**30:.1f} GiB RAM, {m['platform']}",
            f"- Python {m['python']}, numpy {m['numpy']}",
            f"- Load average (1, 5, 15 min) at start {doc['load_start']}, at end {doc['load_end']}: "
            "other work on the machine makes the timings noisy.",
            "- Every timing is the median of several runs (`time.perf_counter`).", "",
            "| Section | Measured | Target | Result |", "|---|---|---|---|"]
    t, a, q, sc, b = (s["learner_throughput"], s["alphabet_time"], s["quality"], s["scale"], s["bake"])
    out.append(f"| 1. Learner throughput | {t['ratio']:.2f} x reference "
               f"({t['shipped']['transitions_per_second']:,.0f} vs "
               f"{t['reference']['transitions_per_second']:,.0f} transitions/s) | >= 3 x | {t['status']} |")
    out.append(f"| 2. Whole alphabet, cold | {a['seconds_median']:.3f} s | <= 1.0 s | {a['status']} |")
    worst = max(f["max_excess_over_grid_limit"] for f in q["figures"])
    ratios = [f["steps_ratio"] for f in q["figures"] if f["steps_ratio"] is not None]
    out.append(f"| 3. Vertex error over grid limit (worst) | {worst:.2f} | <= 2 | {q['vertex_status']} |")
    out.append(f"| 3. Steps / optimum (worst figure) | {max(ratios) if ratios else float('nan'):.3f} "
               f"| <= 1.2 | {q['steps_status']} |")
    five = sc["alphabet_5deg"]
    out.append(f"| 4. 5 degree alphabet time | {five['seconds_median']:.2f} s | <= 15 s | {five['time_status']} |")
    out.append(f"| 4. 5 degree alphabet peak RSS | {mib(five['peak_rss_bytes'])} | <= 1 GB | "
               f"{five['memory_status']} |")
    if b["status"] in (SKIPPED, ERROR):
        out.append(f"| 5. Bake 3 x {b['keys_per_curve']:,} keys | {b['status']}: {b['reason'][:80]} | <= 0.1 s "
                   f"| {b['status']} |")
    else:
        out.append(f"| 5. Bake 3 x {b['keys_per_curve']:,} keys | {b['seconds_median'] * 1000:.1f} ms | "
                   f"<= 0.1 s | {b['status']} |")
    bl = s.get("bake_length")
    if bl is not None and bl["status"] not in (SKIPPED, ERROR):
        short, long = bl["bakes"][0], bl["bakes"][-1]
        out.append(f"| 7. The extension's bake, {long['frames']:,} against {short['frames']:,} frames | "
                   f"{long['seconds_median']:.3f} s / {short['seconds_median']:.3f} s = {bl['ratio']:.1f} x "
                   f"(length {bl['length_ratio']:.1f} x; {long['strokes']} and {short['strokes']} strokes) | "
                   f"about {bl['length_ratio']:.0f} x (linear) | {bl['status']} |")
    elif bl is not None:
        out.append(f"| 7. The extension's bake against its length | {bl['status']}: {bl['reason'][:80]} | linear "
                   f"| {bl['status']} |")

    if "arm7" in s:
        row = s["arm7"]["rows"][0]
        out.append(f"| 8. 7-DOF arm, {row['figure']} (tuned, 10 degree), cold | {row['seconds_median']:.2f} s, "
                   f"{mib(row['peak_rss_bytes'])}, {'complete' if row['metrics']['complete'] else 'not complete'} | "
                   f"<= 30 s, <= 1 GB, complete | {s['arm7']['status']} |")
    out += [""] + markdown_throughput(t) + [""]
    out += ["## 2. Time to the whole alphabet", "",
            f"`arm4`, 10 degree grid, `tuned` (episodes {a['episodes']}), the seven figures, cold start: "
            f"{a['includes']}. Seeds {a['seeds']}, one run each.", "",
            "| Seed | Seconds | Figures complete |", "|---|---|---|"]
    for r in a["runs"]:
        out.append(f"| {r['seed']} | {r['seconds']:.3f} | {r['complete']} / {r['figures']} |")
    out += ["", f"Median **{a['seconds_median']:.3f} s** (target <= 1.0 s): **{a['status']}**. "
            f"Building the FK table alone (load_rig + GridWorld + hands): "
            f"{a['fk_table_seconds_median'] * 1000:.0f} ms.", "",
            "## 3. Quality per figure", "",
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
    reach = sc["reach_arm2"]
    missed = [f["figure"] for f in five["quality"] if not f["complete"]]
    incomplete = f" (not complete: {', '.join(missed)})" if missed else ""
    out += ["", "## 4. Scale", "",
            f"Each case in its own process; peak memory is the child's VmHWM (after imports the child "
            f"holds about {mib(five['baseline_rss_bytes'])}).", "",
            "| Case | States | Seconds (median) | Runs | Peak RSS |", "|---|---|---|---|---|",
            f"| arm4, 5 degree grid, `tuned`, {len(five['figures'])} figure(s), cold | {five['states']:,} | "
            f"{five['seconds_median']:.2f} | {five['processes']} processes | {mib(five['peak_rss_bytes'])} |",
            f"| arm2 reach task, `tuned`, cold | {reach['states']:,} | {reach['seconds_median'] * 1000:.1f} ms | "
            f"{len(reach['seconds_runs'])} in one process | {mib(reach['peak_rss_bytes'])} |", "",
            f"5 degree alphabet: time **{five['time_status']}** (<= 15 s), memory **{five['memory_status']}** "
            f"(<= 1 GB); figures complete {sum(f['complete'] for f in five['quality'])} / "
            f"{len(five['quality'])}{incomplete}, steps {sum(f['steps'] for f in five['quality'])} against an optimum of "
            f"{sum(f['optimal_steps'] or 0 for f in five['quality'])} (the optimum of each segment from where "
            "the previous one ended, so it is not comparable across incomplete figures). "
            f"arm2 reach from pose {reach['start_pose']} to the point {reach['goal']}: "
            f"{'reached' if reach['result']['complete'] else 'not reached'}, "
            f"{reach['result']['steps']} steps (optimum {reach['result']['optimal_steps']}), final distance "
            f"{reach['result']['final_distance']:.2f}.", "",
            "## 5. Baking keyframes in bpy", ""]
    if b["status"] in (SKIPPED, ERROR):
        out.append(f"**{b['status']}**: {b['reason']}")
    else:
        out += [f"bpy {b['bpy_version']}, {b['api']} API, in a child process with BLENDER_USER_RESOURCES "
                f"in a temporary folder: a new action, 3 F-curves x {b['keys_per_curve']:,} keys with "
                "`keyframe_points.add` + `foreach_set('co')` + `foreach_set('interpolation')` + `update()`, "
                f"assigned to an armature object. Median of {b['repeats']}: "
                f"**{b['seconds_median'] * 1000:.1f} ms** (target <= 100 ms): **{b['status']}**. "
                f"Played back to within {b['playback_max_error']:.1e}. ({b['note']}.)"]
    out.append("")
    out += markdown_fine(s["fine"])
    if "writing" in s:
        out += markdown_writing(s["writing"])
    if "arm7" in s:
        out += markdown_arm7(s["arm7"])
    if "motion" in s:
        out += markdown_motion(s["motion"])
    if "corpus" in s:
        out += robust.markdown_corpus(s["corpus"])
    if "chains" in s:
        out += robust.markdown_chains(s["chains"])
    return "\n".join(out)


# ---------------------------------------------------------------------------
# 6. fine drawing, in child processes

def fine_meets(row: dict, contact: float) -> bool:
    return (row["complete"] and row["path_to_figure_max"] is not None
            and row["path_to_figure_max"] <= TARGETS["fine_path_max"]
            and row["figure_to_path_max"] <= TARGETS["fine_path_max"]
            and row["contact_share"] >= TARGETS["fine_contact_share_min"] and row["deepest"] <= contact)


def section_fine(cfg: dict) -> dict:
    names = cfg["fine_figures"]
    log("6. fine alphabet (1 degree)")
    fine = run_child({"case": "drawing", "preset": "fine", "seed": 0, "figures": names}, timeout=600)
    workers = processes.default_workers()
    log(f"6. fine alphabet in {workers} worker processes (learn --workers)")
    parallel = run_child({"case": "drawing", "preset": "fine", "seed": 0, "figures": names, "workers": workers},
                         timeout=600)
    log("6. fine method on the 5 degree grid")
    five = run_child({"case": "drawing", "preset": "fine", "seed": 0, "figures": names,
                      "changes": FIVE_DEGREE_FINE}, timeout=600)
    side = {}
    for preset in ("thesis", "tuned"):
        log(f"6. {preset} drawing metrics (10 degree)")
        side[preset] = run_child({"case": "drawing", "preset": preset, "seed": 0, "figures": names})["figures"]
    side["fine"] = fine["figures"]
    contact = learning.load_params("fine").contact
    figures_ok = all(fine_meets(row, contact) for row in fine["figures"])
    time_ok = fine["seconds"] <= TARGETS["fine_seconds_max"]
    memory_ok = fine["peak_rss_bytes"] <= TARGETS["fine_peak_bytes_max"]
    same = parallel["actions"] == fine["actions"]  # the workers must learn what one process learns
    return {
        "title": "Fine drawing",
        "status": status(figures_ok and time_ok and memory_ok and same),
        "target": (f"fine alphabet complete, path within {TARGETS['fine_path_max']:g} of the figure and back, "
                   f">= {TARGETS['fine_contact_share_min']:.0%} in contact, no deeper than the contact distance; "
                   f"<= {TARGETS['fine_seconds_max']:g} s and {mib(TARGETS['fine_peak_bytes_max'])} cold"),
        "figures_status": status(figures_ok), "time_status": status(time_ok), "memory_status": status(memory_ok),
        "five_degree_status": status(all(row["complete"] for row in five["figures"])),
        "figures": names, "seed": 0,
        "fine": fine, "five_degree": five, "workers": {
            "workers": parallel["workers"], "seconds": parallel["seconds"],
            "parent_peak_rss_bytes": parallel["peak_rss_bytes"], "worker_peak_rss_bytes": parallel["worker_peak_rss_bytes"],
            "same_strings": same}, "five_degree_changes": FIVE_DEGREE_FINE, "side_by_side": side,
    }


def markdown_fine(f: dict) -> list:
    def cell(value, digits=2):
        return "-" if value is None else f"{value:.{digits}f}"

    out = ["## 6. Fine drawing", "",
           f"`fine` preset (arm4, 1 degree grid, {f['fine']['states']:,} states, a vertex every 2 units, coarse to "
           f"fine), seed 0, cold in its own process: **{f['fine']['seconds']:.2f} s**, peak RSS "
           f"**{mib(f['fine']['peak_rss_bytes'])}** (after imports {mib(f['fine']['baseline_rss_bytes'])}). "
           f"Figures: **{f['figures_status']}**; time: **{f['time_status']}**; memory: **{f['memory_status']}**.",
           "", "| Figure | Complete | Unreached | Path->figure max / mean | Figure->path max | Contact | Deepest "
           "| Steps | Optimum (A*) | Ratio | Corridor states | s |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in f["fine"]["figures"]:
        out.append(f"| {r['figure']} | {'yes' if r['complete'] else 'no'} | {r['unreached']} / {r['segments']} | "
                   f"{cell(r['path_to_figure_max'])} / {cell(r['path_to_figure_mean'])} | "
                   f"{cell(r['figure_to_path_max'])} | {100 * r['contact_share']:.1f} % | {cell(r['deepest'])} | "
                   f"{r['steps']} | {r['optimal_steps'] if r['optimal_steps'] is not None else '- (' + str(r['optimal_reason']) + ')'} "
                   f"| {cell(r['steps_ratio'], 3)} | {r['corridor_states']:,} | {r['seconds']:.2f} |")
    par = f["workers"]
    out += ["", f"The same alphabet in {par['workers']} worker processes (`python -m armature_rl learn --workers "
            f"{par['workers']}`, a figure per process at a time; not in Blender): **{par['seconds']:.2f} s**, peak RSS "
            f"{mib(par['parent_peak_rss_bytes'])} in the parent and {mib(par['worker_peak_rss_bytes'])} in the largest "
            f"worker; the same strings as in one process: **{'yes' if par['same_strings'] else 'NO'}**."]
    five = f["five_degree"]
    out += ["", f"The same method on the 5 degree grid ({five['states']:,} states) with {f['five_degree_changes']}: "
            f"{sum(r['complete'] for r in five['figures'])} / {len(five['figures'])} complete "
            f"(**{f['five_degree_status']}**), {five['seconds']:.2f} s, peak {mib(five['peak_rss_bytes'])}.", "",
            "| Figure | Complete | Unreached | Path->figure max | Figure->path max | Contact | Deepest |",
            "|---|---|---|---|---|---|---|"]
    for r in five["figures"]:
        out.append(f"| {r['figure']} | {'yes' if r['complete'] else 'no'} | {r['unreached']} / {r['segments']} | "
                   f"{cell(r['path_to_figure_max'])} | {cell(r['figure_to_path_max'])} | "
                   f"{100 * r['contact_share']:.1f} % | {cell(r['deepest'])} |")
    out += ["", "Side by side (seed 0; thesis and tuned on the 10 degree grid): path->figure max / figure->path max "
            "/ contact share / deepest.", "", "| Figure | thesis | tuned | fine |", "|---|---|---|---|"]
    for k, name in enumerate(f["figures"]):
        cells = []
        for preset in ("thesis", "tuned", "fine"):
            r = f["side_by_side"][preset][k]
            cells.append(f"{cell(r['path_to_figure_max'])} / {cell(r['figure_to_path_max'])} / "
                         f"{100 * r['contact_share']:.0f} % / {cell(r['deepest'])}")
        out.append(f"| {name} | {' | '.join(cells)} |")
    out.append("")
    return out


def section_arm7(cfg: dict) -> dict:
    """A 7-DOF human arm learns one figure on its 10 degree grid (issue 12's target)."""
    names = cfg["arm7_figures"] or [ARM7_TARGET_FIGURE] + [n for n in ARM7_FIGURES if n != ARM7_TARGET_FIGURE]
    cases = [("tuned", name) for name in names] + ([("fine", ARM7_TARGET_FIGURE)] if cfg["arm7_fine"] else [])
    rows = []
    for preset, name in cases:
        runs = []
        for k in range(cfg["arm7_runs"]):
            log(f"8. arm7 {name} ({preset}), run {k + 1} of {cfg['arm7_runs']}")
            # The presets' own episodes even with --quick (20 fail every segment and take longer); the
            # smoke's 30 complete its vertical line (cfg["arm7_episodes"]).
            runs.append(run_child({"case": "arm7", "preset": preset, "figure": name, "seed": 0,
                                   "episodes": cfg["arm7_episodes"]}, timeout=900))
        seconds = [r["seconds"] for r in runs]
        peak = max(r["peak_rss_bytes"] for r in runs)
        first = runs[0]
        same = all(r["figure"]["steps"] == first["figure"]["steps"] and r["figure"]["complete"] ==
                   first["figure"]["complete"] for r in runs)
        ok = (first["figure"]["complete"] and statistics.median(seconds) <= TARGETS["arm7_seconds_max"]
              and peak <= TARGETS["arm7_peak_bytes_max"] and first["note"].startswith("this run may visit"))
        rows.append({"preset": preset, "figure": name, "runs": len(runs), "seconds_runs": seconds,
                     "seconds_best": min(seconds), "seconds_median": statistics.median(seconds),
                     "peak_rss_bytes": peak, "baseline_rss_bytes": min(r["baseline_rss_bytes"] for r in runs),
                     "same_result_every_run": same, "note": first["note"],
                     "estimate_visited": first["estimate_visited"], "estimate_bytes": first["estimate_bytes"],
                     "cached_states": first["cached_states"], "states": first["states"],
                     "metrics": first["figure"], "status": status(ok) if preset == "tuned" else "REPORTED"})
    target = rows[0]  # the first figure with tuned: ARM7_TARGET_FIGURE (quick: a shorter one)
    return {
        "title": "Your own armature: a 7-DOF arm",
        "status": target["status"],
        "target_figure": target["figure"],
        "target": (f"arm7 (7 DOF, 10 degree grid) learns {target['figure']} with tuned, complete, in <= "
                   f"{TARGETS['arm7_seconds_max']:g} s (median, cold) and <= "
                   f"{TARGETS['arm7_peak_bytes_max'] / 1e9:g} GB peak RSS, the memory estimate shown before it starts"),
        "rig": str(ARM7_RIG.relative_to(ROOT)), "seed": 0, "rows": rows,
    }


def markdown_arm7(a: dict) -> list:
    def cell(value, digits=2):
        return "-" if value is None else f"{value:.{digits}f}"

    first = a["rows"][0]
    out = ["## 8. Your own armature: a 7-DOF arm", "",
           f"`{a['rig']}` (shoulder 3, elbow 1, forearm twist 1, wrist 2; 85 + 55 + 10 units; "
           f"{first['states']:,} grid states), seed {a['seed']}, each run cold in its own process (the rig file, "
           f"the reach checks and learning). Target: {a['target']}. Status: **{a['status']}**.", "",
           "| Preset | Figure | Runs | Seconds best / median | Peak RSS | Complete | Unreached | Steps / A* | "
           "Max vertex error | Path->figure max | Figure->path max | Contact | Estimate shown | Status |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in a["rows"]:
        m = r["metrics"]
        estimate = "-" if r["estimate_bytes"] is None else f"{r['estimate_visited']:,} states, {mib(r['estimate_bytes'])}"
        out.append(f"| {r['preset']} | {r['figure']} | {r['runs']} | {r['seconds_best']:.2f} / "
                   f"{r['seconds_median']:.2f} | {mib(r['peak_rss_bytes'])} | {'yes' if m['complete'] else 'no'} | "
                   f"{m['unreached']} / {m['segments']} | {m['steps']} / {m['optimal_steps'] if m['optimal_steps'] is not None else '-'} | "
                   f"{cell(m['max_vertex_error'])} | {cell(m['path_to_figure_max'])} | {cell(m['figure_to_path_max'])} | "
                   f"{100 * m['contact_share']:.0f} % | {estimate} | {r['status']} |")
    out += ["", "What the command line prints before the target figure starts learning:", "",
            f"    {a['rows'][0]['note']}", ""]
    return out


def markdown_writing(w: dict) -> list:
    out = ["## 7. Writing a word", "", f"Target: {w['target']}. Status: **{w['status']}**."]
    if "drawing" not in w:
        return out + ["", f"Not measured: {w.get('reason')}", ""]
    d = w["drawing"]
    out += ["", f"{w['text']!r} on {len(w['lines'])} lines ({' / '.join(w['lines'])}), {w['letters']} letters, "
            f"{w['strokes']} strokes, {w['segments']} segments, {w['actions']} actions, {w['frames']} frames: layout "
            f"and reach check {w['plan_seconds']:.2f} s, learning {w['learn_seconds']:.2f} s, bake with chalk "
            f"{w['bake_seconds']:.2f} s, **{w['total_seconds']:.2f} s** in all; peak RSS {mib(w['peak_rss_bytes'])} "
            f"(the bpy module alone {mib(w['baseline_rss_bytes'])}).", "",
            f"Pen-down path to the strokes: max **{d['path_to_figure_max']:.2f}**, mean {d['path_to_figure_mean']:.2f}; "
            f"strokes to the path: max {d['figure_to_path_max']:.2f}; pen-down contact {100 * d['contact_share']:.1f} %; "
            f"stray chalk with the pen up: **{'yes' if d['stray_chalk'] else 'no'}** (the farthest pen-up touch from a "
            f"stroke {d['stray_distance_max']:.2f}); chalk strokes drawn {w['strokes_drawn']} of {w['strokes']}.", "",
            "| Letter | Path->strokes max / mean | Strokes->path max | Contact |", "|---|---|---|---|"]
    for entry in d["letters"]:
        cells = [entry.get(k) for k in ("path_to_strokes_max", "path_to_strokes_mean", "strokes_to_path_max")]
        shown = ["-" if c is None else f"{c:.2f}" for c in cells]
        out.append(f"| {entry['char']} | {shown[0]} / {shown[1]} | {shown[2]} | {100 * entry['contact_share']:.0f} % |")
    return out + [""]


def check_finite(value, where="results"):
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"{where} is not finite: {value}")
    if isinstance(value, dict):
        for k, v in value.items():
            check_finite(v, f"{where}.{k}")
    elif isinstance(value, list):
        for i, v in enumerate(value):
            check_finite(v, f"{where}[{i}]")


# The sections ``--only`` runs alone: (section, its markdown, the results' title).
ONLY = {
    "throughput": (section_throughput, markdown_throughput, "learner throughput"),
    "fine": (section_fine, markdown_fine, "fine drawing"),
    "writing": (section_writing, markdown_writing, "writing"),
    "arm7": (section_arm7, markdown_arm7, "a 7-DOF arm"),
    "motion": (section_motion, markdown_motion, "motion"),
    "corpus": (robust.section_corpus, robust.markdown_corpus, "any text"),
    "chains": (robust.section_chains, robust.markdown_chains, "any arm"),
}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    size = parser.add_mutually_exclusive_group()
    size.add_argument("--quick", action="store_true", help="a tiny setting that checks the harness (~50 s)")
    size.add_argument("--smoke", action="store_true",
                      help="lighter than --quick: that every section runs, for the tests (~20 s)")
    parser.add_argument("--out", default=str(BENCH / "_results"),
                        help="folder for results.md and results.json (default bench/_results/)")
    parser.add_argument("--only", choices=sorted(ONLY),
                        help="run one section alone (its results only)")
    parser.add_argument("--child", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        print(json.dumps(child_main(json.loads(args.child))))
        return 0

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    setting = "smoke" if args.smoke else "quick" if args.quick else "full"
    cfg = {"full": FULL, "quick": QUICK, "smoke": SMOKE}[setting]
    began = time.perf_counter()
    # "quick": whether the numbers come from a reduced setting (--quick or --smoke); "setting": which.
    doc = {"benchmark": "armature_rl", "quick": setting != "full", "setting": setting,
           "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
           "machine": machine(), "load_start": load_average(), "settings": cfg, "targets": TARGETS,
           "sections": {}}
    records_by_seed: dict = {}
    sections = doc["sections"]
    if args.only:
        section, write_markdown, name = ONLY[args.only]
        sections[args.only] = section(cfg)
        doc["load_end"] = load_average()
        doc["total_seconds"] = time.perf_counter() - began
        check_finite(doc)
        (out / f"results_{args.only}.json").write_text(json.dumps(doc, indent=1, allow_nan=False) + "\n",
                                                       encoding="utf-8")
        (out / f"results_{args.only}.md").write_text("\n".join([f"# Armature RL benchmark: {name}", ""]
                                                               + write_markdown(sections[args.only])), encoding="utf-8")
        log(f"{sections[args.only]['title']}: {sections[args.only]['status']}; wrote {out / f'results_{args.only}.md'}")
        return 0
    log("1. learner throughput")
    sections["learner_throughput"] = section_throughput(cfg)
    log("2. time to the whole alphabet")
    sections["alphabet_time"] = section_alphabet(cfg, records_by_seed)
    log("3. quality")
    sections["quality"] = section_quality(cfg, records_by_seed)
    log("4. scale")
    sections["scale"] = section_scale(cfg)
    log("5. bake")
    sections["bake"] = section_bake(cfg)
    sections["bake_length"] = section_bake_length(cfg)
    sections["fine"] = section_fine(cfg)
    log("7. writing a word")
    sections["writing"] = section_writing(cfg)
    log("8. a 7-DOF arm")
    sections["arm7"] = section_arm7(cfg)
    log("9. motion that reads as human")
    sections["motion"] = section_motion(cfg)
    log("10. any text on the built-in arm")
    sections["corpus"] = robust.section_corpus(cfg)
    log("11. any arm")
    sections["chains"] = robust.section_chains(cfg)
    doc["load_end"] = load_average()
    doc["total_seconds"] = time.perf_counter() - began
    check_finite(doc)

    (out / "results.json").write_text(json.dumps(doc, indent=1, allow_nan=False) + "\n", encoding="utf-8")
    (out / "results.md").write_text(markdown(doc), encoding="utf-8")
    for key, section in sections.items():
        log(f"{section['title']}: {section['status']}")
    log(f"wrote {out / 'results.md'} and {out / 'results.json'} in {doc['total_seconds']:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
