"""topo's namespace: modules stay modules; input helpers are not public."""

import importlib
import pkgutil
import types

import topo


def test_submodules_are_not_shadowed_and_all_is_exact():
    for m in pkgutil.iter_modules(topo.__path__):
        if m.name.startswith("_"):
            continue
        assert isinstance(getattr(topo, m.name), types.ModuleType), m.name
        mod = importlib.import_module(f"topo.{m.name}")
        for name in getattr(mod, "__all__", []):
            assert getattr(topo, name) is getattr(mod, name)
    assert "as_points" not in topo.__all__ and "as_path" not in topo.__all__
    assert len(set(topo.__all__)) == len(topo.__all__)
    assert all(hasattr(topo, name) for name in topo.__all__)
