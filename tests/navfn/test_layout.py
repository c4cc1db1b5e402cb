"""navfn's layout: every ``navfn.<module>`` is a module, and no import circles."""

from __future__ import annotations

import importlib
import pkgutil
import types
from pathlib import Path

import navfn

from ..layout import import_circles, import_graph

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


def test_no_import_circles():
    # lazy imports included; the checker is shared (tests/layout.py)
    assert import_circles(PKG) == []
    graph, _ = import_graph(PKG)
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
