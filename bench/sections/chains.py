"""11. Any arm (issue 18, "any arm, any text"): drawing and writing on other arms (a Rigify metarig's 6-DOF
and 4-DOF arms, the 7-DOF arm7); every case runs cold in its own process (``run.py --child`` with the
case "chain"), so its peak memory is its own."""

from __future__ import annotations

import json
import resource
import subprocess
import time

from harness import BENCH, child_process, log
from sections.corpus import CONTACT, NEAR, write_row

from armature_rl.core.params import load_params
from armature_rl.core.rig_file import load_rig
from armature_rl.core.world import GridWorld
from armature_rl.drawing.figures import load_figure
from armature_rl.drawing.job import LearningJob
from armature_rl.drawing.tasks import Task
from armature_rl.drawing.placement import place_figures
from armature_rl.files.records import figure_record

RIGS = BENCH / "rigs"
CASE_TIMEOUT = 900.0  # seconds a case of section 11 may run before it is stopped and reported
CHAIN_FIGURES = ("circle", "semicircle", "quartercircle", "hline", "vline", "sline", "bsline")


def chain_case(spec: dict) -> dict:
    """One case of section 11, run in this (child) process."""
    params = load_params(spec["preset"])
    rig = load_rig(str(RIGS / spec["rig"]))
    began = time.perf_counter()
    names = spec.get("figures", CHAIN_FIGURES)
    figures = [load_figure(n) for n in names]
    if spec.get("place"):  # as `draw --chain` places them: centred before the shoulder, the largest that fits
        corridor = params.method == "corridor"
        step = params.coarse_step if corridor else params.grid_step
        checked = GridWorld(rig.with_step(step) if step else rig)
        tolerance = load_params(params.coarse_preset).tolerance if corridor else params.tolerance
        figures = place_figures(checked, figures, (0.0, 0.0), tolerance, rig.unit, None)
    world = GridWorld(rig.with_step(params.grid_step) if params.grid_step else rig)  # tuned: the rig's own grid
    rows = []
    if spec.get("text"):
        rows.append(write_row(world, spec["text"], spec.get("options", {}), params))
    else:
        job = LearningJob(world, [Task(f) for f in figures], params, 0)
        note = job.memory_note()
        for result in job.run():
            record = figure_record(result, world.rig)
            d = record["metrics"]["drawing"]
            ok = (result.complete and d["path_to_figure_max"] <= NEAR and d["contact_share"] >= CONTACT)
            rows.append({"figure": result.figure.name, "ok": bool(ok), "complete": result.complete,
                         "path_to_figure_max": d["path_to_figure_max"], "figure_to_path_max": d["figure_to_path_max"],
                         "contact_share": d["contact_share"], "corridor_states": result.corridor_states,
                         "seconds": result.seconds, "corridor_note": result.corridor_note, "memory_note": note})
    return {"seconds": time.perf_counter() - began, "rows": rows,
            "peak_rss_bytes": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024}


CHILDREN = {"chain": chain_case}

CHAIN_CASES = (
    {"name": "metarig left arm (6 DOF), the alphabet", "rig": "metarig_arm_l.json", "preset": "fine", "place": True,
     "seconds_max": 90.0, "bytes_max": 1e9},
    {"name": "metarig left arm (6 DOF), HELLO", "rig": "metarig_arm_l.json", "preset": "fine", "text": "HELLO",
     "seconds_max": 90.0, "bytes_max": 1e9},
    {"name": "metarig upper_arm.L:forearm.L (4 DOF), the circle, default preset", "rig": "metarig_arm_l4.json",
     "preset": "fine", "place": True, "figures": ["circle"], "seconds_max": None, "bytes_max": None},
) + tuple(  # the target on arm7: each figure within 60 s and 1 GB, so a case per figure, cold
    {"name": f"arm7 (7 DOF), {figure}, {preset}", "rig": "arm7.json", "preset": preset, "figures": [figure],
     "seconds_max": 60.0, "bytes_max": 1e9}
    for preset in ("tuned", "fine") for figure in CHAIN_FIGURES)


def run(cfg: dict, shared: dict) -> dict:
    cases = []
    for case in CHAIN_CASES[:cfg.get("chain_cases")]:
        log(f"11. {case['name']}")
        spec = {k: v for k, v in case.items() if k not in ("name", "seconds_max", "bytes_max")}
        try:
            done = child_process({"case": "chain", **spec}, CASE_TIMEOUT)
        except subprocess.TimeoutExpired:  # a case that does not end is a result too (arm7's fine bsline)
            cases.append({**case, "ok": False, "error": f"stopped after {CASE_TIMEOUT:g} s"})
            continue
        if done.returncode != 0:
            cases.append({**case, "ok": False, "error": done.stderr.strip()[-1500:]})
            continue
        out = json.loads(done.stdout.strip().splitlines()[-1])
        within = ((case["seconds_max"] is None or out["seconds"] <= case["seconds_max"])
                  and (case["bytes_max"] is None or out["peak_rss_bytes"] <= case["bytes_max"]))
        cases.append({**case, **out, "ok": bool(within and all(r["ok"] for r in out["rows"]))})
    return {"title": "Any arm", "status": "PASS" if all(c["ok"] for c in cases) else "FALLS SHORT",
            "target": (f"each case complete, chalk within {NEAR} units of each figure, contact >= {CONTACT:.0%}, "
                       f"within its time and memory (the metarig arm's alphabet 90 s and 1 GB)"), "cases": cases}


def markdown(c: dict) -> list:
    out = ["## 11. Any arm", "", f"Target: {c['target']}. Status: **{c['status']}**.", "",
           "| Case | Figure or text | OK | Complete | Path->figure max | Figure->path max | Contact | Corridor states | "
           "Seconds | Peak RSS of the case |", "|---|---|---|---|---|---|---|---|---|---|"]
    for case in c["cases"]:
        if "error" in case:
            out.append(f"| {case['name']} | - | no | - | - | - | - | - | - | {case['error'][-200:]} |")
            continue
        for r in case["rows"]:
            name = r.get("figure") or repr(r.get("text"))
            p2f = r.get("path_to_figure_max", r.get("path_to_strokes_max"))
            f2p = r.get("figure_to_path_max", r.get("strokes_to_path_max"))
            out.append(f"| {case['name']} | {name} | {'yes' if r['ok'] else '**no**'} | {r.get('complete')} | {p2f} | "
                       f"{f2p} | {100 * (r.get('contact_share') or 0):.0f} % | {r.get('corridor_states', '-')} | "
                       f"{r['seconds']:.1f} | - |")
        out.append(f"| {case['name']}: whole case | | {'yes' if case['ok'] else '**no**'} | | | | | | "
                   f"{case['seconds']:.1f} | {case['peak_rss_bytes'] / 2**20:.0f} MiB |")
    return out + [""]
