"""swarmlink.analysis: scenarios, potentials, simulation, reports and the CLI."""

from .control import *  # noqa: F403
from .direction import *  # noqa: F403
from .families import *  # noqa: F403
from .potentials import *  # noqa: F403
from .report import *  # noqa: F403
from .scenario import *  # noqa: F403
from .simulation import *  # noqa: F403
from .study import *  # noqa: F403
from .summary import *  # noqa: F403
