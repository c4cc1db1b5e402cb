"""navfn's layout: every ``navfn.<module>`` is a module, and no import circles."""

from __future__ import annotations

import ast
import importlib
import pkgutil
import types
from pathlib import Path

import navfn

PKG = Path(navfn.__file__).parent


def _modules():
    return [m.name for m in pkgutil.walk_packages([str(PKG)], "navfn.")]


def test_every_submodule_attribute_is_a_module():
    # the bug of issue 8: navfn.validity (the function) shadowed its module
    for name in _modules():
        mod = importlib.import_module(name)
        assert isinstance(mod, types.ModuleType)
        parent, _, last = name.rpartition(".")
        attr = getattr(importlib.import_module(parent), last)
        assert isinstance(attr, types.ModuleType), f"{name} is shadowed by {attr!r}"
    assert navfn.k.auto_k is navfn.auto_k and callable(navfn.validity)


def _imports(path: Path, name: str) -> set[str]:
    """navfn modules imported by a module, lazy (in-function) imports included."""
    tree = ast.parse(path.read_text())
    pkg = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.rsplit(".", node.level - 1)[0] if node.level > 1 else pkg
                if node.module:
                    out.add(f"{base}.{node.module}")
                else:  # from . import x
                    out |= {f"{base}.{a.name}" for a in node.names}
            elif node.module and node.module.startswith("navfn"):
                out.add(node.module)
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("navfn")}
    return out


def test_no_import_circles():
    files = {}
    for p in PKG.rglob("*.py"):
        rel = p.relative_to(PKG.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        files[".".join(parts)] = p
    graph = {m: {d for d in _imports(p, m) if d in files} for m, p in files.items()}
    # the package __init__ files sit above everything they import
    graph = {m: d for m, d in graph.items() if files[m].name != "__init__.py"}
    state: dict[str, int] = {}

    def visit(m, stack):
        if state.get(m) == 2:
            return
        assert state.get(m) != 1, "import circle: " + " -> ".join([*stack, m])
        state[m] = 1
        for d in sorted(graph.get(m, ())):
            visit(d, [*stack, m])
        state[m] = 2

    for m in sorted(graph):
        visit(m, [])
    # the value type depends on nothing above its kernel
    assert graph["navfn.function"] <= {"navfn._kernels"}


def test_public_names_of_the_contract():
    # the names the analysis package codes against (contracts of issue 8)
    names = (
        "NavigationFunction NavigationFunctions FlowStatus FlowResult trace_flows "
        "trace_separatrices flow_path flow_paths stable_manifold separatrices "
        "separatrices_many crosses_separatrix validity ValidityResult "
        "critical_points find_critical_points CriticalPoint k_bound "
        "valid_k_intervals k_transitions auto_k auto_function KScan KTransition"
    ).split()
    assert set(names) <= set(navfn.__all__)
    assert len(set(navfn.__all__)) == len(navfn.__all__)
    assert all(hasattr(navfn, n) for n in navfn.__all__)
