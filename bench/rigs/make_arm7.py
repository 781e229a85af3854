#!/usr/bin/env python
"""Write bench/rigs/arm7.json: a hand-made 7-DOF human arm as a rig of the chain kind.

    python bench/rigs/make_arm7.py [--check]

The rig the 7-DOF benchmark (bench/run.py, section 8, issue 12 "your own
armature") learns on, written as Blender would describe a right arm of a
standing character (`scene/chain.py`): armature space in metres, Z up, the
character facing -Y, the right shoulder at (-0.18, 0, 1.45).  Three bones,
each with its local Y along the bone (Blender's convention), hanging straight
down at rest (all angles 0):

- ``upper_arm`` (0.425 m, 85 task units), Euler ``YZX`` (flexion outermost,
  then abduction, the humeral rotation about the bone innermost), 3 DOF:
  ``sh_flex`` X -50..180 (extension 50, flexion 180: + swings the arm
  forward, toward the board), ``sh_abd`` Z -180..30 (abduction 180 to the
  character's right, -; adduction 30 across the body, +), ``sh_rot`` Y
  -90..70 (humeral rotation: external 90, internal 70);
- ``forearm`` (0.275 m, 55 units), Euler ``YXZ`` (the elbow's hinge, then the
  twist about the bent forearm), 2 DOF: ``el_flex`` X 0..150 (+ brings the
  hand forward), ``fa_twist`` Y -80..80 (pronation and supination, 80 each);
- ``hand`` (to the end effector 0.05 m, 10 units: a chalk held at the
  finger tips), Euler ``XYZ``, 2 DOF: ``wr_flex`` X -70..80 (extension 70,
  flexion 80), ``wr_dev`` Z -30..20 (ulnar 30, radial 20).

The ranges are the usual active ranges of motion (AAOS), snapped to the 10
degree grid.  The task frame is the thesis's: origin at the shoulder, x =
world X, y = world Z (up), z = world -Y (in front), 1 task unit = 5 mm, the
board the plane z = 63 as in the presets; the chain measures 85 + 55 + 10 =
150 units (the thesis arm's 140 plus the hand).  24 x 22 x 17 x 16 x 17 x 16
x 6 = 234,381,312 grid states on the 10 degree grid.

``--check`` exits 1 if the file on disk is not what this script writes.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
OUT = HERE / "arm7.json"
UNIT = 0.005  # metres per task unit, as the thesis's presets
SHOULDER = (-0.18, 0.0, 1.45)
UPPER_ARM, FOREARM, HAND = 85.0, 55.0, 10.0  # task units
BOARD_Z = 63.0
JOINTS = (  # name, bone, axis, min, max, plus, minus
    ("sh_flex", "upper_arm", "X", -50, 180, "shFlex", "shExtend"),
    ("sh_abd", "upper_arm", "Z", -180, 30, "shAdduct", "shAbduct"),
    ("sh_rot", "upper_arm", "Y", -90, 70, "shRotIn", "shRotOut"),
    ("el_flex", "forearm", "X", 0, 150, "elFlex", "elExtend"),
    ("fa_twist", "forearm", "Y", -80, 80, "faTwist+", "faTwist-"),
    ("wr_flex", "hand", "X", -70, 80, "wrFlex", "wrExtend"),
    ("wr_dev", "hand", "Z", -30, 20, "wrRadial", "wrUlnar"),
)


def matrix(rotation=np.eye(3), translation=(0.0, 0.0, 0.0)) -> list:
    m = np.eye(4)
    m[:3, :3] = rotation
    m[:3, 3] = translation
    return [[float(v) for v in row] for row in m]


def rig() -> dict:
    # The upper arm's rest: bone X = world -X, bone Y (along the bone) = world -Z (down),
    # bone Z = world -Y (in front), so + about X swings the arm forward.
    hanging = np.column_stack([(-1.0, 0.0, 0.0), (0.0, 0.0, -1.0), (0.0, -1.0, 0.0)])
    # Task to armature: x -> X, y -> Z, z -> -Y, scaled by UNIT, origin at the shoulder.
    task = np.column_stack([(1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, -1.0, 0.0)]) * UNIT
    return {
        "id": "arm7",
        "name": "Human arm, 7 DOF",
        "description": ("A hand-made right arm (bench/rigs/make_arm7.py): shoulder flexion, abduction and "
                        "rotation, elbow flexion, forearm twist, wrist flexion and deviation; upper arm 85, "
                        "forearm 55, hand 10 task units; all zeros hangs the arm down; the board is the "
                        "plane z = 63 in front of the shoulder."),
        "kinematics": "chain",
        "joints": [{"name": name, "bone": bone, "axis": axis, "min": lo, "max": hi, "step": 10,
                    "plus": plus, "minus": minus} for name, bone, axis, lo, hi, plus, minus in JOINTS],
        "bones": [
            {"name": "upper_arm", "rest": matrix(hanging, SHOULDER), "rotation_mode": "YZX",
             "fixed": [0.0, 0.0, 0.0]},
            {"name": "forearm", "rest": matrix(translation=(0.0, UPPER_ARM * UNIT, 0.0)), "rotation_mode": "YXZ",
             "fixed": [0.0, 0.0, 0.0]},
            {"name": "hand", "rest": matrix(translation=(0.0, FOREARM * UNIT, 0.0)), "rotation_mode": "XYZ",
             "fixed": [0.0, 0.0, 0.0]},
        ],
        "end_effector": {"name": "chalk", "point": [0.0, HAND * UNIT, 0.0]},
        "parent": matrix(),
        "frame": matrix(task, SHOULDER),
        "board_z": BOARD_Z,
        "unit": UNIT,
    }


def text() -> str:
    return json.dumps(rig(), indent=1) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if arm7.json is not up to date")
    args = parser.parse_args(argv)
    if args.check:
        return 0 if OUT.exists() and OUT.read_text(encoding="utf-8") == text() else 1
    OUT.write_text(text(), encoding="utf-8")
    print(OUT)
    return 0


if __name__ == "__main__":
    sys.exit(main())
