#!/usr/bin/env python
"""The benchmark of Armature RL (``make bench``): speed, quality and scale, measured in one run.

    python bench/run.py [--quick | --smoke] [--out DIR] [--only SECTION]

Writes DIR/results.md (for people) and DIR/results.json (the same numbers, for programs); DIR defaults
to bench/_results/.  Every timing is the median of several runs with ``time.perf_counter``.  The
sections, a module each in bench/sections/ (what each measures is its docstring), run in this order:

1. ``throughput``: the shipped Q-learning against a plain one written from Fig. 3.2;
2. ``alphabet``: time to the whole alphabet from a cold start (FK table included);
3. ``quality``: quality per figure, and how often each figure completes over 20 seeds;
4. ``scale``: the alphabet on a 5 degree grid and the arm2 reach task, each in its own process;
5. ``bake``: baking 10,000 keyframes per curve in the bpy module (when it imports), and
   ``bake_length``: the extension's bake of a short and a long animation (row 7 of the summary);
6. ``fine``: the ``fine`` preset on the whole alphabet, cold, in its own process and in workers;
7. ``writing``: 'HELLO WORLD', learned and baked in the bpy module;
8. ``arm7``: your own armature, a 7-DOF human arm learning one figure on its 10 degree grid;
9. ``motion``: motion that reads as human, measured on what Blender plays;
10. ``corpus``: any text on the built-in arm; 11. ``chains``: any arm.

``--only throughput`` (``fine``, ``writing``, ``arm7``, ``motion``, ``corpus``, ``chains``) runs that
section alone and writes DIR/results_<name>.md and .json.  ``--child SPEC`` runs one case of a section
cold in this process (how the sections measure a case's own peak memory) and prints its JSON.

``--quick`` runs a tiny setting (few episodes, one seed, one figure on the 5 degree grid, a small bake)
to check that the harness works; its numbers are not comparable to the targets.  ``--smoke`` is lighter
still, for the test that the harness runs end to end (tests/engine/test_bench.py): the quick setting
with fewer and smaller cases where a section's code is the same whatever the size (bench/settings.py).
Only numpy and the standard library are used, and only the engine's public functions (docs/CONTRACT.md).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import report
from harness import BENCH, check_finite, load_average, log, machine
from settings import FULL, QUICK, SMOKE, TARGETS
from sections import (alphabet, arm7, bake, bake_length, chains, corpus, fine, motion, quality, scale,
                      throughput, writing)

# (results key, module, what the log says before it runs); the report follows this order too.
SECTIONS = (
    ("learner_throughput", throughput, "1. learner throughput"),
    ("alphabet_time", alphabet, "2. time to the whole alphabet"),
    ("quality", quality, "3. quality"),
    ("scale", scale, "4. scale"),
    ("bake", bake, "5. bake"),
    ("bake_length", bake_length, None),
    ("fine", fine, None),  # its cases say themselves
    ("writing", writing, "7. writing a word"),
    ("arm7", arm7, "8. a 7-DOF arm"),
    ("motion", motion, "9. motion that reads as human"),
    ("corpus", corpus, "10. any text on the built-in arm"),
    ("chains", chains, "11. any arm"),
)
# The sections ``--only`` runs alone: (module, the results' title).
ONLY = {
    "throughput": (throughput, "learner throughput"),
    "fine": (fine, "fine drawing"),
    "writing": (writing, "writing"),
    "arm7": (arm7, "a 7-DOF arm"),
    "motion": (motion, "motion"),
    "corpus": (corpus, "any text"),
    "chains": (chains, "any arm"),
}
CHILDREN = {case: function for _, module, _ in SECTIONS for case, function in getattr(module, "CHILDREN", {}).items()}


def child_main(spec: dict) -> dict:
    """One case of a section, run in this (child) process."""
    if spec.get("case") not in CHILDREN:
        raise SystemExit(f"unknown child case {spec.get('case')!r}; known: {', '.join(sorted(CHILDREN))}")
    return CHILDREN[spec["case"]](spec)


def arguments(argv) -> argparse.Namespace:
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
    return parser.parse_args(argv)


def write_json(path: Path, doc: dict) -> None:
    check_finite(doc)
    path.write_text(json.dumps(doc, indent=1, allow_nan=False) + "\n", encoding="utf-8")


def main(argv=None) -> int:
    args = arguments(argv)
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
    sections, shared = doc["sections"], {}
    chosen = [(args.only, ONLY[args.only][0], None)] if args.only else SECTIONS
    for key, module, message in chosen:
        if message:
            log(message)
        sections[key] = module.run(cfg, shared)
    doc["load_end"] = load_average()
    doc["total_seconds"] = time.perf_counter() - began
    if args.only:
        write_json(out / f"results_{args.only}.json", doc)
        (out / f"results_{args.only}.md").write_text("\n".join([f"# Armature RL benchmark: {ONLY[args.only][1]}", ""]
                                                               + module.markdown(sections[args.only])), encoding="utf-8")
        log(f"{sections[args.only]['title']}: {sections[args.only]['status']}; wrote {out / f'results_{args.only}.md'}")
        return 0
    write_json(out / "results.json", doc)
    (out / "results.md").write_text(report.markdown(doc, tuple((k, m) for k, m, _ in SECTIONS)), encoding="utf-8")
    for section in sections.values():
        log(f"{section['title']}: {section['status']}")
    log(f"wrote {out / 'results.md'} and {out / 'results.json'} in {doc['total_seconds']:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
