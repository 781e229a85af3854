"""`make mutants`: one-line mutants of the modules issue 19 names, each run against its own tests.

Each mutant is (file, the exact text it changes, what it becomes, the pytest arguments that must
fail on it).  The checkout is copied to a temporary folder; each mutant is applied there alone, its
tests run (engine tests with that copy as the working folder, bpy tests with ARMRL_TEST_SOURCE
naming it, so the extension installed is the mutant), and the copy restored.  A mutant is killed
when its tests fail.  Prints killed and survived, and exits 1 under 90 % killed.  Not in `make test`.

    .venv/bin/python tools/mutants.py [--only SUBSTRING]
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PYTHON = ROOT / ".venv" / "bin" / "python"
E_MUT = "tests/engine/test_mutants.py"
E_R3 = "tests/engine/test_round3.py"
B_UC = "tests/blender/test_user_chain.py"
B_CHAIN = "tests/blender/test_chain.py"
B_DRAW = "tests/blender/test_panel_draw.py"

MUTANTS = [
    # armature_rl/core/rig_file.py: the frame's similarity check
    ("armature_rl/core/rig_file.py", "if not (scale > 0) or not np.allclose(linear @ linear.T, scale * scale * np.eye(3), "
     "atol=1e-6 * scale * scale) \\", "if not (scale > 0) \\", [E_MUT]),
    ("armature_rl/core/rig_file.py", "if not (scale > 0) or", "if not (scale != 0) or", [E_MUT]),
    # armature_rl/drawing/chalk.py
    ("armature_rl/drawing/chalk.py", "cell = radius + 0.5 * float(np.sqrt(length2.max())) + 1e-9",
     "cell = radius + 0.25 * float(np.sqrt(length2.max())) + 1e-9", [E_MUT]),
    ("armature_rl/drawing/chalk.py", "t = np.clip(np.einsum(\"ij,ij->i\", rel, direction[which]) / safe2[which], 0.0, 1.0)",
     "t = np.clip(np.einsum(\"ij,ij->i\", rel, direction[which]) / safe2[which], 0.0, 1.5)", [E_MUT]),
    ("armature_rl/drawing/chalk.py", "for offset in np.stack(np.meshgrid(*[(-1, 0, 1)] * dims",
     "for offset in np.stack(np.meshgrid(*[(0, 1)] * dims", [E_MUT]),
    ("armature_rl/drawing/chalk.py", 'side="left") - 1, 0, len(flags) - 1)', 'side="right") - 1, 0, len(flags) - 1)', [E_MUT]),
    ("armature_rl/drawing/chalk.py", "return down[index] | (np.isclose(frames, pose_frames[0]) & flags[0])",
     "return down[index]", [E_MUT]),
    # armature_rl/common/safe_io.py
    ("armature_rl/common/safe_io.py", "            os.unlink(temporary)", "            pass", [E_MUT]),
    ("armature_rl/common/safe_io.py", "if not os.access(folder, os.W_OK | os.X_OK):", "if False:", [E_MUT]),
    ("armature_rl/common/safe_io.py", "        os.replace(temporary, path)", "        os.replace(temporary, path); 1 / 0", [E_MUT]),
    # armature_rl/writing/text_layout.py and writing.py (the word too wide, the reach search, the wrap)
    ("armature_rl/writing/text_layout.py", "if current is None or _line_width(candidate, glyphs, letter_spacing) <= limit:",
     "if current is None or _line_width(candidate, glyphs, letter_spacing) < limit:", [E_MUT]),
    ("armature_rl/writing/text_layout.py", "    return round(steps * HEIGHT_RESOLUTION, 6)",
     "    return round((steps + 1) * HEIGHT_RESOLUTION, 6)", [E_R3]),
    ("armature_rl/writing/text_layout.py", "    while high - low > 1:", "    while high - low > 2:", [E_MUT]),
    ("armature_rl/writing/text_layout.py", "            if (np.asarray(reach_fn(points[order[begin:begin + CHUNK]]), dtype=float) "
     "> tolerance).any():", "            if False:", [E_MUT]),
    ("armature_rl/writing/job.py", 'return params.posture_weight if params.method == "corridor" else TRAVEL_POSTURE_WEIGHT',
     'return params.posture_weight or 1.0 if params.method == "corridor" else TRAVEL_POSTURE_WEIGHT', [E_R3]),
    ("armature_rl/cli.py", "if args.action_map is not None and not args.action_map.strip():",
     "if False:", [E_R3]),
    # scene/chain.py
    ("scene/chain.py", "        if facing.dot(FRONT) < 0:", "        if facing.dot(FRONT) < -2:", [B_UC]),
    ("scene/chain_dofs.py", "    return bool(ahead[0] >= ahead[1])", "    return bool(ahead[0] <= ahead[1])", [B_UC]),
    ("scene/chain.py", 'joints[hinge]["min"], joints[hinge]["max"] = -joints[hinge]["max"] + 0.0, -joints[hinge]["min"] + 0.0',
     'joints[hinge]["min"], joints[hinge]["max"] = -joints[hinge]["max"], -joints[hinge]["min"]', [B_UC]),
    ("scene/chain.py", "        if pbone.location.length > 0:", "        if False:", [B_UC]),
    ("scene/chain.py", "if any(abs(s - 1.0) > 1e-6 for s in pbone.scale):", "if False:", [B_UC]),
    ("scene/chain.py", "    if len(splits) == 1:", "    if len(splits) >= 1:", [B_UC]),
    ("scene/chain.py", "            if np.dot(quaternions[k], quaternions[k - 1]) < 0:",
     "            if np.dot(quaternions[k], quaternions[k - 1]) > 0:", [B_UC]),
    ("scene/chain.py", '            elif constraint.type in {"IK", "SPLINE_IK"}:',
     '            elif constraint.type in {"SPLINE_IK"}:', [B_CHAIN, "-k", "fighting"]),
    ("scene/chain_dofs.py", "        lo, hi = _snap(lo, hi, step)\n", "\n", [B_CHAIN, "-k", "dof_defaults"]),
    # scene/user_chain.py, scene/rig.py, batch/chain.py, batch/clap.py, scene/two_arms.py, scene/bake.py
    ("scene/user_chain.py", "board_z=None if board is not None else BOARD_Z, fields=PANEL)",
     "board_z=None if board is not None else BOARD_Z)", [B_UC]),
    ("scene/rig.py", 'Use Bone Chain" if rig.chain is not None', 'Use Bone Chain" if rig.chain is None', [B_UC]),
    ("batch/chain.py", "rig_id=args.id,\n                         board_z=None if board is not None else BOARD_Z)",
     "rig_id=args.id,\n                         board_z=None)", [B_UC]),
    ("scene/two_arms.py", "    if ahead < 0:", "    if ahead < -1:", [B_UC]),
    ("scene/convention.py", 'return text.encode("utf-8")[:limit].decode("utf-8", "ignore")', "return text[:limit]", [B_UC]),
    ("scene/bake.py", "        first, last = min(first, mine[0]), max(last, mine[1])", "        pass", [B_UC]),
    ("scene/bake.py", "            if not track.mute:", "            if track.mute:", [B_UC]),
    # ui/panels.py: a misspelt property, an operator's property
    ("ui/panels.py", 'box.prop(props, "chain_board")', 'box.prop(props, "chain_bord")', [B_DRAW]),
    ("ui/panels.py", "row.operator(\"armrl.preview\", text=\"Start\", icon='REW').at = 'START'",
     "row.operator(\"armrl.preview\", text=\"Start\", icon='REW').att = 'START'", [B_DRAW]),
]


def copy_checkout(target: Path) -> None:
    listed = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=ROOT, capture_output=True,
                            text=True, check=True).stdout.splitlines()
    for name in listed:
        source = ROOT / name
        if source.is_file():
            (target / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, target / name)


def run(copy: Path, tests: list) -> int:
    env = dict(os.environ, ARMRL_TEST_SOURCE=str(copy))
    return subprocess.run([str(PYTHON), "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *tests], cwd=copy,
                          env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=900).returncode


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", help="run only the mutants whose file or text holds this")
    args = parser.parse_args()
    chosen = [m for m in MUTANTS if args.only is None or args.only in m[0] or args.only in m[1]]
    killed, survived = [], []
    with tempfile.TemporaryDirectory(prefix="armrl_mutants_") as folder:
        copy = Path(folder) / "armature_rl"
        copy.mkdir()
        copy_checkout(copy)
        if run(copy, sorted({t for m in chosen for t in m[3] if t.startswith("tests/")})) != 0:
            print("the tests fail on the unmutated code: no mutant is meaningful", file=sys.stderr)
            return 1
        for number, (name, old, new, tests) in enumerate(chosen, start=1):
            path = copy / name
            original = path.read_text()
            if original.count(old) != 1:
                print(f"mutant {number}: {name}: the text to change occurs {original.count(old)} times: {old!r}",
                      file=sys.stderr)
                return 1
            path.write_text(original.replace(old, new))
            try:
                status = run(copy, tests)
            finally:
                path.write_text(original)
            (killed if status != 0 else survived).append((number, name, old.strip(), new.strip()))
            print(f"{'killed  ' if status != 0 else 'SURVIVED'} {number:2d} {name}: {old.strip()[:70]!r}", flush=True)
    share = len(killed) / max(len(chosen), 1)
    print(f"\n{len(chosen)} mutants, {len(killed)} killed, {len(survived)} survived ({share:.0%} killed)")
    for number, name, old, new in survived:
        print(f"  survived {number}: {name}: {old!r} -> {new!r}")
    return 0 if share >= 0.9 else 1


if __name__ == "__main__":
    sys.exit(main())
