"""The benchmark's settings (full, ``--quick``, ``--smoke``) and its targets, written into results.json."""

from __future__ import annotations

from harness import figures  # the engine's, imported where harness puts the checkout on sys.path

FULL = {
    "episodes": None,              # None: the presets' own episode counts
    "throughput_segments": 6,
    # Each side's run takes about 0.1 s (shipped) and 0.4 s (reference) here: 5 pairs gave ratios of 2.6
    # to 4.0 minutes apart; the median of 21 interleaved pairs moves much less (docs/benchmark.md, Notes).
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
    "corpus_texts": None,          # None: every text of sections/corpus.py's CORPUS
    "corpus_glyphs": None,         # None: every glyph of the set
    "corpus_words": 50,
    "chain_cases": None,           # None: every case of sections/chains.py's CHAIN_CASES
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
    "arm7_episodes": None,         # the presets' own even here (see sections/arm7.py)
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
