"""All three packages: no import circles, no module importing its own package.

Lazy (in-function) imports count: ``topo <- navfn <- analysis`` and, inside
each package, one direction only.  The checker itself is tested on a
synthetic package first.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from .layout import import_circles, imports_of_own_package

ROOT = Path(__file__).resolve().parents[1]


def _package(tmp_path: Path, files: dict[str, str]) -> Path:
    pkg = tmp_path / "pkg"
    for name, text in files.items():
        p = pkg / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
    return pkg


def test_checker_finds_lazy_circles_and_upward_imports(tmp_path):
    pkg = _package(
        tmp_path,
        {
            "__init__.py": "from .a import *\n",
            "a.py": "from . import b\n",
            "b.py": "def f():\n    from .sub import c\n",
            "sub/__init__.py": "",
            "sub/c.py": "def g():\n    import pkg.a\n    from pkg import b\n",
            "d.py": "def h():\n    import pkg\n",
        },
    )
    circles = import_circles(pkg)
    assert circles == [
        "pkg.a -> pkg.b -> pkg.sub.c -> pkg.a",
        "pkg.a -> pkg.b -> pkg.sub.c -> pkg.b",
    ]
    assert imports_of_own_package(pkg) == ["pkg.d imports pkg", "pkg.sub.c imports pkg"]
    clean = _package(
        tmp_path / "x", {"__init__.py": "", "a.py": "from . import b\n", "b.py": ""}
    )
    assert import_circles(clean) == [] and imports_of_own_package(clean) == []


@pytest.mark.parametrize("name", ["topo", "navfn", "analysis"])
def test_package_has_no_circles_and_no_upward_imports(name):
    assert import_circles(ROOT / name) == []
    assert imports_of_own_package(ROOT / name) == []


@pytest.mark.parametrize(
    ("name", "forbidden"), [("topo", {"navfn", "analysis"}), ("navfn", {"analysis"})]
)
def test_packages_import_one_way(name, forbidden):
    import ast

    for p in (ROOT / name).rglob("*.py"):
        for node in ast.walk(ast.parse(p.read_text())):
            mods = []
            if isinstance(node, ast.Import):
                mods = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
                mods = [node.module]
            assert not {m.split(".")[0] for m in mods} & forbidden, p
