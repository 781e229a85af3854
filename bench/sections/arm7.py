"""8. Your own armature (issue 12): a 7-DOF human arm (bench/rigs/arm7.json: shoulder 3, elbow 1, forearm
twist 1, wrist 2, on its 10 degree grid of 234 million states) learning one figure with ``tuned``, cold, in
its own process, several times: seconds (best and median), peak RSS, complete, the drawing metrics and
the memory estimate shown before it starts; against <= 30 s and 1 GB for `ARM7_TARGET_FIGURE`; the other
figures (`ARM7_FIGURES`) and ``fine`` are reported."""

from __future__ import annotations

import statistics
import time

from harness import (BENCH, ROOT, GridWorld, alphabet, cell, drawing_summary, figures, load_rig, log, mib,
                     params_for, peak_rss_bytes, run_child, status)
from settings import TARGETS

from armature_rl.drawing.budget import memory_estimate
from armature_rl.drawing.tasks import Task
from armature_rl.files import records as knowledge

# The 7-DOF arm, the figure the target is judged on and the others reported.
ARM7_RIG = BENCH / "rigs" / "arm7.json"
ARM7_TARGET_FIGURE = "quartercircle"
ARM7_FIGURES = ["quartercircle", "vline", "hline"]


def arm7_case(spec: dict) -> dict:
    """The child: one figure on arm7, cold: the rig file, the world, the reach checks (IK on its 234
    million state grid) and learning."""
    baseline = peak_rss_bytes()
    params = params_for(spec["preset"], {"episodes": spec.get("episodes")})
    began = time.perf_counter()
    world = GridWorld(load_rig(str(ARM7_RIG), step=params.grid_step))  # fine: its 1 degree grid
    job = alphabet.LearningJob(world, [Task(figures.load_figure(spec["figure"]))], params,
                               spec["seed"])
    note = job.memory_note()  # what the command line shows before it starts
    estimate = None if job.corridor else memory_estimate(world, params, job.total_segments, 1)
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


CHILDREN = {"arm7": arm7_case}


def run(cfg: dict, shared: dict) -> dict:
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


def summary(a: dict) -> list:
    row = a["rows"][0]
    return [f"| 8. 7-DOF arm, {row['figure']} (tuned, 10 degree), cold | {row['seconds_median']:.2f} s, "
            f"{mib(row['peak_rss_bytes'])}, {'complete' if row['metrics']['complete'] else 'not complete'} | "
            f"<= 30 s, <= 1 GB, complete | {a['status']} |"]


def markdown(a: dict) -> list:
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
