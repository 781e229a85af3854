"""The experiment sweep (armature_rl/research/sweep.py, sweep_report.py): real worker processes and a real
local Ray cluster on tiny sweeps, killed workers, a killed sweep, and resuming."""

import importlib.util
import json
import os
import signal
import socket
import subprocess
import sys
import time
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import pytest

from armature_rl.cli import main, make_parser
from armature_rl.common.errors import ArmatureRLError
from armature_rl.drawing.figures import load_figure
from armature_rl.drawing.job import learn_figure
from armature_rl.core.params import load_params
from armature_rl.core.rig_file import load_rig
from armature_rl.research.sweep import (RunSpec, add_sweep_command, append_run, execute_run, parse_seeds, read_runs,
                                       run_sweep, sweep_specs)
from armature_rl.research.sweep_report import wilson_interval
from armature_rl.core.world import GridWorld

ROOT = Path(__file__).resolve().parents[2]


def sweep_process(*argv, **kwargs):
    return subprocess.Popen([sys.executable, "-m", "armature_rl", "sweep", *map(str, argv)], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kwargs)


def lines(out: Path) -> list[dict]:
    return [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines()]


def engine_actions(figure: str, preset: str, seed: int) -> str:
    params = load_params(preset)
    return learn_figure(GridWorld(load_rig("arm4", step=params.grid_step)), load_figure(figure), params, seed).actions


def test_wilson_interval_matches_the_formula_at_the_edges_and_the_middle():
    assert wilson_interval(0, 20) == pytest.approx((0.0, 0.16113), abs=1e-5)
    assert wilson_interval(20, 20) == pytest.approx((0.83887, 1.0), abs=1e-5)
    assert wilson_interval(10, 20) == pytest.approx((0.29929, 0.70071), abs=1e-5)
    assert wilson_interval(0, 0) == (0.0, 1.0)


def test_seeds_and_specs():
    assert parse_seeds("0-3,2,7") == [0, 1, 2, 3, 7]
    assert parse_seeds("4-4") == [4]
    with pytest.raises(ArmatureRLError, match="runs backwards"):
        parse_seeds("5-4")
    specs = sweep_specs(["arm4"], ["all"], ["thesis", "tuned"], [0, 1])
    assert len(specs) == 7 * 2 * 2 and len({s.key for s in specs}) == len(specs)


def test_a_line_cut_short_is_dropped_and_the_next_run_starts_a_line_of_its_own(tmp_path):
    """A sweep killed while writing its line: that line goes, the finished ones stay whole, and the next
    run appended is a line of its own (read back with them)."""
    path = tmp_path / "runs.jsonl"
    whole = ['{"figure": "vline", "seed": 0, "status": "ok"}\n', '{"figure": "vline", "seed": 1, "status": "error"}\n']
    path.write_text("".join(whole) + '{"figure": "vline", "se')
    assert [r["seed"] for r in read_runs(path)] == [0, 1]
    assert path.read_text() == "".join(whole)
    with open(path, "a", encoding="utf-8") as handle:
        append_run(handle, {"figure": "vline", "seed": 2, "status": "ok"})
    assert [r["seed"] for r in read_runs(path)] == [0, 1, 2]
    path.write_text(whole[0] + '{"figure": "vline"}\n')
    with pytest.raises(ArmatureRLError, match="line 2 is not a run"):
        read_runs(path)


def test_a_runs_line_gives_its_steps_over_the_optimum():
    """The learned string's length over the planner's optimum, as `learn` scores it (hline on the thesis's
    preset, seed 0: not the optimum's length, so the ratio is not 1 either way round)."""
    row = execute_run(RunSpec("arm4", "hline", "thesis", 0))
    assert row["status"] == "ok" and row["steps"] == len(row["actions"]) and row["steps"] != row["optimal_steps"]
    assert row["steps_over_optimum"] == pytest.approx(row["steps"] / row["optimal_steps"], abs=1e-6)


def test_the_longest_runs_are_started_first():
    """The fine grid's runs before the coarse ones, and within a preset the figures of more vertices
    first, so the last runs to start are short and the workers end together."""
    specs = sweep_specs(["arm4"], ["vline", "circle"], ["thesis", "fine"], [0, 1])
    assert [s.preset for s in specs] == ["fine"] * 4 + ["thesis"] * 4
    assert [s.figure for s in specs[:4]] == ["circle", "circle", "vline", "vline"]
    assert len(load_figure("circle").points) > len(load_figure("vline").points)


@pytest.mark.parametrize("argv,said", [
    (["--seeds", "5-2"], "runs backwards"),
    (["--seeds", "x"], "not a seed"),
    (["--figures", "zigzag"], "unknown figure"),
    (["--rigs", "arm2"], "no board"),
    (["--presets", "nosuch"], "unknown learning preset"),
    (["--workers", "0"], "--workers 0"),
    (["--figures", "circle,vline,circle"], "--figures: circle is named more than once"),
    (["--presets", "thesis,thesis"], "--presets: thesis is named more than once"),
])
def test_mistakes_are_one_line_and_exit_2(tmp_path, capsys, argv, said):
    code = main(["sweep", "--out", str(tmp_path / "out"), *argv], parser=make_parser(extend=add_sweep_command))
    err = capsys.readouterr().err
    assert code == 2 and said in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("out,said", [
    ("", "--out is an empty name: name a folder"),
    ("{tmp}/a_file", "--out names a file, not a folder"),
    ("{tmp}/a_file/runs", "a_file is a file, not a folder"),
    ("{unwritable}/runs", "is not writable"),
])
def test_an_output_folder_that_cannot_be_written_is_refused_first(tmp_path, capsys, monkeypatch, unwritable_folder,
                                                                  out, said):
    """Before any run, one line (issue 36, 14: raw errno text, and '' wrote into the current folder)."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "a_file").write_text("")
    out = out.format(tmp=tmp_path, unwritable=unwritable_folder)
    code = main(["sweep", "--out", out, "--figures", "vline", "--seeds", "0"],
                parser=make_parser(extend=add_sweep_command))
    err = capsys.readouterr().err
    assert code == 2 and said in err and len(err.strip().splitlines()) == 1, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file", "read-only"]


def test_a_sweep_in_processes_writes_the_engines_results_and_resuming_reruns_nothing(tmp_path):
    out = tmp_path / "results"
    args = ["--figures", "vline,quartercircle", "--presets", "thesis,tuned", "--seeds", "0-1", "--workers", "2",
            "--out", out]
    done = sweep_process(*args)
    stdout, stderr = done.communicate(timeout=300)
    assert done.returncode == 0, stderr
    rows = lines(out)
    assert len(rows) == 8 and {(r["figure"], r["preset"], r["seed"]) for r in rows} == \
        {(f, p, s) for f in ("vline", "quartercircle") for p in ("thesis", "tuned") for s in (0, 1)}
    for row in rows:  # the engine's own learning, in a worker
        assert row["status"] == "ok" and row["attempts"] == 1
        assert row["actions"] == engine_actions(row["figure"], row["preset"], row["seed"])
        assert row["steps"] == len(row["actions"]) and row["peak_memory_mib"] > 10
    summary = (out / "summary.md").read_text()
    assert "| arm4 | vline | thesis | 2 | 2 | 100% [34%, 100%] | 18 / 18 | 8 |" in summary  # the thesis's 8 steps
    assert summary in stdout
    ElementTree.fromstring((out / "summary.svg").read_text())
    before = (out / "runs.jsonl").read_bytes()
    again = sweep_process(*args)
    _, stderr = again.communicate(timeout=120)
    assert again.returncode == 0 and "8 already in" in stderr and "0 to run" in stderr
    assert (out / "runs.jsonl").read_bytes() == before


def children(pid: int) -> list[int]:
    try:
        return [int(p) for p in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    except OSError:
        return []


def kill_workers(process, count: int) -> list[int]:
    """SIGKILL the sweep's first ``count`` worker processes, each as soon as it is seen."""
    killed = []
    deadline = time.monotonic() + 120
    while len(killed) < count and time.monotonic() < deadline and process.poll() is None:
        for child in children(process.pid):
            if child not in killed:
                os.kill(child, signal.SIGKILL)
                killed.append(child)
        time.sleep(0.005)
    return killed


@pytest.mark.skipif(not Path(f"/proc/{os.getpid()}/task/{os.getpid()}/children").exists(),
                    reason="needs Linux's /proc children list to find the workers")
def test_killed_workers_are_retried_once_then_reported_and_a_killed_sweep_resumes(tmp_path):
    out = tmp_path / "results"
    args = ["--figures", "circle,vline", "--presets", "thesis", "--seeds", "0", "--workers", "1", "--out", out]
    process = sweep_process(*args)
    assert len(kill_workers(process, 2)) == 2  # the circle (longest first), then its one retry
    _, stderr = process.communicate(timeout=300)
    assert process.returncode == 1, stderr
    assert "worker exited with signal 9; starting it again" in stderr
    rows = {r["figure"]: r for r in lines(out)}
    assert rows["circle"]["status"] == "failed" and rows["circle"]["attempts"] == 2
    assert "signal 9" in rows["circle"]["error"]
    assert rows["vline"]["status"] == "ok"
    # Started again: only the failed run; a worker killed once is retried and its run kept.
    process = sweep_process(*args)
    assert len(kill_workers(process, 1)) == 1
    _, stderr = process.communicate(timeout=300)
    assert process.returncode == 0 and "1 already in" in stderr and "1 to run" in stderr
    latest = lines(out)[-1]
    assert latest["figure"] == "circle" and latest["status"] == "ok" and latest["attempts"] == 2
    assert latest["actions"] == engine_actions("circle", "thesis", 0)


def gone(pid: int) -> bool:
    """Whether a process has ended (an orphan's zombie, not yet reaped by pid 1, has ended too)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] == "Z"
    except OSError:
        return True


@pytest.mark.skipif(not Path(f"/proc/{os.getpid()}/task/{os.getpid()}/children").exists(),
                    reason="needs Linux's /proc children list to find the workers")
def test_a_sweep_killed_midway_keeps_what_finished_ends_its_workers_and_resumes_without_repeating(tmp_path):
    """Killed at a known point, not after a guessed time: one worker is on a run that takes minutes (a
    million episodes a segment; the longest first), the other has finished the short run."""
    endless = tmp_path / "endless.json"
    endless.write_text(json.dumps(load_params("thesis").to_dict() | {"name": "endless", "episodes": 1_000_000}))
    out = tmp_path / "results"
    process = sweep_process("--figures", "vline", "--presets", f"{endless},thesis", "--seeds", "0", "--workers", "2",
                            "--out", out)
    runs = out / "runs.jsonl"
    deadline = time.monotonic() + 240  # a hang guard, not a measure: the short run takes a second
    while (not runs.exists() or not runs.read_text()) and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.05)
    workers = children(process.pid)
    process.kill()  # SIGKILL: no chance to tidy up
    try:
        process.communicate(timeout=60)  # a worker left running would hold the pipes open
        assert workers  # the endless run's worker was running: it ends with the sweep
        deadline = time.monotonic() + 60
        while not all(gone(pid) for pid in workers) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert all(gone(pid) for pid in workers)
    finally:  # never leave a million episodes learning on after a failure
        for pid in workers:
            if not gone(pid):
                os.kill(pid, signal.SIGKILL)
    kept = lines(out)
    assert [(r["figure"], r["preset"], r["seed"], r["status"]) for r in kept] == [("vline", "thesis", 0, "ok")]
    process = sweep_process("--figures", "vline,quartercircle", "--presets", "thesis", "--seeds", "0-1",
                            "--workers", "2", "--out", out)
    _, stderr = process.communicate(timeout=300)
    assert process.returncode == 0 and "4 runs, 1 already in" in stderr and "3 to run" in stderr
    rows = lines(out)
    assert rows[:1] == kept and len(rows) == 4 == len({(r["figure"], r["seed"]) for r in rows})


def test_resuming_after_a_preset_file_is_edited_learns_its_runs_again(tmp_path, capsys):
    preset = tmp_path / "mine.json"
    preset.write_text(json.dumps(load_params("thesis").to_dict() | {"name": "mine"}))
    specs = sweep_specs(["arm4"], ["vline"], [str(preset)], [0, 1])
    run_sweep(specs, tmp_path / "out", workers=1)
    first = lines(tmp_path / "out")
    assert [r["actions"] for r in first] == [engine_actions("vline", "thesis", s) for s in (0, 1)]
    run_sweep(specs, tmp_path / "out", workers=1)  # the same contents: nothing to run
    assert "2 already in" in capsys.readouterr().err and len(lines(tmp_path / "out")) == 2
    preset.write_text(json.dumps(load_params("thesis").to_dict() | {"name": "mine", "gamma": 0.9}))
    summary = run_sweep(specs, tmp_path / "out", workers=1)
    said = capsys.readouterr().err
    assert "2 runs in" in said and "other contents" in said and "0 already in" in said and "2 to run" in said
    rows = lines(tmp_path / "out")
    assert rows[:2] == first and len(rows) == 4  # the old lines stay in the file
    assert rows[2]["inputs"] != first[0]["inputs"] and rows[2]["inputs"] == rows[3]["inputs"]
    params = load_params("thesis").to_dict() | {"gamma": 0.9}
    from armature_rl.core.params import LearningParams
    edited = LearningParams.from_dict(params)
    expected = [learn_figure(GridWorld(load_rig("arm4")), load_figure("vline"), edited, s).actions for s in (0, 1)]
    assert sorted(r["actions"] for r in rows[2:]) == sorted(expected)
    assert sum(g["runs"] for g in summary["groups"]) == 2  # the summary counts the new lines only


@pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="needs ray (the Makefile installs it)")
def test_a_ray_address_where_nothing_listens_is_refused_naming_it(tmp_path):
    with socket.socket() as probe:  # a port of this machine where nothing listens once it is closed
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    process = sweep_process("--figures", "vline", "--presets", "thesis", "--seeds", "0", "--out", tmp_path / "out",
                            "--ray", f"127.0.0.1:{port}")
    _, stderr = process.communicate(timeout=120)  # a hang guard: the sweep gives up after CONNECT_SECONDS
    ours = [line for line in stderr.splitlines() if line.startswith("armature_rl:")]  # among Ray's own warnings
    assert process.returncode == 2 and len(ours) == 1, stderr
    assert f"--ray 127.0.0.1:{port}: no Ray cluster answered" in ours[0] and "ray start --head" in ours[0]
    assert "Traceback" not in stderr and not (tmp_path / "out" / "runs.jsonl").exists()


def test_a_sweep_on_a_local_ray_cluster_gives_the_processes_results(tmp_path):
    ray = pytest.importorskip("ray")  # the Makefile installs it; a checkout without it skips only this
    specs = [RunSpec("arm4", "quartercircle", "tuned", 0), RunSpec("arm4", "vline", "thesis", 1),
             RunSpec("arm4", "sline", "tuned", 2)]
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        summary = run_sweep(specs, tmp_path / "ray", use_ray=True)
    finally:
        ray.shutdown()
    run_sweep(specs, tmp_path / "local", workers=2)
    by_ray, local = (sorted(lines(tmp_path / name), key=lambda r: r["figure"]) for name in ("ray", "local"))
    assert [r["actions"] for r in by_ray] == [r["actions"] for r in local]
    assert all(r["status"] == "ok" and r["worker"] != local[0]["worker"] for r in by_ray)
    assert summary["timing"]["workers"] == "ray" and sum(g["runs"] for g in summary["groups"]) == 3


def test_without_ray_the_message_says_how_to_get_it(tmp_path):
    code = ("import sys; sys.modules['ray'] = None\n"
            "from armature_rl.cli import main, make_parser\nfrom armature_rl.research.sweep import add_sweep_command\n"
            f"sys.exit(main(['sweep', '--figures', 'vline', '--seeds', '0', '--ray', 'auto', '--out', "
            f"{str(tmp_path / 'out')!r}], parser=make_parser(extend=add_sweep_command)))\n")
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and "pip install" in done.stderr and "Traceback" not in done.stderr


@pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="needs ray (the Makefile installs it)")
def test_ray_local_from_the_command_line_starts_a_cluster_and_runs(tmp_path):
    """``--ray local`` starts its cluster from the main thread (a cluster started from the thread that
    bounds a connection's wait died with it: Ray's processes go with the thread that started them)."""
    process = sweep_process("--figures", "vline", "--presets", "thesis", "--seeds", "0", "--out", tmp_path / "out",
                            "--ray", "local")
    _, stderr = process.communicate(timeout=300)
    assert process.returncode == 0, stderr
    (row,) = lines(tmp_path / "out")
    assert row["status"] == "ok" and row["actions"] == engine_actions("vline", "thesis", 0)
    assert row["start_memory_mib"] < row["peak_memory_mib"]
