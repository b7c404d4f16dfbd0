"""The CPU package's modules import one another without a circle.

Every import statement counts, at module level or inside a function (as an
import contract checker counts them): the graph of emu.z80's modules must be
acyclic.
"""

from __future__ import annotations

import ast
from pathlib import Path

import emu.z80

PACKAGE = Path(emu.z80.__file__).parent


def _imports(path: Path) -> set[str]:
    """The emu.z80 modules ``path`` imports (anywhere in it)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module:
            names = [node.module] + [f"{node.module}.{alias.name}" for alias in node.names]
        else:
            continue
        for name in names:
            if name.startswith("emu.z80."):
                module = name.split(".")[2]
                if (PACKAGE / f"{module}.py").exists() or (PACKAGE / module).is_dir():
                    found.add(module)
    return found


def _graph() -> dict[str, set[str]]:
    graph = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        name = path.relative_to(PACKAGE).parts[0].removesuffix(".py")
        if name == "__init__":
            continue
        graph.setdefault(name, set()).update(_imports(path) - {name})
    return graph


def test_the_cpu_package_has_no_import_circle():
    graph = _graph()
    state: dict[str, int] = {}

    def visit(node: str, path: list[str]) -> None:
        state[node] = 1
        for other in sorted(graph.get(node, ())):
            if state.get(other) == 1:
                raise AssertionError("import circle: " + " -> ".join(path[path.index(other):] + [other]))
            if other not in state:
                visit(other, path + [other])
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])


def test_the_engines_share_the_generator_not_each_other():
    graph = _graph()
    assert "cpu" not in graph["blocks"]
    assert "handlers" in graph["blocks"]
    assert "cpu" not in graph["handlers"] and "blocks" not in graph["handlers"]


def test_the_core_frame_is_real_python_both_engines_fill():
    import inspect

    from emu.z80 import blocks, core, handlers
    source = inspect.getsource(core.build)
    assert handlers._CORE_HEAD.lstrip("\n") + "    #@ handlers\n" + handlers._CORE_TAIL == source
    slots = {m["name"] for m in handlers._SLOT.finditer(handlers._CORE_TAIL)}
    assert slots == set(handlers._TAIL_SLOTS) == set(blocks._TAIL_SLOTS)
