"""analysis's layout: every ``analysis.<module>`` is a module, not a shadowing name."""

from __future__ import annotations

import importlib
import pkgutil
import types
from pathlib import Path

import analysis


def test_every_submodule_attribute_is_a_module():
    # analysis.simulate (the function) used to shadow its module
    names = [
        m.name
        for m in pkgutil.walk_packages(
            [str(Path(analysis.__file__).parent)], "analysis."
        )
    ]
    assert "analysis.simulation" in names and "analysis._sim.loop" in names
    for name in names:
        importlib.import_module(name)
        parent, _, last = name.rpartition(".")
        attr = getattr(importlib.import_module(parent), last)
        assert isinstance(attr, types.ModuleType), f"{name} is shadowed by {attr!r}"
    assert callable(analysis.simulate)
    assert analysis.simulate is analysis.simulation.simulate
