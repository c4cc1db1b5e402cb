"""swarmlink.topo: worlds, links, swept link checks and homotopy.

``topo`` imports no other swarmlink package.  ``topo.__all__`` is the union
of the modules' ``__all__``; the input helpers ``as_points`` and ``as_path``
(used by ``navfn`` and ``analysis``) are importable from their modules,
``topo.worlds`` and ``topo.crossing``, and are not part of it.
"""

from types import ModuleType as _ModuleType

from .crossing import *  # noqa: F403
from .cuts import *  # noqa: F403
from .cycle_report import *  # noqa: F403
from .cycles import *  # noqa: F403
from .errors import *  # noqa: F403
from .events import *  # noqa: F403
from .homotopy import *  # noqa: F403
from .links import *  # noqa: F403
from .predicates import *  # noqa: F403
from .segments import *  # noqa: F403
from .words import *  # noqa: F403
from .worlds import *  # noqa: F403
from .worlds import as_points  # noqa: F401  (not public: kept for old imports)

# the public submodules (bound by the imports above), in name order; a name
# re-exported by two modules counts once
_MODULES = [
    v
    for k, v in sorted(globals().items())
    if isinstance(v, _ModuleType) and k[0] != "_"
]
__all__ = list(dict.fromkeys(name for mod in _MODULES for name in mod.__all__))
