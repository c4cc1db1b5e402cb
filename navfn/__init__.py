"""swarmlink.navfn: Rimon–Koditschek navigation functions (imports ``topo`` only).

Public modules: :mod:`navfn.function` (``NavigationFunction``,
``NavigationFunctions``), :mod:`navfn.critical`, :mod:`navfn.check` (validity
at one ``k``), :mod:`navfn.k` (everything over ``k``), :mod:`navfn.flow` and
:mod:`navfn.manifolds`; ``navfn.__all__`` is the union of theirs.  The
conventions for scalars, batches, None and NaN are in the README's navfn
section ("Conventions").
"""

import warnings as _warnings

from . import check, critical, flow, function, k, manifolds
from .check import *  # noqa: F403
from .critical import *  # noqa: F403
from .flow import *  # noqa: F403
from .function import *  # noqa: F403
from .k import *  # noqa: F403
from .manifolds import *  # noqa: F403

__all__ = [
    name
    for mod in (function, critical, check, k, flow, manifolds)
    for name in mod.__all__
]


def _deprecated_auto(cls, world, goal, **kwargs):
    """Deprecated: use :func:`navfn.auto_function` (removed in the next release)."""
    _warnings.warn(
        "NavigationFunction.auto is deprecated; use navfn.auto_function(world, goal)",
        DeprecationWarning,
        stacklevel=2,
    )
    return auto_function(world, goal, **kwargs)  # noqa: F405


# Attached here, above both modules, so that navfn.function imports nothing
# from navfn.k (no import circle).
NavigationFunction.auto = classmethod(_deprecated_auto)  # type: ignore[attr-defined]  # noqa: F405
