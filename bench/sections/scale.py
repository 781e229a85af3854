"""4. Scale: the alphabet on a 5 degree grid and the arm2 reach task, each case cold in a child process
so its peak memory is its own."""

from __future__ import annotations

import gc
import statistics
import time

import numpy as np
from harness import (PASS, GridWorld, alphabet, cold_alphabet, learning, load_rig, log, params_for,
                     peak_rss_bytes, record_summary, run_child, status, timed, mib)
from settings import TARGETS

from armature_rl.files import records as knowledge

# The arm2 reach task: from every joint at 0 to 2 units off the hand of pose (60, 90).
REACH_START_POSE = [0.0, 0.0]
REACH_GOAL_POSE = [60.0, 90.0]
REACH_GOAL_OFFSET = [2.0, -1.0, 0.0]


def alphabet_case(spec: dict) -> dict:
    """The child: the alphabet learned cold (on ``spec``'s grid step, of its figures)."""
    baseline = peak_rss_bytes()
    params = params_for(spec["preset"], {"episodes": spec.get("episodes")})
    seconds, (world, results) = timed(cold_alphabet, params, spec["seed"], spec.get("step"), spec.get("figures"))
    summaries = [record_summary(knowledge.figure_record(r, world.rig)) for r in results]
    return {"seconds_runs": [seconds], "states": world.state_count, "figures": summaries,
            "baseline_rss_bytes": baseline, "peak_rss_bytes": peak_rss_bytes()}


def reach_case(spec: dict) -> dict:
    """The child: arm2's reach task, cold, ``spec["runs"]`` times."""
    baseline = peak_rss_bytes()
    params = params_for(spec["preset"], {"episodes": spec.get("episodes")})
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


CHILDREN = {"alphabet": alphabet_case, "reach": reach_case}


def run(cfg: dict, shared: dict) -> dict:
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


def summary(sc: dict) -> list:
    five = sc["alphabet_5deg"]
    return [f"| 4. 5 degree alphabet time | {five['seconds_median']:.2f} s | <= 15 s | {five['time_status']} |",
            f"| 4. 5 degree alphabet peak RSS | {mib(five['peak_rss_bytes'])} | <= 1 GB | "
            f"{five['memory_status']} |"]


def markdown(sc: dict) -> list:
    five, reach = sc["alphabet_5deg"], sc["reach_arm2"]
    missed = [f["figure"] for f in five["quality"] if not f["complete"]]
    incomplete = f" (not complete: {', '.join(missed)})" if missed else ""
    return ["## 4. Scale", "",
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
            f"{reach['result']['final_distance']:.2f}.", ""]
