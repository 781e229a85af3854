"""A job's figures learned at once in forked worker processes: the engine command line's ``--workers``.

A figure's strings depend only on its own inputs: every segment draws from a generator of the seed,
its start, its goal and its attempt (`segments.attempt_rng`), and what one figure learns never steers
another.  So a worker that learns one figure of a `LearningJob` (`LearningJob.only`) gets the strings
the whole job gets in one process, and the figures of an alphabet share the machine's cores.  A worker
learns one figure after another (the next longest when it is free), keeping its world's blocks of
states entered, until it holds `WORKER_KEEP_BYTES` (then its next figure gets a fresh fork).  What
differs: a figure does not take a segment another figure learned from the job's cache (a record's
``reused_segments`` then counts only its own), and each worker holds its own copy of what it learns.

Fork only (Linux, macOS): the workers inherit the job, already checked and with its grid limits
found, instead of receiving it pickled.  Blender never runs this: forking Blender's process (its
threads, its GPU context) is not safe, so the panel and ``blender --command`` learn in one process.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import threading
import time
from typing import Callable

from ..common.errors import ArmatureRLError
from ..drawing.job import LearningJob
from ..drawing.tasks import FigureResult

# A worker holding more than this (resident) ends after its figure instead of learning the next one.
WORKER_KEEP_BYTES = 512 * 2**20
PARENT_CHECK_SECONDS = 0.5  # how often a worker looks whether its parent is still there (`_end_with`)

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


class ForkedWorkers:
    """Forked processes, at most ``workers`` at once, each calling ``run(argument)`` and sending back what
    it returns: the sweep's local backend and `run_in_processes`' pool.

    By default a process per piece of work, so a dead one loses only its piece (the sweep's trials).
    With ``keep`` a process that finished takes the next piece while ``keep()`` (asked in it after each
    piece) says so, keeping what its earlier pieces left in memory (a job's world: the blocks of states
    entered, their hands and rewards), so the figures after a worker's first do not enter them again."""

    def __init__(self, workers: int, run: Callable, keep: Callable[[], bool] | None = None):
        # Imported here: multiprocessing brings in socket, which the engine's modules never import
        # (tests/engine/test_package.py); only work in processes needs it.
        import multiprocessing.connection

        self.capacity = workers
        self._run = run
        self._keep = keep
        self._wait = multiprocessing.connection.wait
        self._context = multiprocessing.get_context("fork")
        self._running: dict = {}  # a worker's end of its pipe -> (process, handle)
        self._idle: list = []  # with keep: (pipe, process) of the workers waiting for a piece

    def submit(self, argument: object, handle: object) -> None:
        with interrupts_held():
            if self._idle:
                pipe, process = self._idle.pop()
                pipe.send(argument)
            else:
                pipe, child_end = self._context.Pipe(duplex=self._keep is not None)
                process = self._context.Process(target=_child, daemon=True,
                                                args=(self._run, argument, child_end, self._keep, os.getpid()))
                process.start()
                child_end.close()
            self._running[pipe] = (process, handle)

    @property
    def running(self) -> int:
        return len(self._running)

    def wait(self, timeout: float | None = None) -> list[tuple[object, object | None, str]]:
        """The pieces that ended (none after ``timeout`` seconds): (handle, result, ""), or (handle, None,
        why) for a worker that died."""
        ended = []
        ready = self._wait(list(self._running), timeout)  # an interrupt is taken here, while nothing is half done
        with interrupts_held():
            for pipe in ready:
                process, handle = self._running.pop(pipe)
                try:
                    result, going = pipe.recv()
                except (EOFError, OSError):
                    result = going = None
                if result is not None and going:
                    self._idle.append((pipe, process))
                    ended.append((handle, result, ""))
                    continue
                pipe.close()
                process.join()
                code = process.exitcode
                died = f"worker exited with {'signal ' + str(-code) if code and code < 0 else 'code ' + str(code)}"
                ended.append((handle, result, "" if result is not None else died))
        return ended

    def close(self) -> None:
        """Stop the workers still running or waiting (an interrupted run does not wait for them)."""
        with interrupts_held():
            started = [process for process, _ in self._running.values()] + [process for _, process in self._idle]
            started = [process for process in started if process.pid is not None]
            for process in started:
                process.kill()
            for process in started:
                process.join()
            for pipe in list(self._running) + [pipe for pipe, _ in self._idle]:
                pipe.close()
            self._running.clear()
            self._idle.clear()


@contextlib.contextmanager
def interrupts_held():
    """Ctrl-C held back (blocked, delivered when the block ends) while a worker is forked and recorded,
    or its end is taken: an interrupt in the middle left a worker the parent did not know of, running
    on, or a forked child that had not yet ignored it printing a traceback (about 1 run in 200)."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def _end_with(parent: int) -> None:
    """End this worker as soon as ``parent`` (the process that forked it) is gone: a sweep or a learn
    killed (SIGKILL gives it no chance to stop its workers) left them learning on to their runs' end.
    A daemon thread looks every `PARENT_CHECK_SECONDS`: an orphan's parent becomes another process."""
    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_CHECK_SECONDS)
        os._exit(1)

    threading.Thread(target=watch, name="end-with-parent", daemon=True).start()


def _child(run: Callable, argument: object, pipe, keep: Callable[[], bool] | None, parent: int) -> None:
    _end_with(parent)
    # Ctrl-C reaches the terminal's whole process group: the parent stops the workers (`close`), so a
    # worker does not die of it half way through sending, nor print a traceback of its own.  It is
    # forked with the signal blocked (`interrupts_held`): ignored first, then unblocked, one that came
    # in between is dropped.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    while True:
        result = run(argument)
        going = keep is not None and keep()
        pipe.send((result, going))
        if not going:
            break
        try:
            argument = pipe.recv()
        except EOFError:  # the parent closed the pipe: no more work
            break
    pipe.close()


def run_in_processes(job: LearningJob, workers: int, progress: Callable[[LearningJob], None] | None = None,
                     every: float = 0.25) -> list[FigureResult]:
    """`LearningJob.run` with the figures learned by up to ``workers`` forked processes at once, the
    longest first (by segments); the results in the job's order, ``progress`` called as `run` calls it
    (the share of segments of the figures finished).  One worker, one figure, a text or no fork: `run`."""
    figures = len(job.figure_names)
    workers = min(int(workers), figures)
    # A text's strokes follow one another (each starts where the last ended): a `WritingJob` is one process's.
    if workers <= 1 or type(job) is not LearningJob or not fork_available():
        return job.run(progress, every)
    global _JOB
    _JOB = job
    job.begin()
    pending = sorted(range(figures), key=lambda i: -job.figure_segments[i])
    results: dict[int, FigureResult] = {}
    pool = ForkedWorkers(workers, _learn_one, keep=_small_enough)
    try:
        while pending or pool.running:
            while pending and pool.running < workers:
                index = pending.pop(0)
                pool.submit(index, index)
            job.current_figure = ", ".join(job.figure_names[i] for i in range(figures)
                                           if i not in results and i not in pending)
            for index, result, why in pool.wait(every):
                if result is None:
                    raise ArmatureRLError(f"the worker process learning {job.figure_names[index]!r} ended without "
                                          f"its result ({why}): run again with --workers 1 to learn in one process")
                results[index] = result
                job.figure_done(index)
            if progress is not None and (pending or pool.running):
                progress(job)
    finally:
        pool.close()
        _JOB = None
    return job.finished_with([results[index] for index in range(figures)], progress)


def _small_enough() -> bool:
    """Whether a worker takes another figure: while it holds at most `WORKER_KEEP_BYTES` (Linux's
    /proc/self/statm; elsewhere never).  A world's blocks of a 7-joint arm grow by hundreds of MiB a
    figure: a worker past that ends, and its next figure starts in a fresh fork of the parent."""
    try:
        with open("/proc/self/statm") as statm:
            resident = int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return False
    return resident <= WORKER_KEEP_BYTES


def _learn_one(index: int) -> FigureResult:
    job = _JOB.only(index)
    # The cache as it was at the fork, for every figure of a worker: a figure takes none of the segments
    # its worker learned for another, so its record is the same whichever worker learns it, and after
    # whichever figures (the world's blocks, hands and rewards are kept: they change no result).
    job.cache = dict(_JOB.cache)
    return job.run()[0]
