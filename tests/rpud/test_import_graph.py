"""The house (../shared/STYLE.md): the import graph of the five packages has no cycle, a stage
never imports another stage or the rpud floor (shared leaves excepted), and no module outside
tests/ is over 600 lines. Imports are read from the source (lazy imports inside functions count)."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PKGS = ("rpud", "transducer", "impact", "rotary", "chips")
STAGES = PKGS[1:]
# modules that import nothing of the project and may be used by every stage (STYLE.md); "rpud"
# is the package's __init__ (it only sets the numba threading layer), which `from rpud import
# npz` runs
LEAVES = {"rpud", "rpud.fields", "rpud.npz", "rpud.io", "rpud.jitcache", "transducer.materials"}


def _modules() -> dict[str, Path]:
    mods = {}
    for pkg in PKGS:
        for f in sorted((ROOT / pkg).rglob("*.py")):
            parts = f.relative_to(ROOT).with_suffix("").parts
            mods[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = f
    return mods


def _targets(cur: str, node, mods) -> list[str]:
    if isinstance(node, ast.Import):
        names = [a.name for a in node.names]
    else:
        base = cur.split(".")
        if node.level:
            keep = len(base) - node.level + (1 if mods[cur].name == "__init__.py" else 0)
            prefix = ".".join(base[:keep] + ([node.module] if node.module else []))
        else:
            prefix = node.module or ""
        names = [prefix] + [f"{prefix}.{a.name}" for a in node.names]
    out = []
    for t in names:
        while t and t not in mods:
            t = t.rpartition(".")[0]
        if t and t != cur:
            out.append(t)
    return out


def import_graph() -> dict[str, set[str]]:
    """module -> project modules it imports (a package's __init__ counts as the package)."""
    mods = _modules()
    graph = {}
    for name, f in mods.items():
        deps = set()
        for node in ast.walk(ast.parse(f.read_text(), str(f))):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                deps.update(_targets(name, node, mods))
        graph[name] = deps
    return graph


def cycles(graph: dict[str, set[str]], skip_init: bool = True) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan, iterative).
    `skip_init`: edges into a package __init__ are not followed (importing a sibling through
    its package namespace is how a package exposes its API; the house check does the same)."""
    mods = _modules()
    edges = {v: [w for w in ws if not (skip_init and mods[w].name == "__init__.py")]
             for v, ws in graph.items()}
    index, low, on, stack, out, counter = {}, {}, set(), [], [], [0]
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(edges[root]))]
        index[root] = low[root] = counter[0]; counter[0] += 1
        stack.append(root); on.add(root)
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = counter[0]; counter[0] += 1
                    stack.append(w); on.add(w)
                    work.append((w, iter(edges[w])))
                elif w in on:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop(); on.discard(w); comp.append(w)
                    if w == v:
                        break
                if len(comp) > 1:
                    out.append(sorted(comp))
    return out


def test_cycle_finder_finds_a_planted_cycle():
    g = import_graph()
    a, b = "chips.metrics", "chips.output"
    planted = {**g, a: g[a] | {b}, b: g[b] | {a}}
    assert any({a, b} <= set(c) for c in cycles(planted))


def test_no_import_cycle():
    assert cycles(import_graph()) == []


@pytest.mark.parametrize("stage", STAGES)
def test_stage_imports_no_other_stage_and_not_the_floor(stage):
    bad = []
    for mod, deps in import_graph().items():
        if mod.split(".")[0] != stage:
            continue
        for d in deps:
            top = d.split(".")[0]
            if top != stage and d not in LEAVES:
                bad.append(f"{mod} -> {d}")
    assert bad == []


def test_no_module_over_600_lines():
    long = {str(f.relative_to(ROOT)): n for f in _modules().values()
            if (n := sum(1 for _ in f.open())) > 600}
    assert long == {}


def test_leaves_import_nothing_of_the_project():
    """The shared leaves stay leaves: they import only one another (a leaf that imported a stage
    or the floor would let every stage reach it through the leaf)."""
    g = import_graph()
    assert {leaf: sorted(g[leaf] - LEAVES) for leaf in LEAVES if g[leaf] - LEAVES} == {}
