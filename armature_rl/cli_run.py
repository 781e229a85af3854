"""Running a learning job for the command line: progress on the terminal, the output files checked
before any work, JSON written to a file or standard output, and the exit code of the records.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Sequence, TextIO

from .common.errors import ArmatureRLError
from .drawing import job as learning_jobs
from .drawing.job import LearningJob
from .drawing.tasks import Task
from .core.params import LearningParams
from .research.processes import run_in_processes
from .files.records import FigureRecord, figure_record
from .common.safe_io import check_output_path, write_text_safely
from .core.world import GridWorld
from .cli_options import EXIT_FAILED, EXIT_OK, UsageError, flag


class TerminalProgress:
    """A one-line progress display on a terminal, a line per figure in a log."""

    def __init__(self, stream: TextIO | None = None):
        self.stream = stream if stream is not None else sys.stderr  # looked up now, not at import
        self.tty = self.stream.isatty()
        self.told = 0  # figures a log has had its line for
        self.announced = False

    def __call__(self, job: LearningJob) -> None:
        if self.tty:
            bar = "#" * int(job.progress * 30)
            self.stream.write(f"\rlearning {job.current_figure:<14} [{bar:<30}] {job.progress:4.0%}")
            if job.finished:
                self.stream.write("\n")
        else:  # every figure begun since the last call (a quick one may start and end between two)
            for name in job.started[self.told:]:
                self.stream.write(f"learning {name} ({job.progress:.0%})\n")
            self.told = len(job.started)
            if job.finished:
                self.stream.write(f"learned {len(job.results)} figure(s)\n")
        remaining = job.remaining_seconds()
        if remaining is not None and remaining > learning_jobs.LONG_RUN_SECONDS and not self.announced:
            # Once, measured on the work done so far: how many steps an episode takes depends on
            # what the learner finds, so a guess before the run could be off many times over.
            self.stream.write(("\n" if self.tty else "") + f"note: about {remaining:.0f} s left\n")
            self.announced = True
        self.stream.flush()


def run_learning(world: GridWorld, tasks: Sequence[Task], params: LearningParams, seed: int,
                 quiet: bool = False, workers: int = 1) -> tuple[list[dict], list]:
    """Learn the tasks with terminal progress: (records, FigureResults) in task order; what the run
    may hold in memory goes to stderr first.  ``workers`` above 1: the figures in that many forked
    processes at once (`processes`; the engine's own command line only, never inside Blender)."""
    job = LearningJob(world, tasks, params, seed)
    print(job.memory_note(), file=sys.stderr, flush=True)
    results = run_in_processes(job, workers, None if quiet else TerminalProgress())
    return [figure_record(result, world.rig) for result in results], results


def _identity(path: str) -> tuple:
    """What makes two spellings of a file the same file: its absolute path with links in the
    folders resolved and, for an existing file, its device and inode (a hard link)."""
    resolved = Path(path).expanduser().absolute()
    try:
        resolved = resolved.parent.resolve() / resolved.name
        info = os.stat(resolved)
        return (str(resolved), (info.st_dev, info.st_ino))
    except (OSError, RuntimeError, ValueError):
        return (str(resolved), None)


def check_outputs(args: argparse.Namespace, outputs: Sequence[str], stdout: Sequence[str] = (),
                  inputs: Sequence[str] = ()) -> None:
    """Refuse, before any work, an output that could not be written: each named by its option
    (dest names) is checked by `safe_io.check_output_path`; ``-`` is standard output for the
    options in ``stdout`` only, and for one of them; no file is named by two outputs, or by an
    output and one of the ``inputs`` (however spelled: relative or absolute, through a link)."""
    given = [(dest, getattr(args, dest, None)) for dest in outputs]
    given = [(dest, value) for dest, value in given if value is not None]
    streams = [dest for dest, value in given if value == "-"]
    for dest in streams:
        if dest not in stdout:
            raise UsageError(f"{flag(dest)} writes a file: name one ('-', standard output, is for "
                             f"{' or '.join(flag(d) for d in stdout) or 'no option here'})")
    if len(streams) > 1:
        raise UsageError(f"{' and '.join(flag(d) for d in streams)} both write to standard output: give one a file")
    files = [(dest, value) for dest, value in given if value != "-"]
    for dest, value in files:
        try:
            check_output_path(value, args.force)
        except ArmatureRLError as error:
            raise UsageError(str(error)) from None
    seen: dict = {}
    for dest in inputs:
        value = getattr(args, dest, None)
        for path in value if isinstance(value, list) else [value] if value is not None else []:
            for key in _identity(path):
                if key is not None:
                    seen.setdefault(key, (dest, "input"))
    for dest, value in files:
        for key in _identity(value):
            if key is None:
                continue
            if key in seen:
                other, role = seen[key]
                if role == "input":
                    raise UsageError(f"{flag(dest)} {value} is the file {flag(other)} reads: "
                                     f"writing it would replace the input")
                raise UsageError(f"{flag(other)} and {flag(dest)} name the same file {value}")
            seen[key] = (dest, "output")


def emit_json(text: str, target: str | None, force: bool) -> None:
    """JSON text to a file or ``-`` (records and alphabets made by `record_text` and
    `alphabet_text`, which read them back first as their loader does)."""
    if target is None:
        return
    if target == "-":
        sys.stdout.write(text)
    else:
        write_text_safely(target, text, force)


def finish(records: Sequence[dict]) -> int:
    incomplete = [r for r in map(FigureRecord, records) if not r.complete]
    if incomplete:
        print(f"not completed: {', '.join(r.name for r in incomplete)} (segments not reached are marked in the "
              f"output)", file=sys.stderr)
        for record in incomplete:
            if record.metrics.get("corridor_note"):
                print(f"  {record.name}: {record.metrics['corridor_note']}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK
