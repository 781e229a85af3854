"""The layout docs/architecture.md describes: layers, no import cycle, small files, no UI in the library."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
LAYERS = ("armature_rl", "scene", "operators", "ui", "batch")
TOP_LEVEL = ("__init__.py", "properties.py")


def extension_modules() -> dict[str, Path]:
    """Module name (dotted, relative to the extension root) -> file, for every file of the zip."""
    modules = {}
    for name in TOP_LEVEL:
        modules[name[:-3] if name != "__init__.py" else ""] = ROOT / name
    for layer in LAYERS:
        for path in sorted((ROOT / layer).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            modules[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return modules


def imports_of(module: str, path: Path, known: set) -> set:
    """The extension's own modules that ``module`` imports (relative imports resolved)."""
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.level:
            parts = package.split(".") if package else []
            base_parts = parts[: len(parts) - (node.level - 1)] if node.level > 1 else parts
            base = ".".join(p for p in base_parts + ([node.module] if node.module else []) if p)
            for alias in node.names:
                candidate = f"{base}.{alias.name}" if base else alias.name
                if candidate in known:
                    found.add(candidate)
                elif base in known:
                    found.add(base)
    found.discard(module)
    return found


def test_no_import_cycle():
    modules = extension_modules()
    graph = {m: imports_of(m, p, set(modules)) for m, p in modules.items()}
    state: dict = {}

    def visit(node, trail):
        state[node] = "open"
        for nxt in sorted(graph[node]):
            if state.get(nxt) == "open":
                raise AssertionError("import cycle: " + " -> ".join(trail + [node, nxt]))
            if nxt not in state:
                visit(nxt, trail + [node])
        state[node] = "done"

    for module in sorted(graph):
        if module not in state:
            visit(module, [])


# The engine's rooms, lowest first: each may import only the rooms before it.
ROOMS = ("common", "core", "drawing", "files", "writing", "limbs", "motion", "research")
MAX_ROOM_DEPTH = 6


def engine_graph() -> dict[str, set]:
    """The engine's imports among its own modules; the package itself (its ``__version__``) is left out."""
    modules = {m: p for m, p in extension_modules().items() if m.split(".")[0] == "armature_rl"}
    return {m: imports_of(m, p, set(modules)) - {"armature_rl"} for m, p in modules.items()}


def room_of(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 2 or (len(parts) == 2 and parts[1] in ROOMS) else None


def test_every_engine_module_is_in_a_room_but_the_command_line():
    loose = {m for m in engine_graph() if m != "armature_rl" and room_of(m) is None}
    assert loose == {"armature_rl.cli", "armature_rl.cli_options", "armature_rl.cli_run", "armature_rl.cli_write",
                     "armature_rl.cli_sketch", "armature_rl.__main__", "armature_rl.gym"}
    assert {room_of(m) for m in engine_graph()} - {None} == set(ROOMS)


def test_rooms_import_only_the_rooms_below_them():
    for module, targets in engine_graph().items():
        mine = room_of(module)
        if mine is None:
            continue
        for target in targets:
            theirs = room_of(target)
            assert theirs is not None, f"{module} imports {target}, above every room"
            assert ROOMS.index(theirs) <= ROOMS.index(mine), f"{module} ({mine}) imports {target} ({theirs})"


def test_each_room_says_what_it_may_import_and_keeps_to_it():
    graph = engine_graph()
    for room in ROOMS:
        doc = ast.get_docstring(ast.parse((ROOT / "armature_rl" / room / "__init__.py").read_text(encoding="utf-8")))
        assert doc and "May import:" in doc, f"armature_rl/{room}/__init__.py says nothing of its imports"
        said = doc.split("May import:", 1)[1]
        may = {other for other in ROOMS if f"`{other}`" in said}
        used = {room_of(t) for m, ts in graph.items() if room_of(m) == room for t in ts} - {room}
        assert used <= may, f"{room} imports {sorted(used - may)}, which its docstring does not allow"
        assert may <= set(ROOMS[:ROOMS.index(room)]), f"{room}'s docstring allows rooms above it: {sorted(may)}"


def depth_within_rooms(graph: dict[str, set]) -> dict[str, int]:
    """Each module's import depth counting only imports inside its own room (1: none)."""
    depth: dict[str, int] = {}

    def of(module: str) -> int:
        if module not in depth:
            inside = [t for t in graph[module] if room_of(t) == room_of(module) and t != f"armature_rl.{room_of(module)}"]
            depth[module] = 1 + max((of(t) for t in inside), default=0)
        return depth[module]

    for module in graph:
        if room_of(module) is not None:
            of(module)
    return depth


def test_imports_stack_at_most_six_deep_inside_each_room():
    depth = depth_within_rooms(engine_graph())
    deepest = max(depth, key=depth.get)
    assert depth[deepest] <= MAX_ROOM_DEPTH, f"{deepest} is {depth[deepest]} levels deep in its room"


def test_the_depth_check_counts_a_chain():
    graph = {"armature_rl.core.a": {"armature_rl.core.b"}, "armature_rl.core.b": {"armature_rl.core.c"},
             "armature_rl.core.c": {"armature_rl.common.errors"}, "armature_rl.common.errors": set()}
    assert depth_within_rooms(graph)["armature_rl.core.a"] == 3


def test_layers_import_only_downwards():
    modules = extension_modules()
    rank = {"armature_rl": 0, "scene": 1, "properties": 2, "operators": 3, "ui": 3, "batch": 3, "": 4}
    for module, path in modules.items():
        mine = rank[module.split(".")[0]]
        for target in imports_of(module, path, set(modules)):
            theirs = rank[target.split(".")[0]]
            assert theirs < mine or target.split(".")[0] == module.split(".")[0], f"{module} imports {target}"


MAX_BPY_FILE_LINES = 350
MAX_FILE_LINES = 400
MAX_FUNCTION_LINES = 80
DEV_FOLDERS = ("bench", "tools")  # the developers' scripts, outside the extension's zip


def dev_files() -> list[Path]:
    """Every Python file of the benchmark and the tools."""
    return [path for folder in DEV_FOLDERS for path in sorted((ROOT / folder).rglob("*.py"))]


def line_count(path: Path) -> int:
    return len(path.read_text(encoding="utf-8").splitlines())


def assert_at_most(paths, limit: int) -> None:
    long = [f"{path.relative_to(ROOT)} has {n} lines" for path in paths if (n := line_count(path)) > limit]
    assert not long, "; ".join(long)


def test_bpy_layer_files_are_small():
    bpy_layer = [path for module, path in extension_modules().items() if not module.startswith("armature_rl")]
    assert_at_most(bpy_layer, MAX_BPY_FILE_LINES)


def test_bench_and_tools_files_are_at_most_400_lines():
    assert len(dev_files()) > 10 and ROOT / "bench" / "run.py" in dev_files()
    assert_at_most(dev_files(), MAX_FILE_LINES)


def test_no_file_outside_tests_is_longer_than_400_lines():
    assert_at_most(list(extension_modules().values()) + dev_files(), MAX_FILE_LINES)


def long_functions(source: str, limit: int = MAX_FUNCTION_LINES) -> list[tuple[str, int]]:
    """(name, lines) of every function or method of ``source`` longer than ``limit`` lines, its
    decorators and docstring included."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            first = min([node.lineno] + [d.lineno for d in node.decorator_list])
            if node.end_lineno - first + 1 > limit:
                found.append((node.name, node.end_lineno - first + 1))
    return found


def assert_no_long_function(paths) -> None:
    for path in paths:
        found = long_functions(path.read_text(encoding="utf-8"))
        assert not found, f"{path.relative_to(ROOT)}: " + ", ".join(f"{name} has {n} lines" for name, n in found)


def test_no_function_is_longer_than_80_lines():
    assert_no_long_function(extension_modules().values())


def test_no_function_of_bench_or_tools_is_longer_than_80_lines():
    assert_no_long_function(dev_files())


def test_the_length_check_sees_a_long_method():
    body = "\n".join(f"        x = {k}" for k in range(MAX_FUNCTION_LINES))
    assert long_functions(f"class A:\n    def run(self):\n{body}\n") == [("run", MAX_FUNCTION_LINES + 1)]
    assert long_functions(f"def short():\n{body[:-len(body.splitlines()[-1]) - 1]}\n".replace("        ", "    ")) == []


def test_the_scene_library_defines_no_operator_or_panel():
    for path in (ROOT / "scene").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ClassDef):
                bases = {ast.unparse(b) for b in node.bases}
                assert not bases & {"bpy.types.Operator", "bpy.types.Panel", "bpy.types.UIList",
                                    "bpy.types.Menu"}, f"{path.name}: {node.name}"
