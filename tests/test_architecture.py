"""The house's rules (docs/architecture.md), checked on the code itself:

* the import contract in pyproject.toml holds (import-linter: each wing
  imports only the wings below it; the CPU knows nothing of the machine; the
  lab and monitor never import a command);
* no circle between modules, type-only imports aside;
* library code imports at module level: a function-local import stands only
  where it guards start-up cost, and says so in a comment.
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("emu", "peripherals", "tools", "asm")
#: the words a comment uses to say a local import guards start-up cost
STARTUP_WORDS = ("start-up", "startup")


def _lint_imports() -> Path:
    script = Path(sys.executable).parent / "lint-imports"
    if not script.exists():
        pytest.fail("lint-imports is missing: it is a test dependency "
                    "(pip install -e '.[test]')")
    return script


def test_the_import_contract_holds():
    result = subprocess.run([str(_lint_imports()), "--no-cache"], cwd=ROOT,
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-2000:]
    assert "0 broken" in result.stdout


def test_the_contract_names_every_wing():
    """A new top-level module must be placed in a wing, not slip past the
    contract: every module directly under emu/ is named in a layer."""
    import tomllib

    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]
    [layers] = [c["layers"] for c in config["contracts"] if c["type"] == "layers"]
    named = {name.strip() for layer in layers for part in layer.split("|")
             for name in part.split(":")}
    present = {f"emu.{p.stem}" for p in (ROOT / "emu").glob("*.py") if p.stem != "__init__"}
    present |= {f"emu.{p.name}" for p in (ROOT / "emu").iterdir()
                if (p / "__init__.py").exists()}
    present |= {"peripherals", "tools", "asm"}
    assert present <= named, f"not in any wing of the contract: {sorted(present - named)}"


def _module_graph() -> dict[str, set[str]]:
    grimp = pytest.importorskip("grimp", reason="grimp comes with import-linter")
    graph = grimp.build_graph(*PACKAGES, cache_dir=None, exclude_type_checking_imports=True)
    return {m: set(graph.find_modules_directly_imported_by(m)) for m in graph.modules}


def _circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, found, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_circle_finder_finds_a_planted_circle():
    # the checker itself: a -> b -> c -> a is one circle; d -> a is none
    assert _circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _circles({"a": {"b"}, "b": set()}) == []
    assert _circles({"a": {"a"}}) == []          # a module importing itself is no circle


def test_no_circle_between_modules():
    assert _circles(_module_graph()) == []


def _local_imports(path: Path):
    """(line, function name, has a start-up comment) of every import inside a
    function of ``path``; the comment may stand on the import's line, on the
    lines just above it, or above the first of a run of local imports."""
    text = path.read_text(encoding="utf-8")
    lines = text.splitlines()
    tree = ast.parse(text)
    # a module whose header (before its first def or class) has a "# start-up:"
    # comment keeps all its imports local on purpose (the mm5 commands: help
    # and argument errors import no emulator)
    first_def = min((n.lineno for n in tree.body
                     if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))),
                    default=len(lines) + 1)
    whole_module = any(line.lstrip().startswith("#") and
                       any(word in line.lower() for word in STARTUP_WORDS)
                       for line in lines[:first_def - 1])
    for fn in ast.walk(tree):
        if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
            continue
        imports = [n for n in ast.walk(fn) if isinstance(n, (ast.Import, ast.ImportFrom))
                   and not (isinstance(n, ast.ImportFrom) and n.module == "__future__")]
        if not imports:
            continue
        # a comment anywhere from the def line down to the first local import
        first = min(n.lineno for n in imports)
        head = lines[fn.lineno - 1:first + max(0, max(n.end_lineno for n in imports) - first)]
        commented = any(word in line.lower() for line in head for word in STARTUP_WORDS
                        if "#" in line)
        for node in imports:
            yield node.lineno, fn.name, commented or whole_module


def test_function_local_imports_say_they_guard_start_up():
    unexplained = []
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            for line, name, commented in _local_imports(path):
                if not commented:
                    unexplained.append(f"{path.relative_to(ROOT)}:{line} in {name}()")
    assert not unexplained, ("function-local imports without a start-up comment "
                             "(hoist them to the module's top, or say why not):\n  "
                             + "\n  ".join(unexplained))


def test_the_local_import_check_sees_an_unexplained_import(tmp_path):
    sample = tmp_path / "sample.py"
    sample.write_text("def f():\n    import json\n    return json\n\n"
                      "def g():\n    # start-up: json only when asked\n    import json\n")
    found = list(_local_imports(sample))
    assert found == [(2, "f", False), (7, "g", True)]
    sample.write_text("# start-up: every import here waits for its command\nX = 1\n"
                      "def f():\n    import json\n")
    assert list(_local_imports(sample)) == [(4, "f", True)]
    sample.write_text("def f():\n    import json\n# start-up: too late, after a def\n")
    assert list(_local_imports(sample)) == [(2, "f", False)]
