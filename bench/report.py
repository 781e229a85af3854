"""results.md: the setting, the machine and the load, the summary table (each section's rows), then each
section's part in order."""

from __future__ import annotations


def header(doc: dict) -> list:
    m = doc["machine"]
    out = ["# Armature RL benchmark", ""]
    flag = {"full": "", "quick": " --quick", "smoke": " --smoke"}[doc["setting"]]
    if doc["setting"] == "smoke":
        out += ["**Smoke setting** (`--smoke`): the quick setting with smaller cases, to check that the harness "
                "runs end to end; the numbers are not comparable to the targets.", ""]
    elif doc["quick"]:
        out += ["**Quick setting** (`--quick`): tiny episode counts and one seed, to check the harness; "
                "the numbers are not comparable to the targets.", ""]
    return out + [f"Measured in one run of `python bench/run.py{flag}` on "
                  f"{doc['date']}, {doc['total_seconds']:.1f} s in all.", "",
                  f"- Machine: {m['cpu_model']}, {m['cores']} cores ({m['usable_cores']} usable), "
                  f"{(m['memory_bytes'] or 0) / 2**30:.1f} GiB RAM, {m['platform']}",
                  f"- Python {m['python']}, numpy {m['numpy']}",
                  f"- Load average (1, 5, 15 min) at start {doc['load_start']}, at end {doc['load_end']}: "
                  "other work on the machine makes the timings noisy.",
                  "- Every timing is the median of several runs (`time.perf_counter`).", "",
                  "| Section | Measured | Target | Result |", "|---|---|---|---|"]


def markdown(doc: dict, sections: tuple) -> str:
    """The whole report; ``sections`` is (results key, module) in order, those not in ``doc`` left out."""
    present = [(module, doc["sections"][key]) for key, module in sections if key in doc["sections"]]
    out = header(doc)
    for module, result in present:
        if hasattr(module, "summary"):
            out += module.summary(result)
    out.append("")
    for module, result in present:
        out += module.markdown(result)
    return "\n".join(out)
