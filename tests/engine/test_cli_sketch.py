"""``python -m armature_rl draw-strokes FILE.json``: a strokes file learned and printed as its record;
a bad file, a drawing out of reach kept as drawn and an edge-on one refused in one line, exit code 2."""

import json
import subprocess
import sys
from pathlib import Path

from armature_rl.cli import main, make_parser
from armature_rl.files.record_checks import validate_record
from armature_rl.cli_sketch import add_draw_strokes_command

from .test_cli import usage_line

ROOT = Path(__file__).resolve().parents[2]
PARSER = make_parser(extend=add_draw_strokes_command)


def run(capsys, *argv):
    code = main([str(a) for a in argv], parser=PARSER)
    out, err = capsys.readouterr()
    return code, out, err


def write(tmp_path, strokes, name="s.json"):
    path = tmp_path / name
    path.write_text(json.dumps(strokes))
    return path


def test_draw_strokes_prints_the_sketchs_record(tmp_path, capsys):
    path = write(tmp_path, {"name": "vee", "strokes": [{"points": [[-8, -24], [0, -36], [8, -24]]}]})
    code, out, err = run(capsys, "draw-strokes", path, "--json", "-")
    assert code == 0, err
    record = validate_record(json.loads(out))
    assert record["figure"]["definition"]["kind"] == "sketch" and record["text"] == "vee"
    assert record["metrics"]["complete"] is True


def test_a_fit_not_asked_for_is_noted(tmp_path, capsys):
    path = write(tmp_path, {"name": "far", "strokes": [{"points": [[300, 0], [310, 0]]}]})
    out_file = tmp_path / "far.record.json"
    code, out, err = run(capsys, "draw-strokes", path, "--fit-size", "10", "--json", out_file)
    assert code == 0, err
    assert "note: 'far' as drawn is up to" in err and "fitted to the reach" in err
    assert json.loads(out_file.read_text())["figure"]["definition"]["fitted"] is True
    table = out.splitlines()
    header = next(i for i, line in enumerate(table) if "path max" in line)  # the per-stroke table
    assert table[header].split()[0] == "stroke" and table[header + 1].split()[0] == "1"


def test_mistakes_are_one_line(tmp_path, capsys):
    far = write(tmp_path, {"name": "far", "strokes": [{"points": [[300, 0], [310, 0]]}]}, "far.json")
    line = usage_line(*run(capsys, "draw-strokes", far, "--fit", "keep")[::2])
    assert "beyond the arm's reach: move it within reach or fit it to the reach" in line
    edge = write(tmp_path, {"strokes": [{"points": [[0, 0, 50], [0, 10, 60], [0, 0, 70]]}]}, "edge.json")
    assert "edge-on to the board" in usage_line(*run(capsys, "draw-strokes", edge)[::2])
    empty = write(tmp_path, {"strokes": []}, "empty.json")
    assert "the drawing is empty" in usage_line(*run(capsys, "draw-strokes", empty)[::2])
    assert "tmp" in usage_line(*run(capsys, "draw-strokes", tmp_path / "missing.json")[::2])
    assert "--fit" in usage_line(*run(capsys, "draw-strokes", empty, "--fit", "stretch")[::2])


def test_the_module_command_line_has_draw_strokes():
    done = subprocess.run([sys.executable, "-m", "armature_rl", "draw-strokes", "--help"], cwd=ROOT,
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and "--strokes" not in done.stdout and "--fit" in done.stdout
