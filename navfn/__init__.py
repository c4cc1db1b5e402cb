"""swarmlink.navfn: Rimon–Koditschek navigation functions (imports ``topo`` only)."""

from .check import *  # noqa: F403
from .critical import *  # noqa: F403
from .flow import *  # noqa: F403
from .function import *  # noqa: F403
from .k import *  # noqa: F403
from .manifolds import *  # noqa: F403


def _deprecated_auto(cls, world, goal, **kwargs):
    """Deprecated: use :func:`navfn.auto_function` (removed in the next release)."""
    import warnings

    warnings.warn(
        "NavigationFunction.auto is deprecated; use navfn.auto_function(world, goal)",
        DeprecationWarning,
        stacklevel=2,
    )
    return auto_function(world, goal, **kwargs)  # noqa: F405


# Attached here, above both modules, so that navfn.function imports nothing
# from navfn.k (no import circle).
NavigationFunction.auto = classmethod(_deprecated_auto)  # type: ignore[attr-defined]  # noqa: F405
