"""The thesis's experiments as a sweep: ``python -m armature_rl sweep``.

Every combination of rig, figure, learning preset and seed is one run,
learned by the engine's own `LearningJob` and scored by its own
`records.figure_record` (the numbers `learn` prints), in a worker: a local
process per run (``--workers``), or a Ray task on a cluster (``--ray ADDRESS``
or ``RAY_ADDRESS``).  Both go through one scheduler (`drive`) and one run
function (`guarded_run`): a worker that dies (killed, out of memory) has its
run started again once, then the run is reported as failed, never dropped.

Each finished run is one JSON line appended to ``OUT/runs.jsonl`` and synced
before the next is told, so a sweep stopped anywhere keeps every finished
run, and started again with the same ``--out`` runs only what is not there
(a run failed by a dead worker or an error is tried again).  The summary
(`sweep_report`) is written from every line at the end.

``ray`` is an optional extra, imported only for ``--ray``; the extension never
loads this module.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import re
import resource
import sys
import time
from collections import deque
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Callable, Iterable, Sequence

from ..common.errors import ArmatureRLError, one_line
from ..drawing.figures import THESIS_FIGURES, load_figure
from ..drawing.job import LearningJob
from ..drawing.tasks import Task
from ..core.params import SEED_SPEC, LearningParams, load_params
from ..common.presets import read_json_file
from ..common.safe_io import check_output_folder
from .processes import ForkedWorkers
from .ray_backend import RayBackend
from ..files.records import figure_record
from ..core.rig_file import load_rig
from ..core.world import GridWorld

RUNS_FILE = "runs.jsonl"
ATTEMPTS = 2  # a run whose worker dies is started once more, then reported as failed
# Grid limits (the nearest grid pose to each vertex) by rig and grid step: one search of the whole
# grid per figure is a sixth of a 10 degree run's setup, and the same for every seed.  Filled in the
# sweep's process before the workers fork (they inherit it), and kept by a Ray worker between tasks.
_LIMITS: dict = {}
FINISHED = ("ok",)  # a run that raised or whose worker died twice is run again by the next start


@dataclass(frozen=True)
class RunSpec:
    """One run of the sweep."""

    rig: str
    figure: str
    preset: str
    seed: int

    @property
    def key(self) -> tuple:
        return (self.rig, self.figure, self.preset, self.seed)


def parse_seeds(text: str) -> list[int]:
    """Seeds as ``0-19``, ``3`` or ``0,4,10-12``, each in the seed's range, in order, once each."""
    seeds: list[int] = []
    for part in (p.strip() for p in str(text).split(",")):
        match = re.fullmatch(r"(\d+)(?:\s*-\s*(\d+))?", part)
        if not match:
            raise ArmatureRLError(f"--seeds: {part!r:.40} is not a seed or a range like 0-19")
        low, high = int(match.group(1)), int(match.group(2) or match.group(1))
        if high < low:
            raise ArmatureRLError(f"--seeds: the range {part} runs backwards")
        for seed in range(low, high + 1):
            SEED_SPEC.check(seed)
            if seed not in seeds:
                seeds.append(seed)
    return seeds


def names(text: str, what: str) -> list[str]:
    listed = [p.strip() for p in str(text).split(",") if p.strip()]
    if not listed:
        raise ArmatureRLError(f"--{what}: name at least one")
    twice = sorted({name for name in listed if listed.count(name) > 1})
    if twice:  # one run each, not two: a name given twice is a slip for another name
        raise ArmatureRLError(f"--{what}: {', '.join(twice)} is named more than once: name each once "
                              f"(more runs of one kind: more --seeds)")
    return listed


def preset_params(preset: str) -> LearningParams:
    """A learning preset by name, or a preset JSON file by its path."""
    if preset.lower().endswith(".json"):
        return LearningParams.from_dict(read_json_file(preset)).validate()
    return load_params(preset).validate()


def _contents(kind: str, name: str) -> str:
    """A rig's, a figure's or a learning preset's contents as canonical JSON (what a run learns from)."""
    if kind == "rig":
        document = load_rig(name).to_dict()
    elif kind == "figure":
        figure = load_figure(name)
        document = {"points": [list(p) for p in figure.points], "definition": figure.definition}
    else:
        document = preset_params(name).to_dict()
    return json.dumps(document, sort_keys=True, default=str)


def inputs_digests(specs: Sequence[RunSpec]) -> dict:
    """Per run's key, a digest of the contents of its rig, figure and preset as they are now, not of
    their names: a runs line is taken as the run's only when it was learned from the same numbers (a
    preset file edited since does not match)."""
    contents: dict = {}
    digests = {}
    for spec in specs:
        named = (("rig", spec.rig), ("figure", spec.figure), ("preset", spec.preset))
        for which in named:
            if which not in contents:
                contents[which] = _contents(*which)
        parts = [contents[which] for which in named]
        digests[spec.key] = hashlib.sha256("\n".join(parts).encode("utf-8")).hexdigest()[:16]
    return digests


def sweep_specs(rigs: Sequence[str], figures: Sequence[str], presets: Sequence[str],
                seeds: Sequence[int]) -> list[RunSpec]:
    """Every run of the sweep, each input checked before any work (a rig without a board, an unknown
    name); the longest kinds first (the fine grid, then the longer figures), so the workers end together."""
    figures = list(THESIS_FIGURES) if list(figures) == ["all"] else list(figures)
    for rig in rigs:
        if load_rig(rig).board_z is None:
            raise ArmatureRLError(f"rig {rig!r} has no board (board_z): it learns reach tasks, not figures")
    for figure in figures:
        load_figure(figure)
    cost = {preset: preset_params(preset).budget_transitions() * (10.0 / (preset_params(preset).grid_step or 10.0))
            for preset in presets}
    points = {figure: len(load_figure(figure).points) for figure in figures}
    specs = [RunSpec(r, f, p, s) for r in rigs for p in presets for f in figures for s in seeds]
    return sorted(specs, key=lambda s: (-cost[s.preset], -points[s.figure]))


def reset_peak_memory() -> None:
    """Start the process's peak resident memory (VmHWM) afresh (Linux: /proc/self/clear_refs 5), so
    a worker that runs many runs (a Ray worker) reports each run's own peak."""
    try:
        with open("/proc/self/clear_refs", "w") as handle:
            handle.write("5")
    except OSError:
        pass


def peak_memory_mib() -> float:
    """The process's peak resident memory since `reset_peak_memory`, in MiB (elsewhere: since it began)."""
    try:
        with open("/proc/self/status") as handle:
            for line in handle:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / 2**20 if sys.platform == "darwin" else peak / 1024


def run_world(rig: str, params: LearningParams) -> GridWorld:
    """A fresh world of the run's rig and grid, sharing only the grid limits already found (a point's
    limit is the same number however it is asked for: `kinematics.exact_grid_limits` is per point)."""
    chosen = load_rig(rig, step=params.grid_step)
    limits = _LIMITS.setdefault((rig, chosen.step), {})
    return GridWorld(chosen, None, ({}, limits))


def prepare_limits(specs: Sequence[RunSpec]) -> None:
    """The grid limits of every figure's vertices, one pass over each exact grid (an estimated one,
    a fine grid, is left to its runs: its estimate is IK from starts that depend on the batch)."""
    wanted: dict = {}
    for spec in specs:
        wanted.setdefault((spec.rig, spec.preset), set()).add(spec.figure)
    for (rig, preset), figures in wanted.items():
        params = preset_params(preset)
        world = run_world(rig, params)
        if world.limits_estimated or params.method == "corridor" or params.vertex_spacing:
            continue
        world.grid_limits([tuple(v) for f in sorted(figures) for v in load_figure(f).vertices(world.rig.board_z)])


def execute_run(spec: RunSpec) -> dict:
    """Learn one run with the engine and score it as `learn` does: its JSON line.

    ``peak_memory_mib`` is the worker process's peak resident memory during the run and
    ``start_memory_mib`` its resident memory when the run began.  A local worker is a fork of the
    sweep's process: its resident pages include those it shares with the sweep (Python, numpy, the
    engine, the grid limits found before the fork) once it touches them.  A Ray worker is a process Ray
    started, which also holds Ray's own modules and connections, about 40 MiB more before any run
    (`ray_backend.RayBackend`).  So the peaks of the two backends are not comparable; what a run added,
    ``peak_memory_mib - start_memory_mib``, is."""
    reset_peak_memory()
    start_memory = peak_memory_mib()  # the peak was just reset to what is resident now
    began = time.perf_counter()
    params = preset_params(spec.preset)
    world = run_world(spec.rig, params)
    result = LearningJob(world, [Task(load_figure(spec.figure))], params, spec.seed).run()[0]
    metrics = figure_record(result, world.rig)["metrics"]
    optimum = metrics["optimal_steps"]
    return asdict(spec) | {
        "status": "ok", "complete": metrics["complete"],
        "max_vertex_error": metrics["max_vertex_error"], "mean_vertex_error": metrics["mean_vertex_error"],
        "max_grid_limit": metrics["max_grid_limit"], "steps": metrics["steps"], "optimal_steps": optimum,
        "steps_over_optimum": round(metrics["steps"] / optimum, 6) if optimum else None,
        "train_steps": metrics["train_steps"], "backtracks": metrics["backtracks"],
        "chalk": metrics["drawing"], "actions": result.actions,
        "seconds": metrics["seconds"], "run_seconds": round(time.perf_counter() - began, 6),
        "peak_memory_mib": round(peak_memory_mib(), 1), "start_memory_mib": round(start_memory, 1), "worker": f"{os.uname().nodename}:{os.getpid()}",
    }


def guarded_run(spec: RunSpec) -> dict:
    """`execute_run`, with an error of the run (an exception, not a dead worker) as its line."""
    try:
        return execute_run(spec)
    except Exception as error:  # noqa: BLE001 - any failure of one run is that run's result
        return asdict(spec) | {"status": "error", "error": one_line(f"{type(error).__name__}: {error}")}


def failed_row(spec: RunSpec, reason: str, attempts: int) -> dict:
    return asdict(spec) | {"status": "failed", "error": reason, "attempts": attempts}


# -- the scheduler the backends share (local: `processes.ForkedWorkers`, Ray: `ray_backend.RayBackend`) --
def drive(specs: Sequence[RunSpec], backend, sink: Callable[[dict], None]) -> None:
    """Run every spec on the backend, ``sink`` told each run's line as it ends; a run whose worker
    died is started again once (first in the queue), then told as failed."""
    pending = deque((spec, 1) for spec in specs)
    running = 0
    try:
        while pending or running:
            while pending and running < backend.capacity:
                spec, attempt = pending.popleft()
                backend.submit(spec, (spec, attempt))
                running += 1
            for (spec, attempt), row, why in backend.wait():
                running -= 1
                if row is not None:
                    sink(row | {"attempts": attempt})
                elif attempt < ATTEMPTS:
                    print(f"sweep: {'/'.join(map(str, spec.key))}: {why}; starting it again", file=sys.stderr)
                    pending.appendleft((spec, attempt + 1))
                else:
                    sink(failed_row(spec, why, attempt))
    finally:
        backend.close()


# -- the results file -------------------------------------------------------------------------------
def row_key(row: dict) -> tuple:
    return (row.get("rig"), row.get("figure"), row.get("preset"), row.get("seed"))


def read_runs(path: Path) -> list[dict]:
    """The lines of a runs file; a last line cut short (the sweep stopped while writing it) is
    removed from the file, so the next line appended starts on a line of its own."""
    if not path.is_file():
        return []
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        data = data[:data.rfind(b"\n") + 1]
        with open(path, "r+b") as handle:
            handle.truncate(len(data))
    rows = []
    for number, line in enumerate(data.decode("utf-8").splitlines(), start=1):
        try:
            row = json.loads(line)
        except ValueError:
            raise ArmatureRLError(f"{path}: line {number} is not JSON: not a sweep's runs file") from None
        if not isinstance(row, dict) or "status" not in row:
            raise ArmatureRLError(f"{path}: line {number} is not a run: not a sweep's runs file")
        rows.append(row)
    return rows


def current_rows(rows: list[dict], digests: dict) -> tuple[list[dict], int]:
    """The lines still true of the sweep's specs (keyed by `inputs_digests`) or of no spec of it, and how
    many finished ones of its specs were learned from other contents (kept in the file, left out)."""
    kept = [row for row in rows if row_key(row) not in digests or row.get("inputs") == digests[row_key(row)]]
    stale = sum(row["status"] in FINISHED for row in rows if row_key(row) in digests) - \
        sum(row["status"] in FINISHED for row in kept if row_key(row) in digests)
    return kept, stale


def append_run(handle, row: dict) -> None:
    """One run's line, on disk before the next run is told (a sweep killed now keeps it)."""
    handle.write(json.dumps(row, sort_keys=True) + "\n")
    handle.flush()
    os.fsync(handle.fileno())


def run_sweep(specs: Sequence[RunSpec], out: Path | str, workers: int | None = None,
              ray_address: str | None = None, use_ray: bool = False, log=None) -> dict:
    """Run what ``out`` does not hold yet, then write the summary of every spec; returns the summary."""
    from .sweep_report import write_summary

    log = log if log is not None else sys.stderr
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / RUNS_FILE
    digests = inputs_digests(specs)
    rows, stale = current_rows(read_runs(path), digests)
    finished = {row_key(row) for row in rows if row["status"] in FINISHED}
    todo = [spec for spec in specs if spec.key not in finished]
    if stale:
        print(f"sweep: {stale} runs in {path} were learned from other contents of their rig, figure or preset "
              f"(a file edited since): learning them again", file=log)
    print(f"sweep: {len(specs)} runs, {len(specs) - len(todo)} already in {path}, {len(todo)} to run", file=log)
    began = time.perf_counter()
    backend = None
    if todo:
        prepare_limits(todo)
        backend = RayBackend(ray_address, guarded_run) if use_ray else ForkedWorkers(workers or os.cpu_count() or 1, guarded_run)
    fresh: list[dict] = []
    with open(path, "a", encoding="utf-8") as handle:
        def sink(row: dict) -> None:
            row = row | {"inputs": digests[row_key(row)]}
            append_run(handle, row)
            rows.append(row)
            fresh.append(row)
            said = ("complete" if row.get("complete") else "not complete") if row["status"] == "ok" else row["status"]
            print(f"[{len(fresh)}/{len(todo)}] {'/'.join(map(str, row_key(row)))}: {said}, "
                  f"{row.get('steps', '-')} steps, {row.get('seconds', 0):.2f} s", file=log, flush=True)
        if backend is not None:
            drive(todo, backend, sink)
    timing = {"runs": len(fresh), "wall_seconds": round(time.perf_counter() - began, 3),
              "learning_seconds": round(sum(r.get("seconds", 0.0) for r in fresh), 3),
              "run_seconds": round(sum(r.get("run_seconds", 0.0) for r in fresh), 3),
              "workers": ("ray " + str(ray_address or "")).strip() if use_ray else (workers or os.cpu_count() or 1)}
    return write_summary(out, specs, rows, timing)


# -- the command ------------------------------------------------------------------------------------------
def command_sweep(args: argparse.Namespace) -> int:
    if not 1 <= args.workers <= 256:
        raise ArmatureRLError(f"--workers {args.workers}: allowed 1 to 256")
    address = args.ray if args.ray is not None else os.environ.get("RAY_ADDRESS") or None
    check_output_folder(args.out, "--out")
    specs = sweep_specs(names(args.rigs, "rigs"), names(args.figures, "figures"),
                        names(args.presets, "presets"), parse_seeds(args.seeds))
    summary = run_sweep(specs, args.out, args.workers, address, use_ray=address is not None)
    print(Path(summary["markdown_path"]).read_text(encoding="utf-8"), end="")
    failed = [g for g in summary["groups"] if g["failed"]]
    return 1 if failed else 0


def add_sweep_command(commands) -> None:
    """The ``sweep`` command of the engine's command line."""
    sweep = commands.add_parser("sweep", help="learn every rig x figure x preset x seed in parallel; "
                                "runs.jsonl and a summary with confidence intervals")
    sweep.add_argument("--rigs", default="arm4", help="rig presets or rig JSON files, comma separated (default arm4)")
    sweep.add_argument("--figures", default="all", help="figure presets, comma separated, or all (the thesis's "
                       "seven; default all)")
    sweep.add_argument("--presets", default="thesis,tuned", help="learning presets (names or JSON files), comma "
                       "separated (default thesis,tuned)")
    sweep.add_argument("--seeds", default="0-19", help="seeds: 0-19, 3 or 0,4,10-12 (default 0-19)")
    sweep.add_argument("--out", required=True, help="folder of runs.jsonl and the summary; a sweep started "
                       "again with the same folder runs only what it does not hold")
    sweep.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                       help=f"local worker processes (default the cores, {os.cpu_count() or 1})")
    sweep.add_argument("--ray", metavar="ADDRESS", help="run as Ray tasks on the cluster at ADDRESS (auto, "
                       "local, host:port; default $RAY_ADDRESS if set); needs ray")
    sweep.set_defaults(handler=command_sweep)
