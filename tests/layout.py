"""Import-graph checks shared by the packages' layout tests.

:func:`import_graph` reads a package's modules with :mod:`ast` (lazy,
in-function imports included) and :func:`import_circles` lists the circles
of that graph.  A package ``__init__`` sits above everything it imports, so
its own edges are left out; an import *of* a package ``__init__`` from one
of its modules is reported separately by :func:`imports_of_own_package`.
"""

from __future__ import annotations

import ast
from pathlib import Path


def _modules(pkg_dir: Path) -> dict[str, Path]:
    files = {}
    for p in pkg_dir.rglob("*.py"):
        parts = list(p.relative_to(pkg_dir.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        files[".".join(parts)] = p
    return files


def _imports(path: Path, name: str, top: str) -> set[str]:
    """Modules of package ``top`` that module ``name`` (file ``path``) imports."""
    tree = ast.parse(path.read_text())
    pkg = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.rsplit(".", node.level - 1)[0] if node.level > 1 else pkg
                if node.module:  # from .m import x (x may be a submodule)
                    out.add(f"{base}.{node.module}")
                    out |= {f"{base}.{node.module}.{a.name}" for a in node.names}
                else:  # from . import x
                    out |= {f"{base}.{a.name}" for a in node.names}
            elif node.module and node.module.split(".")[0] == top:
                out.add(node.module)
                out |= {f"{node.module}.{a.name}" for a in node.names}
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.split(".")[0] == top}
    return out


def import_graph(pkg_dir: Path) -> tuple[dict[str, set[str]], dict[str, Path]]:
    """``(graph, files)``: module -> the package's modules it imports."""
    files = _modules(pkg_dir)
    top = pkg_dir.name
    graph = {
        m: {d for d in _imports(p, m, top) if d in files} for m, p in files.items()
    }
    return graph, files


def import_circles(pkg_dir: Path) -> list[str]:
    """Every import circle among the modules of a package, as ``a -> b -> a``."""
    graph, files = import_graph(pkg_dir)
    graph = {m: d for m, d in graph.items() if files[m].name != "__init__.py"}
    state: dict[str, int] = {}
    found: list[str] = []

    def visit(m: str, stack: list[str]) -> None:
        if state.get(m) == 2:
            return
        if state.get(m) == 1:
            found.append(" -> ".join([*stack, m]))
            return
        state[m] = 1
        for d in sorted(graph.get(m, ())):
            visit(d, [*stack, m])
        state[m] = 2

    for m in sorted(graph):
        visit(m, [])
    return found


def imports_of_own_package(pkg_dir: Path) -> list[str]:
    """Modules that import an ``__init__`` of a package that contains them."""
    graph, files = import_graph(pkg_dir)
    bad = []
    for m, deps in graph.items():
        if files[m].name == "__init__.py":
            continue
        for d in deps:
            if files[d].name == "__init__.py" and m.startswith(d + "."):
                bad.append(f"{m} imports {d}")
    return sorted(bad)
