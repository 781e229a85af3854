"""Bench sections 10 and 11 (issue 18, "any arm, any text"): writing a corpus of texts on the
built-in arm with `fine`, and drawing and writing on other arms (a Rigify metarig's 6-DOF and 4-DOF
arms, the 7-DOF arm7).  Run by `bench/run.py` (`--only corpus`, `--only chains`); every case of
section 11 runs cold in its own process, so its peak memory is its own."""

from __future__ import annotations

import json
import os
import random
import statistics
import subprocess
import sys
import time
from pathlib import Path

BENCH = Path(__file__).resolve().parent
ROOT = BENCH.parent
RIGS = BENCH / "rigs"
NEAR, CONTACT = 1.5, 0.95  # the targets: chalk within 1.5 units both ways, 95 % in contact
WORD_COUNT, WORD_SEED = 50, 0
# The corpus: each text with the options it is written with (the defaults but where it would not fit).
CORPUS = (
    ("hello world", {}),
    ("HELLO WORLD", {}),
    ("The quick brown fox jumps over the lazy dog", {"letter_height": 8.0, "max_width": 180.0}),
    ("0123456789", {"letter_height": 10.0}),
    ("Armature RL, 2008!", {"letter_height": 12.0}),
    ("Is it 3.5, or 4?", {}),
)
WORD_OPTIONS = {"max_width": 150.0}
CASE_TIMEOUT = 900.0  # seconds a case of section 11 may run before it is stopped and reported
CHAIN_FIGURES = ("circle", "semicircle", "quartercircle", "hline", "vline", "sline", "bsline")


def corpus_words(count: int = WORD_COUNT, seed: int = WORD_SEED) -> list[str]:
    """``count`` words of bench/words.txt chosen by ``seed``, each lower case, capitalised or upper case."""
    words = [w for line in (BENCH / "words.txt").read_text(encoding="utf-8").splitlines()
             if not line.startswith("#") for w in line.split()]
    rng = random.Random(seed)
    return [rng.choice((str.lower, str.capitalize, str.upper))(w) for w in rng.sample(words, count)]


def write_row(world, text: str, options: dict, params, seed: int = 0) -> dict:
    from armature_rl.writing.text_record import writing_record
    from armature_rl.writing.text_job import TextOptions, plan_text, write_text

    began = time.perf_counter()
    try:
        choice = TextOptions(**options)
        layout = plan_text(world.rig, text, choice)
        planned = time.perf_counter()
        result = write_text(world, layout, params, seed, choice)
    except Exception as error:  # a refusal is a result of the case, reported as such
        return {"text": text, "options": options, "ok": False, "error": f"{type(error).__name__}: {error}",
                "seconds": time.perf_counter() - began}
    record = writing_record(result)
    drawing = record["metrics"]["drawing"]
    ok = (record["metrics"]["complete"] and drawing["path_to_figure_max"] is not None
          and drawing["path_to_figure_max"] <= NEAR and drawing["figure_to_path_max"] <= NEAR
          and drawing["contact_share"] >= CONTACT and not drawing["stray_chalk"])
    return {"text": text, "options": options, "ok": bool(ok), "complete": record["metrics"]["complete"],
            "lines": list(layout.lines), "path_to_strokes_max": drawing["path_to_figure_max"],
            "strokes_to_path_max": drawing["figure_to_path_max"], "contact_share": drawing["contact_share"],
            "stray_distance_max": drawing["stray_distance_max"], "stray_chalk": drawing["stray_chalk"],
            "plan_seconds": planned - began, "seconds": time.perf_counter() - began,
            "corridor_note": record["metrics"].get("corridor_note")}


def section_corpus(cfg: dict) -> dict:
    from armature_rl.writing.glyphs import glyph_set
    from armature_rl.core.params import load_params
    from armature_rl.core.rig import load_rig
    from armature_rl.core.world import GridWorld

    params = load_params("fine")
    world = GridWorld(load_rig("arm4").with_step(params.grid_step))
    glyphs = [c for c in glyph_set().glyphs if c.strip()]
    cases = ([(t, o, "text") for t, o in CORPUS[:cfg.get("corpus_texts")]]
             + [(c, {}, "glyph") for c in glyphs[:cfg.get("corpus_glyphs")]]
             + [(w, WORD_OPTIONS, "word") for w in corpus_words(cfg.get("corpus_words", WORD_COUNT))])
    rows = []
    for text, options, kind in cases:
        row = write_row(world, text, options, params)
        row["kind"] = kind
        rows.append(row)
        print(f"[bench] 10. {kind} {text!r}: {'ok' if row['ok'] else 'NOT OK'} in {row['seconds']:.1f} s",
              file=sys.stderr, flush=True)
    by_kind = {k: [r for r in rows if r["kind"] == k] for k in ("text", "glyph", "word")}
    words_ok = sum(r["ok"] for r in by_kind["word"])
    seconds = [r["seconds"] for r in rows]
    status = all(r["ok"] for r in by_kind["text"] + by_kind["glyph"]) and words_ok >= len(by_kind["word"]) - 1
    return {"title": "Any text on the built-in arm", "status": "PASS" if status else "FALLS SHORT",
            "target": (f"every corpus text and glyph complete, chalk within {NEAR} units both ways, contact >= "
                       f"{CONTACT:.0%}, no stray chalk; of {len(by_kind['word'])} words at least "
                       f"{len(by_kind['word']) - 1}"),
            "rows": rows, "words_ok": words_ok,
            "seconds_median": statistics.median(seconds), "seconds_max": max(seconds),
            "seconds_quartiles": statistics.quantiles(seconds, n=4) if len(seconds) > 1 else seconds}


def chain_case(spec: dict) -> dict:
    """One case of section 11, run in this (child) process."""
    import resource

    from armature_rl.drawing.figures import load_figure
    from armature_rl.drawing.job import LearningJob, Task
    from armature_rl.core.params import load_params
    from armature_rl.drawing.placement import place_figures
    from armature_rl.files.records import figure_record
    from armature_rl.core.rig import load_rig
    from armature_rl.core.world import GridWorld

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


def section_chains(cfg: dict) -> dict:
    cases = []
    for case in CHAIN_CASES[:cfg.get("chain_cases")]:
        print(f"[bench] 11. {case['name']}", file=sys.stderr, flush=True)
        spec = {k: v for k, v in case.items() if k not in ("name", "seconds_max", "bytes_max")}
        try:
            done = subprocess.run([sys.executable, str(Path(__file__)), json.dumps(spec)], capture_output=True,
                                  text=True, cwd=str(ROOT), timeout=CASE_TIMEOUT,
                                  env={**os.environ, "PYTHONPATH": str(ROOT)})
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


def markdown_corpus(c: dict) -> list:
    out = ["## 10. Any text on the built-in arm", "", f"Target: {c['target']}. Status: **{c['status']}**.", "",
           f"Words: {c['words_ok']} of {sum(r['kind'] == 'word' for r in c['rows'])} within the targets. Seconds "
           f"per text (layout, reach check and learning): median {c['seconds_median']:.1f}, quartiles "
           f"{' / '.join(f'{q:.1f}' for q in c['seconds_quartiles'])}, max {c['seconds_max']:.1f}.", "",
           "| Kind | Text | OK | Path->strokes max | Strokes->path max | Contact | Stray max | Seconds | Note |",
           "|---|---|---|---|---|---|---|---|---|"]
    for r in c["rows"]:
        if r["kind"] == "glyph" and r["ok"]:
            continue  # the glyphs that pass are counted below, not listed
        if "error" in r:
            out.append(f"| {r['kind']} | {r['text']!r} | no | - | - | - | - | {r['seconds']:.1f} | {r['error'][:120]} |")
            continue
        out.append(f"| {r['kind']} | {r['text']!r} | {'yes' if r['ok'] else '**no**'} | {r['path_to_strokes_max']} | "
                   f"{r['strokes_to_path_max']} | {100 * r['contact_share']:.0f} % | {r['stray_distance_max']} | "
                   f"{r['seconds']:.1f} | {(r.get('corridor_note') or '')[:120]} |")
    glyphs = [r for r in c["rows"] if r["kind"] == "glyph"]
    out += ["", f"Glyphs alone: {sum(r['ok'] for r in glyphs)} of {len(glyphs)} within the targets (those that are "
            f"not are listed above).", ""]
    return out


def markdown_chains(c: dict) -> list:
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


if __name__ == "__main__":
    print(json.dumps(chain_case(json.loads(sys.argv[1]))))
