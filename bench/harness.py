"""What the benchmark's sections share: where things are, the statuses, timing and memory, the machine,
one learned figure's summary, and running a case in a child process (``run.py --child``) or a bpy script."""

from __future__ import annotations

import gc
import importlib.util
import json
import math
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

BENCH = Path(__file__).resolve().parent
ROOT = BENCH.parent
for _path in (str(BENCH), str(ROOT)):  # the bench runs from a checkout, not installed
    if _path not in sys.path:
        sys.path.insert(0, _path)

import numpy as np  # noqa: E402

from armature_rl.core import params as learning  # noqa: E402
from armature_rl.core.rig_file import load_rig  # noqa: E402
from armature_rl.core.world import GridWorld  # noqa: E402
from armature_rl.drawing import figures  # noqa: E402
from armature_rl.drawing import job as alphabet  # noqa: E402

PASS, SHORT, SKIPPED, ERROR = "PASS", "FALLS SHORT", "SKIPPED", "ERROR"


def log(message: str) -> None:
    print(f"[bench] {message}", file=sys.stderr, flush=True)


def status(ok: bool) -> str:
    return PASS if ok else SHORT


def mib(value) -> str:
    return f"{value / 2**20:.0f} MiB"


def cell(value, digits=2) -> str:
    """A table's number, or "-" where there is none."""
    return "-" if value is None else f"{value:.{digits}f}"


def params_for(name: str, cfg: dict, **changes) -> learning.LearningParams:
    params = learning.load_params(name)
    if cfg["episodes"] is not None:
        changes.setdefault("episodes", cfg["episodes"])
    return replace(params, **changes).validate() if changes else params


def timed(function, *args):
    gc.collect()
    began = time.perf_counter()
    value = function(*args)
    return time.perf_counter() - began, value


def peak_rss_bytes() -> int:
    """This process's peak resident set (VmHWM), falling back to ru_maxrss."""
    try:
        with open("/proc/self/status", encoding="ascii") as stream:
            for line in stream:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss) * 1024


def _first_field(path: str, prefix: str, errors: str = "strict") -> str | None:
    """What follows the first line of ``path`` starting with ``prefix`` (case-insensitive), if any."""
    try:
        with open(path, encoding="utf-8", errors=errors) as stream:
            for line in stream:
                if line.lower().startswith(prefix.lower()):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return None


def machine() -> dict:
    cpu = _first_field("/proc/cpuinfo", "model name", errors="replace") or platform.processor() or platform.machine()
    total = _first_field("/proc/meminfo", "MemTotal:")
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = os.cpu_count()
    return {
        "cpu_model": cpu,
        "cores": os.cpu_count(),
        "usable_cores": usable,
        "memory_bytes": None if total is None else int(total.split()[0]) * 1024,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "platform": platform.platform(),
    }


def load_average() -> list:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return []


def check_finite(value, where="results"):
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"{where} is not finite: {value}")
    if isinstance(value, dict):
        for k, v in value.items():
            check_finite(v, f"{where}.{k}")
    elif isinstance(value, list):
        for i, v in enumerate(value):
            check_finite(v, f"{where}[{i}]")


def thesis_figures() -> list:
    return [figures.load_figure(name) for name in figures.THESIS_FIGURES]


def cold_alphabet(params, seed: int, step=None, names=None):
    """GridWorld (FK table included) plus every figure, from nothing."""
    world = GridWorld(load_rig("arm4") if step is None else load_rig("arm4", step=step))
    chosen = thesis_figures() if names is None else [figures.load_figure(n) for n in names]
    results = alphabet.learn_figures(world, chosen, params, seed)
    return world, results


def record_summary(record: dict) -> dict:
    m = record["metrics"]
    excess = max(e - g for e, g in zip(m["vertex_errors"], m["grid_limits"]))
    optimal = m["optimal_steps"]
    return {
        "figure": record["figure"]["name"],
        "complete": bool(m["complete"]),
        "max_vertex_error": m["max_vertex_error"],
        "mean_vertex_error": m["mean_vertex_error"],
        "max_grid_limit": m["max_grid_limit"],
        "max_excess_over_grid_limit": round(excess, 6),
        "steps": m["steps"],
        "optimal_steps": optimal,
        "steps_ratio": None if not optimal else round(m["steps"] / optimal, 4),
        "train_steps": m["train_steps"],
    }


def drawing_summary(record: dict, seconds: float) -> dict:
    """One figure's chalk metrics, steps and optimum, from its record."""
    m, d = record["metrics"], record["metrics"]["drawing"]
    optimal = m["optimal_steps"]
    return {"figure": record["figure"]["name"], "complete": bool(m["complete"]),
            "segments": len(record["segments"]),
            "unreached": sum(not s["reached"] for s in record["segments"]),
            "path_to_figure_max": d["path_to_figure_max"], "path_to_figure_mean": d["path_to_figure_mean"],
            "figure_to_path_max": d["figure_to_path_max"], "contact_share": d["contact_share"],
            "deepest": d["deepest"], "steps": m["steps"], "optimal_steps": optimal,
            "optimal_reason": m["optimal_reason"],
            "steps_ratio": None if not optimal else round(m["steps"] / optimal, 4),
            "corridor_states": m["corridor_states"], "seconds": seconds}


def child_process(spec: dict, timeout: float) -> subprocess.CompletedProcess:
    """``spec``'s case run cold by ``run.py --child`` in a process of its own (its peak memory its own)."""
    command = [sys.executable, str(BENCH / "run.py"), "--child", json.dumps(spec)]
    return subprocess.run(command, capture_output=True, text=True, timeout=timeout, cwd=str(ROOT))


def run_child(spec: dict, timeout: float = 300.0) -> dict:
    """The JSON object ``spec``'s case printed in its child process; a failed child raises."""
    done = child_process(spec, timeout)
    if done.returncode != 0:
        raise RuntimeError(f"child {spec['case']} failed ({done.returncode}): {done.stderr.strip()[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def run_bpy_script(script: str, arguments: list, timeout: float) -> dict:
    """A bench script run with the bpy module in its own process (BLENDER_USER_RESOURCES in a
    temporary folder): the JSON object of its last line, or {"status", "reason"} when it could not run."""
    if importlib.util.find_spec("bpy") is None:
        return {"status": SKIPPED, "reason": "bpy does not import in this Python"}
    with tempfile.TemporaryDirectory(prefix="armrl-bench-") as folder:
        env = dict(os.environ, BLENDER_USER_RESOURCES=folder)
        command = [sys.executable, str(BENCH / script), *map(str, arguments)]
        try:
            done = subprocess.run(command, capture_output=True, text=True, timeout=timeout, env=env, cwd=folder)
        except subprocess.TimeoutExpired:
            return {"status": ERROR, "reason": "the bpy child timed out"}
    if done.returncode != 0:
        return {"status": ERROR, "reason": done.stderr.strip()[-2000:] or done.stdout.strip()[-2000:]}
    measured = json.loads(done.stdout.strip().splitlines()[-1])
    if "skipped" in measured:
        return {"status": SKIPPED, "reason": measured["skipped"]}
    return measured
