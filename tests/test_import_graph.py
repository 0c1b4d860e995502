"""The package's imports point one way: no import cycle, and each layer imports only below it.

The graph is read from the source (``ast`` over every module of ``src/contactpatch``), with the
imports inside functions, the relative imports and those under ``if TYPE_CHECKING:`` (a type
named in an annotation is a dependency of design, even when it is not imported at run time).
An edge goes from a module to the module an import statement names: ``from a.b import c`` to
``a.b.c`` when that is a module, else to ``a.b``; ``import a.b`` to ``a.b``. The parent packages
that Python initialises on the way are not edges: a package's ``__init__`` importing its own
modules is not a cycle of design.

Layers (DESIGN.md, "Data flows one way"): parameters -> bench -> log table -> estimators ->
evaluate/report, and above them the studies, the runner and the command line.
"""

from __future__ import annotations

import ast
import importlib.util
from functools import cache
from pathlib import Path

import pytest

PACKAGE = "contactpatch"

_ABOVE_ESTIMATORS = ("evaluate", "studies", "runner", "live", "campaign", "cli")
_ALL_LAYERS = ("io", "tyre", "vehicle", "bench", "estimators", *_ABOVE_ESTIMATORS)
LAYERS_FORBIDDEN = {
    "conventions": _ALL_LAYERS,
    "errors": _ALL_LAYERS,
    "_jit": _ALL_LAYERS,
    "_cache": _ALL_LAYERS,
    "_lazy": _ALL_LAYERS,
    "io": ("tyre", "vehicle", "bench", "estimators", *_ABOVE_ESTIMATORS),
    "tyre": ("vehicle", "bench", "estimators", *_ABOVE_ESTIMATORS),
    "vehicle": ("bench", "estimators", *_ABOVE_ESTIMATORS),
    "bench": ("estimators", *_ABOVE_ESTIMATORS),
    "estimators": ("bench", *_ABOVE_ESTIMATORS),
    "evaluate": ("estimators", "bench", "studies", "runner", "live", "campaign", "cli"),
    "runner": ("bench", "evaluate", "studies", "live", "campaign", "cli"),
    "studies": ("live", "campaign", "cli"),
    "live": ("bench", "evaluate", "studies", "runner", "campaign", "cli"),
    "campaign": ("live", "cli"),
}
"""Sub-packages a layer must not import (not even inside a function): the bench makes truth
and never sees an estimator; the estimators never see the bench (truth) or what scores them;
evaluate scores tables and runs nothing; the online loop (live) runs the estimators' streaming
faces on a bus and sees neither the bench, the runner's batch plumbing nor what scores; the
campaign engine runs studies and the runner, and
only the command line sits above it; the foundation modules (conventions, errors, the numba
flags and cache folder, the lazy exports) import no layer."""

EVALUATE_MAY_IMPORT = ("contactpatch", "contactpatch._jit", "contactpatch.conventions",
                       "contactpatch.errors", "contactpatch.io", "contactpatch.evaluate")
"""What evaluate/ may import of the package: the package root (its version), the numba flags,
the conventions, the error type, the log-table readers and its own metric definitions."""


def _root() -> Path:
    spec = importlib.util.find_spec(PACKAGE)
    assert spec is not None and spec.submodule_search_locations, "contactpatch not importable"
    return Path(next(iter(spec.submodule_search_locations)))


@cache
def modules() -> dict[str, Path]:
    """Dotted module name -> source file, for every module of the package."""
    root = _root()
    out = {}
    for path in sorted(root.rglob("*.py")):
        parts = (PACKAGE, *path.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _import_nodes(tree: ast.AST):
    """Import statements of a module, at any depth."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Import | ast.ImportFrom):
            yield node


def _targets(name: str, node: ast.Import | ast.ImportFrom, known: dict[str, Path]) -> list[str]:
    """The package modules one import statement of module ``name`` names."""
    if isinstance(node, ast.Import):
        found = []
        for alias in node.names:
            target = alias.name
            while target and target not in known:  # import a.b.func is not valid, but a.b.c is
                target = target.rpartition(".")[0]
            if target:
                found.append(target)
        return found
    if node.level:
        is_package = known[name].name == "__init__.py"
        base = name.split(".")
        base = base[:len(base) - node.level + (1 if is_package else 0)]
        module = ".".join(base + ([node.module] if node.module else []))
    else:
        module = node.module or ""
    found = []
    for alias in node.names:
        sub = f"{module}.{alias.name}"
        if sub in known:
            found.append(sub)
        elif module in known:
            found.append(module)
    return found


@cache
def graph() -> dict[str, dict[str, int]]:
    """module -> {imported package module: first line number}."""
    known = modules()
    out: dict[str, dict[str, int]] = {}
    for name, path in known.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        edges: dict[str, int] = {}
        for node in _import_nodes(tree):
            for target in _targets(name, node, known):
                if target != name:
                    edges.setdefault(target, node.lineno)
        out[name] = edges
    return out


def strongly_connected(g: dict[str, dict[str, int]]) -> list[list[str]]:
    """Tarjan's strongly connected components with more than one member, each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    found: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in g.get(v, {}):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(g):
        if v not in index:
            visit(v)
    return sorted(found)


def _describe(comp: list[str], g: dict[str, dict[str, int]]) -> str:
    members = set(comp)
    edges = [f"    {a} -> {b} ({modules()[a].name}:{line})"
             for a in comp for b, line in sorted(g[a].items()) if b in members]
    return f"  cycle of {len(comp)}: {', '.join(comp)}\n" + "\n".join(edges)


def _layer(name: str) -> str | None:
    parts = name.split(".")
    return parts[1] if len(parts) > 1 else None


def test_the_graph_sees_function_level_imports():
    """The reader is checked on the package itself: evaluate.summary imports its siblings at
    the top; cli.estimate imports the scoring study only inside its evaluate command."""
    g = graph()
    assert "contactpatch.evaluate.forces" in g["contactpatch.evaluate.summary"]
    assert "contactpatch.studies.scoring" in g["contactpatch.cli.estimate"]
    assert len(modules()) > 50, sorted(modules())


def test_relative_imports_resolve_like_python():
    known = {"contactpatch": Path("__init__.py"), "contactpatch.a": Path("__init__.py"),
             "contactpatch.a.b": Path("b.py"), "contactpatch.a.c": Path("c.py"),
             "contactpatch.d": Path("d.py")}
    tree = ast.parse("from . import c\nfrom .c import f\nfrom .. import d\nfrom ..d import g\n")
    got = [_targets("contactpatch.a.b", n, known) for n in _import_nodes(tree)]
    assert sorted(map(tuple, got)) == sorted([("contactpatch.a.c",), ("contactpatch.a.c",),
                                              ("contactpatch.d",), ("contactpatch.d",)]), got
    tree = ast.parse("from .b import x\n")
    assert [_targets("contactpatch.a", n, known) for n in _import_nodes(tree)] == [
        ["contactpatch.a.b"]]


def test_cycle_finder_reports_every_cycle_with_its_members():
    g = {"a": {"b": 1}, "b": {"a": 2}, "c": {"d": 1}, "d": {"e": 1}, "e": {"c": 1}, "f": {"a": 1}}
    assert strongly_connected(g) == [["a", "b"], ["c", "d", "e"]]


def test_no_import_cycle():
    g = graph()
    cycles = strongly_connected(g)
    assert not cycles, f"{len(cycles)} import cycle(s):\n" + "\n".join(
        _describe(c, g) for c in cycles)


@pytest.mark.parametrize("layer", sorted(LAYERS_FORBIDDEN))
def test_layer_imports_nothing_above_it(layer):
    g = graph()
    bad = [f"  {a} -> {b} ({modules()[a].name}:{line})"
           for a, edges in sorted(g.items()) if _layer(a) == layer
           for b, line in sorted(edges.items()) if _layer(b) in LAYERS_FORBIDDEN[layer]]
    assert not bad, f"{layer}/ imports a layer above it:\n" + "\n".join(bad)


def test_evaluate_imports_only_io_conventions_errors_and_itself():
    g = graph()
    allowed = EVALUATE_MAY_IMPORT

    def ok(target: str) -> bool:
        return target == PACKAGE or any(target == a or target.startswith(a + ".")
                                        for a in allowed if a != PACKAGE)

    bad = [f"  {a} -> {b} ({modules()[a].name}:{line})"
           for a, edges in sorted(g.items()) if _layer(a) == "evaluate"
           for b, line in sorted(edges.items()) if not ok(b)]
    assert not bad, "evaluate/ imports beyond io, conventions, errors:\n" + "\n".join(bad)


def test_the_numba_cache_folder_follows_every_kernel_module(tmp_path):
    """contactpatch._jit.cache_dir() hashes every module that imports _jit: a changed formula
    file (a dependency numba's own cache check cannot see) gives another folder."""
    import shutil
    import subprocess
    import sys
    from pathlib import Path

    import contactpatch

    src = Path(contactpatch.__file__).parent
    copy = tmp_path / "contactpatch"
    shutil.copytree(src, copy, ignore=shutil.ignore_patterns("__pycache__"))
    code = "import contactpatch._jit as j; print(j.cache_dir())"
    env = {"PYTHONPATH": str(tmp_path), "NUMBA_CACHE_DIR": str(tmp_path / "cache"),
           "PATH": "/usr/bin:/bin"}

    def folder():
        return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                              text=True, check=True, timeout=120).stdout.strip()

    first = folder()
    assert first.startswith(str(tmp_path / "cache")) and first == folder()
    loads = copy / "vehicle" / "loads.py"
    loads.write_text(loads.read_text() + "\n# a change\n")
    assert folder() != first
