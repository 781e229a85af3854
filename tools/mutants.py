"""`make mutants`: one-line mutants of the extension, each run against its own tests.

Each entry (tools/mutant_list.py) names the exact text it changes, what that text becomes, and the
pytest arguments that must fail on it; never a file: the text is searched in every source file of
the extension (the Python files outside tests/, tools/, bench/ and docs/), so an entry follows its
code when a module is split or moved.  An entry whose text occurs nowhere, or more than once, is
BROKEN: named with its number and text, never applied, never counted as killed or survived.

The checkout is copied to a temporary folder; each mutant is applied there alone, its tests run
(engine tests with that copy as the working folder, bpy tests with ARMRL_TEST_SOURCE naming it, so
the extension installed is the mutant), and the file restored.  A mutant is killed when its tests
fail.  An entry whose note starts with "equivalent" is argued to change no behaviour: when it
survives it is listed apart and left out of the share.  Not in `make test`.

Exit status: 0 when every entry applies and at least 90 % are killed, 1 under 90 %, 2 when an
entry is broken (the others still run), 3 when their tests fail on the unmutated code.

    .venv/bin/python tools/mutants.py [--only SUBSTRING] [--check]
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from mutant_list import MUTANTS, Mutant

ROOT = Path(__file__).resolve().parents[1]
PYTHON = ROOT / ".venv" / "bin" / "python"
NOT_SOURCE = ("tests/", "tools/", "bench/", "docs/")
TARGET = 0.9
BROKEN, UNDER_TARGET, BASE_FAILS = 2, 1, 3
NOTHING_RAN = (4, 5)  # pytest's usage error and "no tests collected": the entry's tests are wrong


def listed_files(root: Path) -> list[str]:
    """The checkout's files, tracked or new (not ignored)."""
    return subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=root, capture_output=True,
                          text=True, check=True).stdout.splitlines()


def source_files(root: Path) -> dict[str, str]:
    """The extension's Python sources by path: where an entry's text is searched."""
    return {name: (root / name).read_text(encoding="utf-8") for name in listed_files(root)
            if name.endswith(".py") and not name.startswith(NOT_SOURCE) and (root / name).is_file()}


def locate(mutant: Mutant, sources: dict[str, str]) -> tuple[str | None, str]:
    """(the file that holds the entry's text once, None) or (None, why the entry is broken)."""
    hits = {name: text.count(mutant.old) for name, text in sources.items() if mutant.old in text}
    total = sum(hits.values())
    if total == 1:
        return next(iter(hits)), ""
    if not total:
        return None, "its text occurs in no source file (the code changed: refresh the entry)"
    where = ", ".join(f"{name} ({count}x)" for name, count in sorted(hits.items()))
    return None, f"its text occurs {total} times ({where}): give it more of the line to make it unique"


def copy_checkout(target: Path) -> None:
    for name in listed_files(ROOT):
        source = ROOT / name
        if source.is_file():
            (target / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, target / name)


def run(copy: Path, tests: list, first_failure: bool = True) -> int:
    # No bytecode: a mutant written in the same second as the file it replaces, at the same size,
    # would otherwise run the cached original (or the next run the cached mutant).
    env = dict(os.environ, ARMRL_TEST_SOURCE=str(copy), PYTHONDONTWRITEBYTECODE="1")
    return subprocess.run([str(PYTHON), "-m", "pytest", *(["-x"] if first_failure else []), "-q",
                           "-p", "no:cacheprovider", *tests], cwd=copy, env=env,
                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=900).returncode


def short(text: str, width: int = 70) -> str:
    flat = " ".join(text.split())
    return flat if len(flat) <= width else flat[:width - 3] + "..."


def check_entries(chosen: list, sources: dict[str, str]) -> tuple[list, list]:
    """(the entries that apply: (number, mutant, file)), (the broken ones: (number, mutant, why))."""
    applied, broken = [], []
    for number, mutant in chosen:
        name, why = locate(mutant, sources)
        if name is None:
            broken.append((number, mutant, why))
        else:
            applied.append((number, mutant, name))
    for number, mutant, why in broken:
        print(f"BROKEN entry {number} {short(mutant.old)!r}: {why}", file=sys.stderr)
    return applied, broken


def check_unmutated(applied: list, copy: Path, broken: list) -> tuple[list, list]:
    """Each distinct selection of tests run once on the unmutated copy: (the entries whose tests run,
    the selections that fail).  An entry whose selection runs nothing joins ``broken``."""
    failing, empty = [], set()
    for tests in sorted({m.tests for _n, m, _f in applied}):
        status = run(copy, list(tests), first_failure=False)
        if status in NOTHING_RAN:
            empty.add(tests)
        elif status != 0:
            failing.append(tests)
    for number, mutant, _name in applied:
        if mutant.tests in empty:
            broken.append((number, mutant, f"its tests run nothing: {' '.join(mutant.tests)}"))
            print(f"BROKEN entry {number} {short(mutant.old)!r}: {broken[-1][2]}", file=sys.stderr)
    return [a for a in applied if a[1].tests not in empty], failing


def run_mutants(applied: list, copy: Path, broken: list) -> tuple[list, list]:
    """(killed, survived) of the entries that apply; one whose tests select nothing joins ``broken``."""
    killed, survived = [], []
    for number, mutant, name in applied:
        path = copy / name
        original = path.read_text(encoding="utf-8")
        path.write_text(original.replace(mutant.old, mutant.new), encoding="utf-8")
        began = time.perf_counter()
        try:
            status = run(copy, list(mutant.tests))
        finally:
            path.write_text(original, encoding="utf-8")
        if status in NOTHING_RAN:
            broken.append((number, mutant, f"its tests ran nothing (pytest exit {status}): {' '.join(mutant.tests)}"))
            print(f"BROKEN entry {number} {short(mutant.old)!r}: {broken[-1][2]}", file=sys.stderr, flush=True)
            continue
        (killed if status != 0 else survived).append((number, mutant, name))
        word = "killed  " if status != 0 else ("survived" if mutant.equivalent else "SURVIVED")
        print(f"{word} {number:3d} {name}: {short(mutant.old, 60)!r} "
              f"({time.perf_counter() - began:.1f} s)", flush=True)
    return killed, survived


def report(killed: list, survived: list, broken: list, seconds: float) -> int:
    equivalent = [s for s in survived if s[1].equivalent]
    counted = len(killed) + len(survived) - len(equivalent)
    share = len(killed) / max(counted, 1)
    print(f"\n{len(killed) + len(survived) + len(broken)} entries: {len(killed)} killed, {len(survived)} survived "
          f"({len(equivalent)} of them argued equivalent), {len(broken)} broken; "
          f"{share:.1%} of the {counted} not equivalent killed ({seconds:.0f} s)")
    for number, mutant, name in survived:
        print(f"  survived {number}: {name}: {short(mutant.old)!r} -> {short(mutant.new)!r}"
              + (f"\n      {mutant.note}" if mutant.note else ""))
    if broken:
        print(f"{len(broken)} broken entr{'y' if len(broken) == 1 else 'ies'} (not applied, not counted): "
              + ", ".join(str(number) for number, _m, _w in broken), file=sys.stderr)
        return BROKEN
    return 0 if share >= TARGET else UNDER_TARGET


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", help="run only the entries whose text or tests hold this")
    parser.add_argument("--check", action="store_true", help="only check that each entry's text occurs once")
    args = parser.parse_args()
    began = time.perf_counter()
    chosen = [(number, m) for number, m in enumerate(MUTANTS, start=1)
              if args.only is None or args.only in m.old or any(args.only in t for t in m.tests)]
    applied, broken = check_entries(chosen, source_files(ROOT))
    if args.check:
        print(f"{len(chosen)} entries: {len(applied)} apply, {len(broken)} broken")
        return BROKEN if broken else 0
    with tempfile.TemporaryDirectory(prefix="armrl_mutants_") as folder:
        copy = Path(folder) / "armature_rl"
        copy.mkdir()
        copy_checkout(copy)
        applied, failing = check_unmutated(applied, copy, broken)
        if failing:
            for tests in failing:
                print(f"the tests fail on the unmutated code: {' '.join(tests)}", file=sys.stderr)
            print("no mutant is meaningful until they pass", file=sys.stderr)
            return BASE_FAILS
        killed, survived = run_mutants(applied, copy, broken)
    return report(killed, survived, broken, time.perf_counter() - began)


if __name__ == "__main__":
    sys.exit(main())
