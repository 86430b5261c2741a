"""The layout is the design: no import cycles, and dependencies point one way.

api (interfaces) -> api.service -> missions -> optimizer.studies -> optimizer.control ->
optimizer (planning) -> optimizer.shaping -> models. Every import counts, also those inside
functions (a lazy import is still a dependency); only ``if TYPE_CHECKING:`` blocks, which
never run, are left out. docs/architecture.md draws the same picture.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("models", "optimizer", "missions", "api", "benchmarks")
INTERFACES = ("api.cli", "api.http", "api.exports", "api.plot", "api.batch_plot", "api.parsing")

# (module prefix, layer): the longest matching prefix decides; higher layers may import lower ones
LAYERS: tuple[tuple[str, int], ...] = (
    ("models", 0),
    ("optimizer.shaping", 1),
    ("optimizer", 2),
    ("optimizer.control", 3),
    ("optimizer.studies", 4),
    ("missions", 5),
    ("api.service", 6),
    ("api", 7),
    ("benchmarks", 7),
)


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def project_modules() -> dict[str, Path]:
    """Every module of the project's packages by dotted name."""
    out: dict[str, Path] = {}
    for pkg in PACKAGES:
        for path in (ROOT / pkg).rglob("*.py"):
            out[_module_name(path)] = path
    return out


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or \
        (isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _imports(tree: ast.AST) -> Iterator[tuple[str, tuple[str, ...]]]:
    """(module, names) of every import that can run, skipping ``if TYPE_CHECKING:`` bodies."""
    stack: list[ast.AST] = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            stack.extend(node.orelse)
            continue
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, ()
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module, tuple(a.name for a in node.names)
        stack.extend(ast.iter_child_nodes(node))


def import_graph() -> dict[str, set[str]]:
    """Module -> the project modules it imports (``from pkg import sub`` counts as pkg.sub)."""
    mods = project_modules()
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for name, path in mods.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for target, names in _imports(tree):
            if target.split(".")[0] not in PACKAGES:
                continue
            subs = [f"{target}.{n}" for n in names if f"{target}.{n}" in mods]
            if subs:
                graph[name].update(subs)
            if len(subs) < len(names) or not names:
                mod = target
                while mod not in mods and "." in mod:
                    mod = mod.rsplit(".", 1)[0]
                if mod in mods:
                    graph[name].add(mod)
        graph[name].discard(name)
    return graph


def strongly_connected(graph: dict[str, set[str]]) -> list[list[str]]:
    """Tarjan's strongly connected components of more than one module."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on: set[str] = set()
    stack: list[str] = []
    out: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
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
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def layer(module: str) -> int:
    best, rank = "", -1
    for prefix, r in LAYERS:
        if (module == prefix or module.startswith(prefix + ".")) and len(prefix) > len(best):
            best, rank = prefix, r
    assert rank >= 0, f"{module} belongs to no layer"
    return rank


def test_the_checker_finds_a_cycle_and_a_layer_violation() -> None:
    """The checks themselves: a planted cycle is found; layers are ranked as documented."""
    assert strongly_connected({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert strongly_connected({"a": {"b"}, "b": set()}) == []
    assert layer("models.vehicles.muv") < layer("optimizer.shaping.legs") < layer("optimizer.planner") \
        < layer("optimizer.control.mpc") < layer("optimizer.studies.thruster_study") < layer("missions.build") \
        < layer("api.service.planning") < layer("api.cli")


def test_no_import_cycles() -> None:
    cycles = strongly_connected(import_graph())
    assert cycles == [], "import cycles between modules: " + "; ".join(" <-> ".join(c) for c in cycles)


def test_dependencies_point_one_way() -> None:
    bad = [f"{a} (layer {layer(a)}) imports {b} (layer {layer(b)})"
           for a, targets in import_graph().items() for b in sorted(targets) if layer(b) > layer(a)]
    assert bad == [], "\n".join(bad)


@pytest.mark.parametrize("prefix", ["api.service", "benchmarks"])
def test_the_service_and_the_benchmarks_use_no_interface_code(prefix: str) -> None:
    bad = [f"{a} imports {b}" for a, targets in import_graph().items() if a.startswith(prefix)
           for b in sorted(targets) if any(b == i or b.startswith(i + ".") for i in INTERFACES)]
    assert bad == [], "\n".join(bad)


def test_interfaces_reach_the_planner_only_through_the_service() -> None:
    bad = [f"{a} imports {b}" for a, targets in import_graph().items()
           if any(a == i or a.startswith(i + ".") for i in INTERFACES)
           for b in sorted(targets) if b.split(".")[0] in ("optimizer", "missions")]
    assert bad == [], "\n".join(bad)


def test_models_know_nothing_of_planning() -> None:
    bad = [f"{a} imports {b}" for a, targets in import_graph().items() if a.startswith("models")
           for b in sorted(targets) if not b.startswith("models")]
    assert bad == [], "\n".join(bad)
