"""The package's import graph has no cycle, and no module is longer than about 450 lines.

Every module of ``nao_com_ik_ros`` is parsed with ``ast``; every import in it counts —
at module level, inside functions, under ``TYPE_CHECKING`` — resolved (absolute or
relative) to the package module it names: ``from a.b import c`` is an edge to ``a.b.c``
where that is a module, else to ``a.b``. Importing a module also runs its parents'
``__init__``; that is not an edge here (every module would then depend on the
facade its package's ``__init__`` exports).
"""
from __future__ import annotations

import ast
from pathlib import Path
from typing import Optional

PACKAGE = "nao_com_ik_ros"
ROOT = Path(__file__).resolve().parent.parent / PACKAGE
MAX_LINES = 450


def _modules() -> dict[str, Path]:
    """Dotted module name → file, for every module of the package."""
    out = {}
    for path in ROOT.rglob("*.py"):
        parts = (PACKAGE,) + path.relative_to(ROOT).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _resolve(module: str, is_package: bool, level: int, name: Optional[str]) -> str:
    """The absolute name of ``from <level dots><name> import ...`` written in ``module``."""
    if level == 0:
        return name or ""
    base = module.split(".")
    if not is_package:
        base = base[:-1]
    base = base[:len(base) - (level - 1)]
    return ".".join(base + ([name] if name else []))


def import_graph() -> dict[str, set[str]]:
    """Module → the package modules it imports."""
    modules = _modules()
    graph: dict[str, set[str]] = {m: set() for m in modules}
    for module, path in modules.items():
        is_package = path.name == "__init__.py"
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            targets = []
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                source = _resolve(module, is_package, node.level, node.module)
                for alias in node.names:
                    sub = f"{source}.{alias.name}"
                    targets.append(sub if sub in modules else source)
            for target in targets:
                # "import a.b.c" names a.b.c; a dotted name outside the package is ignored
                while target and target not in modules and "." in target:
                    target = target.rsplit(".", 1)[0]
                if target in modules and target != module:
                    graph[module].add(target)
    return graph


def find_cycle(graph: dict[str, set[str]]) -> Optional[list[str]]:
    """One cycle of ``graph`` as [m0, m1, ..., m0], or None (iterative depth-first search)."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    for root in sorted(graph):
        if state.get(root):
            continue
        path, stack = [root], [iter(sorted(graph[root]))]
        state[root] = 1
        while stack:
            nxt = next(stack[-1], None)
            if nxt is None:
                state[path.pop()] = 2
                stack.pop()
            elif state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            elif not state.get(nxt):
                state[nxt] = 1
                path.append(nxt)
                stack.append(iter(sorted(graph[nxt])))
    return None


def test_the_cycle_finder_finds_a_cycle_through_a_function_level_import():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert find_cycle(graph) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


def test_imports_in_functions_and_under_type_checking_are_edges():
    graph = import_graph()
    # com_ik_controller imports the solver facade inside a method; the batch names the paper
    # mode under TYPE_CHECKING
    assert "nao_com_ik_ros.solver" in graph["nao_com_ik_ros.nodes.com_ik_controller"]
    assert "nao_com_ik_ros.solver.modes.paper_mode" in graph["nao_com_ik_ros.solver.batch.rows"]


def test_the_package_has_no_import_cycle():
    cycle = find_cycle(import_graph())
    assert cycle is None, "import cycle: " + " → ".join(cycle)


def test_no_module_is_longer_than_about_450_lines():
    too_long = {}
    for path in ROOT.rglob("*.py"):
        name = str(path.relative_to(ROOT.parent))
        lines = len(path.read_text().splitlines())
        if lines > MAX_LINES:
            too_long[name] = lines
    assert not too_long, f"modules over {MAX_LINES} lines: {too_long}"
