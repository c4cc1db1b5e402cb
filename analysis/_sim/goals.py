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

    One vectorized call of :class:`navfn.NavigationFunctions` per tick.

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
        self.functions = navfn.NavigationFunctions(world, self.goals, self.ks)

    def direction(self, points: np.ndarray) -> np.ndarray:
        """Row ``i``: unit ``-grad phi_i(points[i])`` (0 at the goal), (n, 2)."""
        return np.asarray(self.functions.direction(points), float)
