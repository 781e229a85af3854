"""The zip Blender's own builder makes, installed the way a user installs it."""

import pathlib
import subprocess
import sys

import bpy

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_the_built_zip_installs_and_draws(tmp_path):
    builder = pathlib.Path(bpy.__file__).parents[2] / "addons_core" / "bl_pkg" / "cli" / "blender_ext.py"
    built = subprocess.run([sys.executable, str(builder), "build", "--source-dir", str(ROOT),
                            "--output-dir", str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert built.returncode == 0, built.stdout + built.stderr
    (zip_path,) = tmp_path.glob("armature_rl-*.zip")
    # Its own process: a second copy of the extension cannot be enabled beside
    # the one the other tests use (the operator names would collide).
    run = subprocess.run([sys.executable, str(pathlib.Path(__file__).with_name("zip_install_check.py")),
                          str(zip_path)], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    assert "zip install check: ok, quartercircle" in run.stdout
