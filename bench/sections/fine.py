"""6. Fine drawing: the ``fine`` preset (1 degree grid, a vertex every 2 units, coarse to fine) on the
whole alphabet, cold, in its own process (per figure: complete, path to figure max / mean, figure to path
max, contact share, deepest penetration, steps, steps / A* optimum, seconds; the alphabet's time and peak
RSS), the same in worker processes, the 5 degree alphabet with the same method (`FIVE_DEGREE_FINE`), and
thesis / tuned / fine side by side on the drawing metrics."""

from __future__ import annotations

import resource
import time
from dataclasses import replace

from harness import (GridWorld, alphabet, cell, drawing_summary, figures, learning, load_rig, log, mib,
                     peak_rss_bytes, run_child, status)
from settings import TARGETS

from armature_rl.drawing.tasks import Task
from armature_rl.files import records as knowledge
from armature_rl.research import processes

# The fine method on the 5 degree grid: one action moves the hand up to 12
# units there (2.4 at 1 degree), so the lengths scale with the step: vertex
# spacing x 5, the contact band and the tube x 5; the posture weight, per
# degree, / 5; and tuned's episodes, step cap and slack, since a segment is
# no longer one or two actions long.
FIVE_DEGREE_FINE = {"grid_step": 5.0, "vertex_spacing": 10.0, "contact": 6.0, "corridor_tube": 6.0,
                    "posture_weight": 0.3, "episodes": 300, "step_cap": 100, "slack": 2.0}


def drawing_case(spec: dict) -> dict:
    """The child: ``spec``'s figures drawn cold with its preset (and ``changes``), in ``workers`` processes."""
    baseline = peak_rss_bytes()
    params = replace(learning.load_params(spec["preset"]), **spec.get("changes", {})).validate()
    began = time.perf_counter()
    world = GridWorld(load_rig("arm4", step=params.grid_step))
    job = alphabet.LearningJob(world, [Task(figures.load_figure(n)) for n in spec["figures"]],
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


CHILDREN = {"drawing": drawing_case}


def fine_meets(row: dict, contact: float) -> bool:
    return (row["complete"] and row["path_to_figure_max"] is not None
            and row["path_to_figure_max"] <= TARGETS["fine_path_max"]
            and row["figure_to_path_max"] <= TARGETS["fine_path_max"]
            and row["contact_share"] >= TARGETS["fine_contact_share_min"] and row["deepest"] <= contact)


def run(cfg: dict, shared: dict) -> dict:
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


def markdown(f: dict) -> list:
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
