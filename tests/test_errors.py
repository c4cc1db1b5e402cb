"""Every exception class swarmlink defines derives from ``topo.SwarmlinkError``."""

from __future__ import annotations

import importlib
import inspect
import pkgutil
from pathlib import Path

import pytest

import analysis
import navfn
import topo
from topo import SwarmlinkError


def _classes():
    for pkg in (topo, navfn, analysis):
        prefix = pkg.__name__ + "."
        for info in pkgutil.walk_packages([str(Path(pkg.__file__).parent)], prefix):
            mod = importlib.import_module(info.name)
            for _, obj in inspect.getmembers(mod, inspect.isclass):
                if obj.__module__ == info.name and issubclass(obj, BaseException):
                    yield obj


EXCEPTIONS = sorted(set(_classes()), key=lambda c: f"{c.__module__}.{c.__name__}")


def test_the_walk_finds_the_known_errors():
    names = {c.__name__ for c in EXCEPTIONS}
    assert {"SwarmlinkError", "ScenarioError", "SamplingError"} <= names


# Not errors a library caller sees: the CLI's click exception (printed as one
# line, exit 2) and the study's wall-clock alarm, a BaseException on purpose so
# that no ``except Exception`` in a trial swallows it.
EXEMPT = {"analysis._clikit.BadInput", "analysis._study.execute.TrialTimeout"}


@pytest.mark.parametrize("cls", EXCEPTIONS, ids=lambda c: c.__name__)
def test_derives_from_swarmlink_error(cls):
    name = f"{cls.__module__}.{cls.__name__}"
    if issubclass(cls, Warning) or name in EXEMPT:
        assert name not in EXEMPT or not issubclass(cls, SwarmlinkError)
        return
    assert issubclass(cls, SwarmlinkError), name
