# SPDX-License-Identifier: BSD-3-Clause
"""The shape of the Python package: the import graph of python/touchless (parsed with ast,
nothing imported) has no cycle, and no library module imports the command line."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "python" / "touchless"


def _modules(root: Path) -> dict[str, Path]:
    """Dotted module name -> file, for every .py file of the package (and the .pyi stub of
    a compiled module such as touchless._core)."""
    out = {}
    for p in sorted(root.rglob("*.py*")):
        if p.suffix not in (".py", ".pyi") or (p.suffix == ".pyi" and p.with_suffix(".py").exists()):
            continue
        parts = list(p.relative_to(root.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = p
    return out


def _is_type_checking(node: ast.If) -> bool:
    t = node.test
    return (isinstance(t, ast.Name) and t.id == "TYPE_CHECKING") or (
        isinstance(t, ast.Attribute) and t.attr == "TYPE_CHECKING"
    )


def _imports(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The package modules that module ``name`` imports anywhere (function bodies
    included), except under ``if TYPE_CHECKING:``. ``from X import y`` is an edge to X.y
    when that is a module, else to X."""
    is_pkg = path.name == "__init__.py"
    package = name if is_pkg else name.rpartition(".")[0]
    edges: set[str] = set()

    def visit(node: ast.AST) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and _is_type_checking(child):
                for n in child.orelse:
                    visit(n)
                continue
            if isinstance(child, ast.Import):
                for a in child.names:
                    if a.name in modules:
                        edges.add(a.name)
            elif isinstance(child, ast.ImportFrom):
                if child.level:
                    base = package.split(".")
                    base = base[: len(base) - (child.level - 1)]
                    target = ".".join(base + ([child.module] if child.module else []))
                else:
                    target = child.module or ""
                for a in child.names:
                    sub = f"{target}.{a.name}"
                    if sub in modules:
                        edges.add(sub)
                    elif target in modules:
                        edges.add(target)
            visit(child)

    visit(ast.parse(path.read_text(), str(path)))
    edges.discard(name)
    return edges


def import_graph(root: Path = PACKAGE) -> dict[str, set[str]]:
    modules = _modules(root)
    return {name: _imports(name, path, modules) for name, path in modules.items()}


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of the directed graph as a list of nodes (first repeated last), or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def dfs(u: str) -> list[str] | None:
        state[u] = 1
        stack.append(u)
        for v in sorted(graph.get(u, ())):
            if state.get(v) == 1:
                return [*stack[stack.index(v) :], v]
            if v not in state and (c := dfs(v)) is not None:
                return c
        stack.pop()
        state[u] = 2
        return None

    for u in sorted(graph):
        if u not in state and (c := dfs(u)) is not None:
            return c
    return None


def test_cycle_finder_finds_cycles():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None
    assert find_cycle({"a": {"a2"}, "a2": {"b"}, "b": {"a2"}}) == ["a2", "b", "a2"]


def test_graph_sees_relative_and_lazy_imports(tmp_path):
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("from .a import f\n")
    (pkg / "a.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from . import b\n\ndef f():\n    from .sub import g\n"
    )
    (pkg / "b.py").write_text("import pkg.a\n")
    (pkg / "sub" / "__init__.py").write_text("from .. import b\nfrom ..a import f\n")
    g = import_graph(pkg)
    assert g == {"pkg": {"pkg.a"}, "pkg.a": {"pkg.sub"}, "pkg.b": {"pkg.a"}, "pkg.sub": {"pkg.b", "pkg.a"}}
    assert find_cycle(g) == ["pkg.a", "pkg.sub", "pkg.a"]


def test_no_import_cycle():
    graph = import_graph()
    assert {"touchless", "touchless.cli", "touchless.sweep.table", "touchless.studies.cone"} <= set(graph)
    assert find_cycle(graph) is None


def test_library_never_imports_the_command_line():
    graph = import_graph()
    offenders = {
        m: sorted(t for t in targets if t == "touchless.cli" or t.startswith("touchless.cli."))
        for m, targets in graph.items()
        if not (m == "touchless.cli" or m.startswith("touchless.cli.") or m == "touchless.__main__")
    }
    assert {m: t for m, t in offenders.items() if t} == {}


def test_packages_split_as_described():
    graph = import_graph()
    for name in ("plan", "metrics", "table", "runner"):
        assert f"touchless.sweep.{name}" in graph
    for name in ("cone", "cm_error", "levels", "scaling", "_common"):
        assert f"touchless.studies.{name}" in graph
    for name in ("_common", "run", "sweep", "study", "check_model", "view"):
        assert f"touchless.cli.{name}" in graph
    assert "touchless.studies" in graph["touchless.paper"] or "touchless.studies._common" in graph["touchless.paper"]


#: The modules whose files must be written through sweep.table.atomic_write.
ATOMIC_SCOPE = ("touchless.sweep", "touchless.studies", "touchless.cli", "touchless.paper", "touchless.plotting")


def test_one_atomic_write_helper():
    """Every write of a file in the sweep and studies packages, the command line, the paper
    and the figures goes through sweep.table.atomic_write: no other os.replace there, and
    each of those modules that saves files uses the helper."""
    users, writers = [], []
    for name, path in sorted(_modules(PACKAGE).items()):
        if not name.startswith(ATOMIC_SCOPE):
            continue
        text = path.read_text()
        if "os.replace(" in text:
            users.append(name)
        if "atomic_write(" in text:
            writers.append(name)
    assert users == ["touchless.sweep.table"]
    for name in ("touchless.sweep.runner", "touchless.sweep.table", "touchless.studies._common", "touchless.paper",
                 "touchless.plotting", "touchless.cli.run", "touchless.cli._common"):  # fmt: skip
        assert name in writers, name


def test_console_script_and_module_entry_points():
    for cmd in (
        [sys.executable, "-m", "touchless", "--help"],
        [str(Path(sys.executable).parent / "touchless"), "--help"],
    ):
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
        assert out.returncode == 0, out.stderr
        for command in ("list", "run", "plot", "paper", "sweep", "check-model", "study", "view"):
            assert command in out.stdout


@pytest.mark.parametrize("module", ["touchless.sweep", "touchless.studies", "touchless.paper", "touchless.validity"])
def test_library_modules_import_without_the_cli(module):
    code = (
        f"import sys, importlib; importlib.import_module({module!r}); "
        "print(any(m.startswith('touchless.cli') for m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"
