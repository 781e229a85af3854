"""A job's figures in forked worker processes learn what one process learns (armature_rl/research/processes.py)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from armature_rl.drawing import figures
from armature_rl.research import processes
from armature_rl.common.errors import ArmatureRLError
from armature_rl.drawing.job import LearningJob
from armature_rl.drawing.tasks import Task
from armature_rl.core.params import load_params
from armature_rl.files.records import figure_record
from armature_rl.core.rig_file import load_rig
from armature_rl.core.world import GridWorld
from armature_rl.writing.text_job import TextOptions, WritingJob, plan_text

ROOT = Path(__file__).resolve().parents[2]
# What may differ between the two: the time taken, and the segments a figure took from another's in
# one process's cache (a worker has only its own figure's).
PER_RUN = ("seconds", "reused_segments")

pytestmark = pytest.mark.skipif(not processes.fork_available(), reason="worker processes need fork")


def without_per_run(value):
    if isinstance(value, dict):
        return {k: without_per_run(v) for k, v in value.items() if k not in PER_RUN}
    if isinstance(value, list):
        return [without_per_run(v) for v in value]
    return value


def alphabet_job(preset: str, names=figures.THESIS_FIGURES) -> tuple[GridWorld, LearningJob]:
    params = load_params(preset)
    world = GridWorld(load_rig("arm4", step=params.grid_step))
    return world, LearningJob(world, [Task(figures.load_figure(n)) for n in names], params, 0)


@pytest.mark.parametrize("preset,names", [("tuned", figures.THESIS_FIGURES), ("fine", ("vline", "quartercircle"))])
def test_workers_learn_the_records_of_one_process(preset, names):
    world, job = alphabet_job(preset, names)
    alone = [figure_record(r, world.rig) for r in job.run()]
    world, job = alphabet_job(preset, names)
    seen = []
    results = processes.run_in_processes(job, 2, progress=lambda j: seen.append((j.progress, list(j.started))))
    shared = [figure_record(r, world.rig) for r in results]
    assert [r["figure"]["name"] for r in shared] == list(names)  # in the job's order, whichever finished first
    assert without_per_run(shared) == without_per_run(alone)
    assert job.finished and job.results == results
    progress = [p for p, _ in seen]
    assert progress == sorted(progress) and progress[-1] == 1.0
    assert sorted(seen[-1][1]) == sorted(names)  # every figure reported once, as it finished
    # In one process a segment two figures share is learned once (the cache); in workers each figure
    # learns its own, and reuses only its own (a backtrack's segments learned before).
    alone_reused, shared_reused = ([r["metrics"]["reused_segments"] for r in records] for records in (alone, shared))
    assert all(w <= a for w, a in zip(shared_reused, alone_reused))
    if preset == "tuned":
        assert sum(shared_reused) < sum(alone_reused)


def keep_for(pieces: int):
    """A worker's ``keep``: take another piece until this process has run ``pieces`` (a count per fork)."""
    ran = [0]

    def keep() -> bool:
        ran[0] += 1
        return ran[0] < pieces
    return keep


@pytest.mark.parametrize("keep,processes_used", [(None, 5), (lambda: True, 2), (keep_for(2), 3)])
def test_a_free_worker_takes_the_next_piece_while_it_keeps_going(keep, processes_used):
    pool = processes.ForkedWorkers(2, lambda piece: (piece, os.getpid()), keep=keep)
    pending, done = list(range(5)), {}
    try:
        while pending or pool.running:
            while pending and pool.running < 2:
                piece = pending.pop(0)
                pool.submit(piece, piece)
            done.update((handle, result) for handle, result, _ in pool.wait(5))
    finally:
        pool.close()
    assert sorted(done) == list(range(5)) and all(done[k][0] == k for k in done)
    pids = {pid for _, pid in done.values()}
    assert len(pids) == processes_used and os.getpid() not in pids


@pytest.mark.skipif(not os.path.exists("/proc/self/statm"), reason="a worker's size is read from /proc")
def test_a_worker_past_its_memory_learns_no_more_figures_and_the_records_are_the_same(monkeypatch):
    """Under `WORKER_KEEP_BYTES` a free worker takes the next figure; past it (a bound of 0 here) every
    figure gets a fresh fork (no worker is ever waiting for work); the records are the same."""
    waiting = []
    submit = processes.ForkedWorkers.submit

    def counted(pool, argument, handle):
        waiting.append(len(pool._idle))  # workers free to take this figure
        return submit(pool, argument, handle)

    monkeypatch.setattr(processes.ForkedWorkers, "submit", counted)
    names = ("circle", "semicircle", "quartercircle")
    records, kept = {}, processes.WORKER_KEEP_BYTES
    for bound in (kept, 0):
        monkeypatch.setattr(processes, "WORKER_KEEP_BYTES", bound)
        waiting.clear()
        world, job = alphabet_job("tuned", names)
        records[bound] = [without_per_run(figure_record(r, world.rig)) for r in processes.run_in_processes(job, 2)]
        assert (max(waiting) > 0) == (bound > 0), (bound, waiting)  # the third figure: to a free worker or a fork
    assert records[0] == records[kept]


def test_a_figure_learned_after_another_in_the_same_worker_has_its_record_of_a_worker_of_its_own(monkeypatch):
    # Three figures of one arc: in one process the smaller ones take the circle's segments from the
    # cache; a worker that learned the circle first must not (the record would depend on the schedule).
    names = ("circle", "semicircle", "quartercircle")
    records, waiting = [], []
    submit = processes.ForkedWorkers.submit
    monkeypatch.setattr(processes.ForkedWorkers, "submit",
                        lambda pool, *args: waiting.append(len(pool._idle)) or submit(pool, *args))
    for workers in (2, 3):  # the third figure learned by a worker that learned one before / by its own
        world, job = alphabet_job("tuned", names)
        records.append([figure_record(r, world.rig) for r in processes.run_in_processes(job, workers)])
    if os.path.exists("/proc/self/statm"):
        assert waiting == [0, 0, 1, 0, 0, 0]  # with two workers the third figure went to a free one
    assert [without_per_run(r) for r in records[0]] == [without_per_run(r) for r in records[1]]
    assert ([r["metrics"]["reused_segments"] for r in records[0]]
            == [r["metrics"]["reused_segments"] for r in records[1]])


def test_one_worker_a_single_figure_and_a_text_run_in_this_process(monkeypatch):
    def no_fork(*args, **kwargs):
        raise AssertionError("forked")

    monkeypatch.setattr("concurrent.futures.ProcessPoolExecutor", no_fork)
    world, job = alphabet_job("tuned", ("vline", "hline"))
    assert [r.figure.name for r in processes.run_in_processes(job, 1)] == ["vline", "hline"]
    world, job = alphabet_job("tuned", ("vline",))
    assert len(processes.run_in_processes(job, 4)) == 1
    # The exact planner writes the text: which process runs a text is checked, not what it learns
    # (tuned's Q-learning took 6 s of this test for "I" alone).
    params = replace(load_params("tuned"), solver="planner")
    rig = load_rig("arm4", step=params.grid_step)
    text = WritingJob(GridWorld(rig), plan_text(rig, "I", TextOptions()), params, 0)
    assert processes.run_in_processes(text, 2)[0].layout.text == "I"  # strokes follow one another: one process


def command(*arguments: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "armature_rl", *arguments], capture_output=True, text=True,
                          timeout=120, cwd=str(cwd), env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})


def test_learn_workers_writes_the_alphabet_of_one_process(tmp_path):
    for workers in ("1", "2"):
        done = command("learn", "--alphabet", "--preset", "tuned", "--workers", workers,
                       "--out", f"w{workers}.json", cwd=tmp_path)
        assert done.returncode == 0, done.stderr
        assert "learned 7 figure(s)" in done.stderr
    one, two = (json.loads((tmp_path / f"w{w}.json").read_text()) for w in "12")
    assert without_per_run(one) == without_per_run(two)


@pytest.mark.parametrize("value", ["0", "many", "65"])
def test_a_bad_worker_count_is_one_line(tmp_path, value):
    done = command("learn", "--alphabet", "--workers", value, cwd=tmp_path)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "--workers" in lines[0] and "Traceback" not in done.stderr


def test_a_worker_that_dies_is_a_clear_error_and_the_others_are_stopped(monkeypatch):
    world, job = alphabet_job("tuned", ("vline", "hline", "circle"))
    monkeypatch.setattr(LearningJob, "only", lambda self, index: os._exit(3))  # in the forked worker
    with pytest.raises(ArmatureRLError, match=r"ended without its result \(worker exited with code 3\).*--workers 1"):
        processes.run_in_processes(job, 2)


def test_a_worker_that_dies_on_its_second_figure_is_the_same_clear_error(monkeypatch):
    world, job = alphabet_job("tuned", ("vline", "hline", "circle"))
    last = min(range(3), key=lambda i: job.figure_segments[i])  # the fewest segments: started last, by a free worker
    only = LearningJob.only
    monkeypatch.setattr(LearningJob, "only", lambda self, index: os._exit(4) if index == last else only(self, index))
    with pytest.raises(ArmatureRLError, match=rf"{job.figure_names[last]!r} ended without its result "
                                              r"\(worker exited with code 4\)"):
        processes.run_in_processes(job, 2)


def test_an_interrupt_stops_the_workers_at_once(tmp_path):
    # Ctrl-C reaches the whole process group: the parent says so in one line, and no worker is left.
    # As from a terminal: a shell without job control starts its background jobs with Ctrl-C ignored,
    # which a child would inherit (and then never see it), so the learner starts with the default.
    process = subprocess.Popen([sys.executable, "-m", "armature_rl", "learn", "--alphabet", "--workers", "2",
                                "--out", "a.json"], cwd=str(tmp_path), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, start_new_session=True, env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
                               preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 60
    while "learning" not in (line := process.stderr.readline()) and time.monotonic() < deadline:
        pass
    os.killpg(process.pid, signal.SIGINT)
    _, rest = process.communicate(timeout=60)
    assert process.returncode == 130
    assert rest.strip().splitlines()[-1] == "armature_rl: interrupted" and "Traceback" not in rest
    assert not (tmp_path / "a.json").exists()
    with pytest.raises(ProcessLookupError):  # the group is empty: every worker ended with the parent
        for _ in range(50):
            os.killpg(process.pid, 0)
            time.sleep(0.1)
