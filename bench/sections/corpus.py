"""10. Any text on the built-in arm (issue 18, "any arm, any text"): a corpus of texts, every glyph and
words of bench/words.txt written with ``fine``; `write_row` writes one text (section 11's texts too)."""

from __future__ import annotations

import random
import statistics
import time

from harness import BENCH, GridWorld, load_rig, log

from armature_rl.core.params import load_params
from armature_rl.writing.glyphs import glyph_set
from armature_rl.writing.text_job import TextOptions, plan_text, write_text
from armature_rl.writing.text_record import writing_record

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


def corpus_words(count: int = WORD_COUNT, seed: int = WORD_SEED) -> list[str]:
    """``count`` words of bench/words.txt chosen by ``seed``, each lower case, capitalised or upper case."""
    words = [w for line in (BENCH / "words.txt").read_text(encoding="utf-8").splitlines()
             if not line.startswith("#") for w in line.split()]
    rng = random.Random(seed)
    return [rng.choice((str.lower, str.capitalize, str.upper))(w) for w in rng.sample(words, count)]


def write_row(world, text: str, options: dict, params, seed: int = 0) -> dict:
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


def run(cfg: dict, shared: dict) -> dict:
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
        log(f"10. {kind} {text!r}: {'ok' if row['ok'] else 'NOT OK'} in {row['seconds']:.1f} s")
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


def markdown(c: dict) -> list:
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
