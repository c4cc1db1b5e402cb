"""Each robot's navigation-function direction, for the whole swarm at once.

The one place the simulator builds and evaluates navigation functions: robot
``i`` follows the unit ``-grad phi_i`` of its own function (its goal, its
``k``), zero at its goal.
"""

from __future__ import annotations

import numpy as np

import navfn
from topo import SphereWorld

__all__ = ["GoalField"]


class GoalField:
    """Navigation-function directions of ``n`` robots (one function each).

    Uses :class:`navfn.NavigationFunctions` (one vectorized call) when the
    installed ``navfn`` has it, else one :class:`navfn.NavigationFunction`
    per robot.

    Parameters
    ----------
    world : topo.SphereWorld
    goals : ndarray, shape (n, 2)
    ks : ndarray, shape (n,)

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    >>> f = GoalField(w, np.array([[-5.0, 0], [0, 5]]), np.array([2.0, 3.0]))
    >>> (f.direction(np.array([[0.0, 0], [0, 5]])).round(6) + 0.0).tolist()
    [[-1.0, 0.0], [0.0, 0.0]]
    """

    def __init__(self, world: SphereWorld, goals: np.ndarray, ks: np.ndarray) -> None:
        self.world = world
        self.goals = np.asarray(goals, float).reshape(-1, 2)
        self.ks = np.broadcast_to(np.asarray(ks, float), (len(self.goals),))
        batched = getattr(navfn, "NavigationFunctions", None)
        self._batched = None if batched is None else batched(world, self.goals, self.ks)
        self._each = None
        if self._batched is None:
            self._each = [
                navfn.NavigationFunction(world, g, k)
                for g, k in zip(self.goals, self.ks, strict=True)
            ]

    def direction(self, points: np.ndarray) -> np.ndarray:
        """Row ``i``: unit ``-grad phi_i(points[i])`` (0 at the goal), (n, 2)."""
        if self._batched is not None:
            return np.asarray(self._batched.direction(points), float)
        return np.array(
            [nf.direction(p) for nf, p in zip(self._each, points, strict=True)]
        ).reshape(-1, 2)
