"""Structure of the package: the import graph of src/elastoquincke and a light ``import elastoquincke``.

The graph is built from the source with :mod:`ast` (nothing is imported): a node per module
(``elastoquincke.x.y``; a package is its ``__init__``), an edge M → N for every ``import N`` /
``from N import …`` / ``from . import n`` in M that names a module of the package (``from P import
name`` with ``name`` a submodule of P counts as an edge to that submodule, otherwise to P). Blocks
under ``if TYPE_CHECKING:`` are skipped: they never run. Importing a submodule also runs its parent
packages' ``__init__``; that implicit edge is not drawn (every module would otherwise sit in a
cycle with a package that re-exports it).

Two graphs are checked:

* **top-level** imports only (module body, including ``try`` / ``if`` at module level): a cycle
  here is an import-time cycle, which breaks or half-initialises modules depending on which is
  imported first;
* **all** imports, also those inside functions and methods: the layering rule of
  ``docs/architecture.md`` ("arrows only point down"). A function-level import does not fail at
  import time, but a cycle through one still ties two layers together.

On failure the message lists every cycle found (one per strongly connected component).
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

import elastoquincke

PKG = "elastoquincke"
ROOT = Path(elastoquincke.__file__).resolve().parent

#: Third-party modules that ``import elastoquincke`` must not load (issue 10, "Done when").
HEAVY = ("matplotlib", "dask", "distributed", "pint", "numba", "h5py", "h5netcdf", "xarray", "scipy")


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join([PKG, *parts])] = path
    return out


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _imports(tree: ast.Module, top_level_only: bool):
    """Import nodes of a module, skipping ``if TYPE_CHECKING:`` bodies (and function bodies when
    ``top_level_only``)."""
    todo: list[ast.AST] = list(tree.body)
    while todo:
        node = todo.pop()
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
            continue
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            todo.extend(node.orelse)
            continue
        if top_level_only and isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            continue
        todo.extend(ast.iter_child_nodes(node))


def import_graph(top_level_only: bool) -> dict[str, set[str]]:
    mods = _modules()
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for name, path in mods.items():
        is_pkg = path.name == "__init__.py"
        package = name if is_pkg else name.rpartition(".")[0]
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for node in _imports(tree, top_level_only):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
                for t in targets:
                    while t and t not in mods:  # import a.b.c → the deepest module of ours
                        t = t.rpartition(".")[0]
                    if t.startswith(PKG):
                        graph[name].add(t)
                continue
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                src = ".".join(base + ([node.module] if node.module else []))
            else:
                src = node.module or ""
            if not src.startswith(PKG):
                continue
            for alias in node.names:
                sub = f"{src}.{alias.name}"
                tgt = sub if sub in mods else src
                while tgt and tgt not in mods:
                    tgt = tgt.rpartition(".")[0]
                if tgt and tgt != name:
                    graph[name].add(tgt)
    return graph


def find_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One cycle per strongly connected component with more than one module (Tarjan), or a self-loop."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    comps: list[list[str]] = []
    counter = [0]

    def strong(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1 or v in graph[v]:
                comps.append(sorted(comp))

    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10000))
    for v in sorted(graph):
        if v not in index:
            strong(v)
    cycles = []
    for comp in comps:
        members = set(comp)
        start = comp[0]
        # shortest path back to start inside the component (breadth first)
        prev = {start: None}
        frontier = [start]
        found = None
        while frontier and found is None:
            nxt = []
            for v in frontier:
                for w in sorted(graph[v] & members):
                    if w == start:
                        found = v
                        break
                    if w not in prev:
                        prev[w] = v
                        nxt.append(w)
                if found is not None:
                    break
            frontier = nxt
        path = [start]
        v = found
        while v is not None and v != start:
            path.append(v)
            v = prev[v]
        path = [start, *reversed(path[1:]), start]
        cycles.append(path)
    return cycles


def _describe(cycles: list[list[str]]) -> str:
    return "\n".join(" -> ".join(m.removeprefix(PKG + ".") for m in c) for c in cycles)


def test_graph_walker_finds_a_planted_cycle():
    g = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert find_cycles(g) == [["a", "b", "c", "a"]]
    assert find_cycles({"a": {"b"}, "b": set()}) == []


def test_import_graph_sees_known_edges():
    g = import_graph(top_level_only=True)
    assert f"{PKG}.params" in g[PKG]
    assert f"{PKG}.analysis.signals" in g[f"{PKG}.analysis.regimes"]
    assert f"{PKG}.simulation" not in g[PKG]  # lazy: __getattr__, not an import statement


def test_no_import_cycle_at_import_time():
    cycles = find_cycles(import_graph(top_level_only=True))
    assert not cycles, "import-time cycles (top-level imports):\n" + _describe(cycles)


def test_no_import_cycle_including_function_level_imports():
    cycles = find_cycles(import_graph(top_level_only=False))
    assert not cycles, "cycles through function-level imports (arrows must point down):\n" + _describe(cycles)


def test_import_elastoquincke_is_light():
    code = ("import sys, elastoquincke; "
            f"print(' '.join(sorted({{m.split('.')[0] for m in sys.modules}} & set({HEAVY!r}))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    loaded = out.stdout.split()
    assert not loaded, f"import elastoquincke loads {', '.join(loaded)}"


def test_front_door_names_are_real():
    names = ("Params", "Numerics", "simulate", "resume", "Result", "open_run", "simulate_minimal",
             "ParameterError", "load_toml", "__version__")
    for n in names:
        assert n in elastoquincke.__all__ and n in dir(elastoquincke), n
        assert getattr(elastoquincke, n) is not None
    from elastoquincke.params import ParameterError
    from elastoquincke.result import Result

    assert elastoquincke.Result is Result and elastoquincke.ParameterError is ParameterError
    assert issubclass(ParameterError, ValueError)
    with pytest.raises(AttributeError, match="no_such_name"):
        elastoquincke.no_such_name  # noqa: B018


def test_analysis_layer_depends_on_nothing_else_of_the_package():
    # elastoquincke.analysis is the bottom layer every model measures its runs with
    # (analysis/__init__.py): its modules import only each other and the leaf error module.
    g = import_graph(top_level_only=False)
    layer = f"{PKG}.analysis"
    out = {f"{m} -> {t}" for m, ts in g.items() if m == layer or m.startswith(layer + ".")
           for t in ts if not (t == layer or t.startswith(layer + ".") or t == f"{PKG}.errors")}
    assert not out, "analysis imports from outside its layer:\n" + "\n".join(sorted(out))


#: The layers of docs/architecture.md, bottom first: a module may import its own layer and the ones
#: below it, never one above (the rule "arrows only point down"). A module is placed by the longest
#: prefix of its dotted name found here.
LAYERS = [
    ("foundations", ["errors", "_version", "_files", "_json", "_signals", "numerics.registry",
                     "numerics._jit", "numerics.fd", "numerics.banded"]),
    ("parameters", ["params"]),
    ("analysis", ["analysis"]),
    ("result", ["result"]),
    ("physics", ["physics"]),
    ("numerics", ["numerics"]),
    ("run control and files", ["io", "simulation", "numerics.prescribed"]),
    ("theory", ["theory"]),
    ("minimal model", ["minimal"]),
    ("stability", ["stability"]),
    ("sweeps", ["sweep"]),
    ("thresholds", ["thresholds"]),
    ("figures", ["figures"]),
    ("explorer", ["explore"]),
    ("command line", ["cli", "__main__"]),
]


def _layer_of(module: str) -> int | None:
    if module == PKG:
        return len(LAYERS)  # the front door: lazy re-exports of everything
    rel = module[len(PKG) + 1:]
    best, best_len = None, -1
    for i, (_, prefixes) in enumerate(LAYERS):
        for pre in prefixes:
            if (rel == pre or rel.startswith(pre + ".")) and len(pre) > best_len:
                best, best_len = i, len(pre)
    return best


def test_every_module_has_a_layer_and_imports_point_down():
    # docs/architecture.md: "arrows only point down" — checked on every import, top-level or inside
    # a function (a lazy import is still a dependency).
    g = import_graph(top_level_only=False)
    unplaced = sorted(m for m in g if _layer_of(m) is None)
    assert not unplaced, "modules without a layer (add them to LAYERS and the docs):\n" + "\n".join(unplaced)
    up = sorted(f"{m} ({LAYERS[_layer_of(m)][0]}) -> {t} ({LAYERS[_layer_of(t)][0]})"
                for m, ts in g.items() if m != PKG for t in ts
                if t != PKG and _layer_of(t) is not None and _layer_of(t) > _layer_of(m))
    assert not up, "imports that point up:\n" + "\n".join(up)
