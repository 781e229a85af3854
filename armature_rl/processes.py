"""A job's figures learned at once in forked worker processes: the engine command line's ``--workers``.

A figure's strings depend only on its own inputs: every segment draws from a generator of the seed,
its start, its goal and its attempt (`segments.attempt_rng`), and what one figure learns never steers
another.  So a worker that learns one figure of a `LearningJob` (`LearningJob.only`) gets the strings
the whole job gets in one process, and the figures of an alphabet share the machine's cores.  What
differs: a worker cannot take a segment another figure learned from the job's cache (a record's
``reused_segments`` then counts only its own), and each worker holds its own copy of what it learns.

Fork only (Linux, macOS): the workers inherit the job, already checked and with its grid limits
found, instead of receiving it pickled.  Blender never runs this: forking Blender's process (its
threads, its GPU context) is not safe, so the panel and ``blender --command`` learn in one process.
"""

from __future__ import annotations

import argparse
import os
import time
from typing import Callable

from .job import FigureResult, LearningJob

# The job the workers learn from: set in the parent just before they fork, read by `_learn_one`.
_JOB: LearningJob | None = None


def default_workers() -> int:
    """The cores this process may use (at most as many workers as figures are ever started)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # no affinity on macOS
        return max(1, os.cpu_count() or 1)


def add_workers_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--workers", type=_worker_count, default=default_workers(),
                        help=f"worker processes learning figures at once, each one figure at a time "
                             f"(default: this machine's cores, {default_workers()}); 1 learns in this process")


def _worker_count(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number of processes, got {text!r:.40}") from None
    if not 1 <= value <= 64:
        raise argparse.ArgumentTypeError(f"must be from 1 to 64, got {value}")
    return value


def fork_available() -> bool:
    import multiprocessing  # here: it brings in socket, which the engine's modules never import

    return "fork" in multiprocessing.get_all_start_methods()


def run_in_processes(job: LearningJob, workers: int, progress: Callable[[LearningJob], None] | None = None,
                     every: float = 0.25) -> list[FigureResult]:
    """`LearningJob.run` with the figures learned by up to ``workers`` forked processes at once, the
    longest first (by vertices); the results in the job's order, ``progress`` called as `run` calls it
    (the share of segments of the figures finished).  One worker, one figure or no fork: `run` itself."""
    figures = len(job.figure_names)
    workers = min(int(workers), figures)
    # A text's strokes follow one another (each starts where the last ended): a `WritingJob` is one process's.
    if workers <= 1 or type(job) is not LearningJob or not fork_available():
        return job.run(progress, every)
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    global _JOB
    _JOB = job
    job.begin()
    results: dict[int, FigureResult] = {}
    try:
        with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("fork")) as pool:
            pending = {pool.submit(_learn_one, index): index
                       for index in sorted(range(figures), key=lambda i: -job.figure_segments[i])}
            job.current_figure = ", ".join(job.figure_names[i] for i in list(pending.values())[:workers])
            while pending:
                done, _ = wait(pending, timeout=every, return_when=FIRST_COMPLETED)
                for future in done:
                    index = pending.pop(future)
                    results[index] = future.result()
                    job.figure_done(index)
                if progress is not None and pending:
                    progress(job)
    finally:
        _JOB = None
    return job.finished_with([results[index] for index in range(figures)], progress)


def _learn_one(index: int) -> FigureResult:
    return _JOB.only(index).run()[0]
