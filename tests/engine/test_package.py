"""The package as a whole: no code-loading or network modules, no bpy in the engine
(the layout and its import cycles: test_layout.py)."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


FORBIDDEN = re.compile(
    r"^\s*(import|from)\s+(pickle|cPickle|dill|marshal|shelve|urllib|socket|http|requests|ftplib)\b"
    r"|\b(pickle|marshal|shelve|socket|urllib)\.|\b(eval|exec|compile|__import__)\("
)


def test_sources_use_no_code_loading_or_network_modules():
    sources = [path for folder in ("armature_rl", "scene", "operators", "ui", "batch")
               for path in sorted((ROOT / folder).rglob("*.py"))]
    sources += [ROOT / "__init__.py", ROOT / "properties.py"]
    assert len(sources) > 15
    found = []
    for path in sources:
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
            code = line.split("#", 1)[0]
            if FORBIDDEN.search(code):
                found.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()}")
    assert found == []


# For research, never loaded by Blender: the Gymnasium environments need gymnasium, an optional extra
# whose own import brings in socket (it opens none); no other engine module imports it.
RESEARCH_ONLY = ("gym",)


def test_engine_never_imports_bpy():
    # (numpy itself imports pickle, so the data-loader check is the source scan above.)
    names = sorted(".".join(p.relative_to(ROOT / "armature_rl").with_suffix("").parts)
                   for p in (ROOT / "armature_rl").rglob("*.py")
                   if p.stem not in ("__init__", "__main__") and p.stem not in RESEARCH_ONLY)
    script = (
        "import importlib, sys\n"
        f"for name in {names!r}:\n"
        "    importlib.import_module('armature_rl.' + name)\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('bpy', '_bpy', 'bpy_extras', 'mathutils',"
        " 'addon_utils', 'socket', 'http'))\n"
        "print(repr(bad))\n"
    )
    done = subprocess.run([sys.executable, "-I", "-c", f"import sys; sys.path.insert(0, {str(ROOT)!r})\n" + script],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"
    assert len(names) >= 10


def test_no_engine_module_imports_the_research_only_ones():
    for path in (ROOT / "armature_rl").glob("*.py"):
        if path.stem in RESEARCH_ONLY:
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.level == 1:
                imported = {node.module} if node.module else {alias.name for alias in node.names}
                assert not imported & set(RESEARCH_ONLY), f"{path.name} imports {imported & set(RESEARCH_ONLY)}"


def test_engine_never_imports_from_its_parent():
    for path in (ROOT / "armature_rl").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            assert not (isinstance(node, ast.ImportFrom) and node.level > 1), f"{path.name} imports from its parent"
