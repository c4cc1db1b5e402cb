"""swarmlink.topo: worlds, links, swept link checks and homotopy.

``topo`` imports no other swarmlink package.  ``topo.__all__`` is the union
of the modules' ``__all__``; the input helpers ``as_points`` and ``as_path``
(used by ``navfn`` and ``analysis``) are importable from their modules,
``topo.worlds`` and ``topo.crossing``, and are not part of it.
"""

from . import (
    crossing,
    cuts,
    cycle_report,
    cycles,
    errors,
    events,
    homotopy,
    links,
    predicates,
    segments,
    words,
    worlds,
)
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

__all__ = list(
    dict.fromkeys(  # a name re-exported by two modules counts once
        name
        for mod in (
            crossing,
            cuts,
            cycle_report,
            cycles,
            errors,
            events,
            homotopy,
            links,
            predicates,
            segments,
            words,
            worlds,
        )
        for name in mod.__all__
    )
)
