"""The batch command's outputs checked together before any work (issue 14): one file named by
two options however spelled, an input named as an output, standard output where a file is
needed, and a figure named twice; each one line, exit code 2, nothing written."""

from __future__ import annotations

import importlib

import bpy
import pytest


@pytest.fixture
def batch(ext):
    return importlib.import_module(ext.module + ".batch")


@pytest.fixture
def alphabet(ext, records, tmp_path):
    return ext.engine.records.save_alphabet(tmp_path / "a.json", records)


def one_error_line(capfd, code: int) -> str:
    captured = capfd.readouterr()
    assert code == 2, captured.err
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in captured.err, captured.err
    return lines[0]


CASES = [
    (["draw", "--figures", "quartercircle", "--blend", "x.blend", "--report", "r.json", "--save-alphabet", "./r.json"],
     "--report and --save-alphabet name the same file"),
    (["draw", "--figures", "quartercircle", "--blend", "x.blend", "--render", "{tmp}/p.png", "--sheet", "p.png"],
     "--render and --sheet name the same file"),
    (["draw", "--figures", "quartercircle", "--blend", "x.blend", "--report-md", "sub/../t.md", "--curves", "t.md"],
     "--report-md and --curves name the same file"),
    (["draw", "--from", "a.json", "--blend", "x.blend", "--save-alphabet", "{tmp}/a.json", "--force"],
     "is the file --from reads: writing it would replace the input"),
    (["draw", "--figures", "quartercircle", "--blend", "-"], "--blend writes a file: name one"),
    (["bake", "--from", "a.json", "--blend", "in.blend", "--out", "-"], "--out writes a file: name one"),
    (["render", "--blend", "in.blend", "--out", "-"], "--out writes a file: name one"),
    (["draw", "--figures", "quartercircle,vline,quartercircle", "--blend", "x.blend"],
     "figure 'quartercircle' is named twice"),
    (["draw", "--from", "a.json", "--figures", "vline,vline", "--blend", "x.blend"],
     "figure 'vline' is named twice in --figures"),
    (["draw", "--figures", "quartercircle", "--blend", "x.blend", "--step", "1e308"],
     "grid_step = 1e+308 is out of range: allowed [0.25, 90]"),
]


@pytest.mark.parametrize("argv,message", CASES, ids=[m[:40] for _, m in CASES])
def test_outputs_refused_before_any_work(batch, alphabet, tmp_path, capfd, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sub").mkdir()
    before = sorted(p.name for p in tmp_path.iterdir())
    text = alphabet.read_text()
    objects = sorted(bpy.data.objects.keys())
    line = one_error_line(capfd, batch.main([a.format(tmp=tmp_path) for a in argv]))
    assert message in line
    assert sorted(p.name for p in tmp_path.iterdir()) == before and alphabet.read_text() == text
    assert sorted(bpy.data.objects.keys()) == objects
