"""Batched Dormand–Prince integration of many trajectories (private).

* :mod:`.solve` -- :func:`solve_batch`, the integrator loop;
* :mod:`.dopri` -- the 5(4) pair's coefficients, dense output, first step;
* :mod:`.events` -- event options and their location on the dense output;
* :mod:`.result` -- :class:`BatchResult` and :data:`STATUS_MESSAGES`.
"""

from .result import STATUS_MESSAGES, BatchResult
from .solve import solve_batch

__all__ = ["BatchResult", "STATUS_MESSAGES", "solve_batch"]
