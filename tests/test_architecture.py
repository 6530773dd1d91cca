"""The package structure of docs/architecture.md: no import circle between modules, and the
allowed directions between packages (oat_teleop imports neither oat_envs nor collect, ...).

The module import graph is read from the source (every `import` / `from ... import`, also
inside functions and `if TYPE_CHECKING:`: a lazy import is still a dependency), not from what
happens to be imported at run time. `from pkg import name` is an edge to `pkg.name` when that
is a module, else to `pkg`. Importing `a.b` also runs `a/__init__.py`, but that implicit edge
is not counted (every re-exporting `__init__` would otherwise be a "circle").
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("oat_teleop", "oat_envs", "collect", "gym_oat")

# package -> packages of this repo it must never import (docs/architecture.md, "What may
# import what"). benchmarks/ and tests/ may import everything.
FORBIDDEN: dict[str, tuple[str, ...]] = {
    "oat_teleop": ("oat_envs", "collect", "gym_oat"),
    "oat_envs": ("oat_teleop", "collect", "gym_oat"),
    "gym_oat": ("oat_teleop", "collect"),
}


def module_files(root: Path, packages: tuple[str, ...]) -> dict[str, Path]:
    """{dotted module name: file} for every .py file of the packages under `root`."""
    out = {}
    for pkg in packages:
        for f in sorted((root / pkg).rglob("*.py")):
            parts = list(f.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = f
    return out


def import_graph(root: Path, packages: tuple[str, ...]) -> dict[str, set[str]]:
    """{module: the modules of `packages` it imports} (see the module docstring)."""
    files = module_files(root, packages)
    graph: dict[str, set[str]] = {m: set() for m in files}
    for mod, path in files.items():
        is_pkg = path.name == "__init__.py"
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:  # relative: from the package that holds `mod`
                    pkg = mod.split(".") if is_pkg else mod.split(".")[:-1]
                    pkg = pkg[: len(pkg) - (node.level - 1)]
                    base = ".".join(pkg + ([base] if base else []))
                targets = [
                    f"{base}.{a.name}" if f"{base}.{a.name}" in files else base for a in node.names
                ]
            for t in targets:
                # `import a.b.c` where only `a.b` is ours as a module: the longest known prefix.
                while t and t not in files:
                    t = t.rpartition(".")[0]
                if t and t != mod:
                    graph[mod].add(t)
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import circle as [m0, m1, ..., m0], or None when the graph is acyclic."""
    state: dict[str, int] = {}  # 1 = on the current path, 2 = done
    path: list[str] = []

    def visit(m: str) -> list[str] | None:
        state[m] = 1
        path.append(m)
        for n in sorted(graph.get(m, ())):
            if state.get(n) == 1:
                return path[path.index(n) :] + [n]
            if n not in state and (c := visit(n)):
                return c
        path.pop()
        state[m] = 2
        return None

    for m in sorted(graph):
        if m not in state and (c := visit(m)):
            return c
    return None


def strongly_connected(graph: dict[str, set[str]]) -> list[set[str]]:
    """The strongly connected components (Tarjan): modules that import each other, directly
    or through others, share one; a component of two or more modules is an import circle."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[set[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.add(w)
                if w == v:
                    break
            out.append(comp)

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


# ---------------------------------------------------------------------- the checker itself


def _write(root: Path, files: dict[str, str]) -> None:
    for rel, text in files.items():
        p = root / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)


def test_the_checker_finds_a_lazy_circle_and_a_type_checking_circle(tmp_path):
    """A planted circle through a function-level import and one through `TYPE_CHECKING` are
    found; the same package without them is acyclic (so the real check can fail)."""
    _write(
        tmp_path,
        {
            "pkg/__init__.py": "from pkg.a import A\n",
            "pkg/a.py": "from pkg import b\nA = 1\n",
            "pkg/b.py": "def f():\n    from pkg.c import C\n    return C\n",
            "pkg/c.py": "from .a import A\nC = A\n",
            "pkg/sub/__init__.py": "",
            "pkg/sub/x.py": (
                "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from pkg.sub.y import Y\n"
            ),
            "pkg/sub/y.py": "import pkg.sub.x\nY = 2\n",
        },
    )
    graph = import_graph(tmp_path, ("pkg",))
    assert graph["pkg.a"] == {"pkg.b"} and graph["pkg.c"] == {"pkg.a"}
    assert graph["pkg"] == {"pkg.a"}  # `from pkg.a import A`: A is a name, the edge is pkg.a
    cycle = find_cycle(graph)
    assert cycle is not None and cycle[0] == cycle[-1]
    assert set(cycle) in ({"pkg.a", "pkg.b", "pkg.c"}, {"pkg.sub.x", "pkg.sub.y"})
    graph["pkg.c"].clear()
    assert set(find_cycle(graph)) == {"pkg.sub.x", "pkg.sub.y"}
    assert sorted(map(sorted, (c for c in strongly_connected(graph) if len(c) > 1))) == [
        ["pkg.sub.x", "pkg.sub.y"]
    ]
    graph["pkg.sub.y"].clear()
    assert find_cycle(graph) is None
    assert all(len(c) == 1 for c in strongly_connected(graph))


# ---------------------------------------------------------------------- the repository


@pytest.fixture(scope="module")
def graph() -> dict[str, set[str]]:
    return import_graph(ROOT, PACKAGES)


def test_the_graph_covers_the_packages(graph):
    # A sanity check that the walk found the code (an empty graph is trivially acyclic).
    assert {"oat_envs.env", "oat_envs.tasks", "oat_teleop.pipeline", "collect.cli"} <= set(graph)
    assert "oat_envs.tasks" in graph["oat_envs.env"]


# Circles that exist today and are to go, each with who removes it. The test fails on any
# other circle, and on a listed one that has gone (then delete its line).
KNOWN_CIRCLES: dict[frozenset[str], str] = {
    frozenset({"oat_teleop.retarget.config", "oat_teleop.retarget.solver"}): (
        "RetargetConfig.build imports the solver lazily, the solver imports the config: "
        "the retargeting split (issue 14)"
    ),
}


def test_no_import_circle_between_modules(graph):
    """Every strongly connected set of modules (all the circles at once, not just the first)."""
    circles = {frozenset(c) for c in strongly_connected(graph) if len(c) > 1}
    new = [sorted(c) for c in circles - set(KNOWN_CIRCLES)]
    assert not new, f"import circles: {new}"
    gone = [sorted(c) for c in set(KNOWN_CIRCLES) - circles]
    assert not gone, f"these circles are gone: delete them from KNOWN_CIRCLES: {gone}"


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_packages_import_only_in_the_allowed_directions(graph, package):
    bad = sorted(
        f"{m} imports {t}"
        for m, targets in graph.items()
        if m.split(".")[0] == package
        for t in targets
        if t.split(".")[0] in FORBIDDEN[package]
    )
    assert not bad, f"{package} must not import {FORBIDDEN[package]}: {bad}"


def test_tasks_see_the_scene_protocol_not_the_env(graph):
    """Tasks and experts depend on `oat_envs.tasks.base.Scene`, never on the env module."""
    bad = sorted(
        m for m, t in graph.items() if m.startswith("oat_envs.tasks") and "oat_envs.env" in t
    )
    assert not bad, f"{bad} import oat_envs.env; use the Scene / ExpertScene protocols"
