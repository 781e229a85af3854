"""The benchmark harness runs end to end in its smoke setting (no timing assertions).

`--smoke` is `--quick` with smaller cases where a section runs the same code whatever the size
(bench/settings.py's SMOKE): this test checks that every section runs and reports, not its numbers, and
takes about 20 s instead of 50."""

import importlib.util
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SECTIONS = ("learner_throughput", "alphabet_time", "quality", "scale", "bake", "arm7")
# SECTIONS' numbers are checked below; the other sections' status is checked too (a section whose bpy
# child fails is reported as ERROR, not raised: only its status tells).
OTHER_SECTIONS = ("bake_length", "fine", "writing", "motion", "corpus", "chains")


def numbers(value, where="results"):
    """Every number in a JSON value, with where it is."""
    if isinstance(value, bool):
        return
    if isinstance(value, (int, float)):
        yield where, value
    elif isinstance(value, dict):
        for key, item in value.items():
            yield from numbers(item, f"{where}.{key}")
    elif isinstance(value, list):
        for index, item in enumerate(value):
            yield from numbers(item, f"{where}[{index}]")


@pytest.fixture(scope="module")
def quick_results(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    done = subprocess.run([sys.executable, str(ROOT / "bench" / "run.py"), "--smoke", "--out", str(out)],
                          capture_output=True, text=True, timeout=300, cwd=str(ROOT))
    assert done.returncode == 0, done.stderr[-3000:]
    assert (out / "results.md").read_text(encoding="utf-8").startswith("# Armature RL benchmark")
    return json.loads((out / "results.json").read_text(encoding="utf-8"))


def test_every_section_with_a_status(quick_results):
    assert quick_results["quick"] is True and quick_results["setting"] == "smoke"
    assert set(SECTIONS + OTHER_SECTIONS) <= set(quick_results["sections"])
    for name in SECTIONS + OTHER_SECTIONS:
        section = quick_results["sections"][name]
        assert section["status"] in ("PASS", "FALLS SHORT", "SKIPPED"), (name, section.get("reason"))
        assert section["target"]


def test_machine_is_reported(quick_results):
    machine = quick_results["machine"]
    assert machine["cpu_model"] and machine["cores"] >= 1
    assert machine["python"] and machine["numpy"]


def test_numbers_finite(quick_results):
    found = list(numbers(quick_results))
    assert found
    for where, value in found:
        assert math.isfinite(value), where


def test_measured_values_positive(quick_results):
    s = quick_results["sections"]
    t = s["learner_throughput"]
    for side in ("shipped", "reference"):
        assert t[side]["transitions"] > 0
        assert t[side]["seconds_median"] > 0
        assert t[side]["transitions_per_second"] > 0
    assert t["ratio"] > 0

    a = s["alphabet_time"]
    assert a["seconds_median"] > 0 and a["runs"]
    assert all(r["seconds"] > 0 for r in a["runs"])

    q = s["quality"]
    assert [f["figure"] for f in q["figures"]] == list(a["figures"])
    for f in q["figures"]:
        assert f["steps"] > 0 and f["optimal_steps"] > 0
        assert f["max_vertex_error"] >= f["mean_vertex_error"] >= 0
        assert f["max_grid_limit"] > 0
    for preset in ("thesis", "tuned"):
        counts = q["completion"][preset]["complete_counts"]
        assert set(counts) == set(a["figures"])
        assert all(0 <= c <= len(q["completion_seeds"]) for c in counts.values())

    five = s["scale"]["alphabet_5deg"]
    assert five["states"] > 1_000_000
    assert five["seconds_median"] > 0
    assert five["peak_rss_bytes"] > five["baseline_rss_bytes"] > 0
    reach = s["scale"]["reach_arm2"]
    assert reach["seconds_median"] > 0 and reach["peak_rss_bytes"] > 0

    b = s["bake"]
    # SKIPPED only where bpy does not import; the engine tests run in .venv, which has it.
    has_bpy = importlib.util.find_spec("bpy") is not None
    assert (b["status"] == "SKIPPED") == (not has_bpy), b
    if has_bpy:
        assert b["keys_per_curve"] > 0 and b["curves"] == 3
        assert b["seconds_median"] > 0
        assert all(x > 0 for x in b["seconds_runs"])
