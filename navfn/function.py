"""The Rimon–Koditschek navigation function of a sphere world.

For a sphere world (workspace disk ``(c0, R0)``, disk obstacles ``(c_j, r_j)``)
and a goal ``q_f`` in free space,

    phi(q) = gamma / (gamma**k + beta)**(1/k),
    gamma  = |q - q_f|**2,
    beta   = beta_0 * prod_j beta_j,
    beta_0 = R0**2 - |q - c0|**2,   beta_j = |q - c_j|**2 - r_j**2.

phi is 1.0 to the last bit almost everywhere once ``k`` is ~10 or more, so
everything is computed in the scale-free form

    psi = k log gamma - log beta,        phi**k = e**psi / (1 + e**psi),

with logs, ``log1p`` and softplus formulas.  phi is increasing in psi, so both
have the same critical points with the same Morse indices.
"""

from __future__ import annotations

import numpy as np

from topo.errors import InvalidWorldError
from topo.worlds import SphereWorld, as_points

from . import _kernels as _k

__all__ = ["NavigationFunction", "NavigationFunctions"]


class NavigationFunction:
    r"""Rimon–Koditschek navigation function ``phi`` of a sphere world.

    ``phi(q) = gamma / (gamma**k + beta)**(1/k)`` with ``gamma = |q - q_f|**2``,
    ``beta = beta_0 * prod_j beta_j``, ``beta_0 = R0**2 - |q - c0|**2`` and
    ``beta_j = |q - c_j|**2 - r_j**2``.

    .. note:: The paper's eq. (IV.1) is mistyped: it writes
       ``d**2 / [d**k + prod_j d(q, O_j)]**(1/k)`` with plain *distances*.  The
       correct Rimon–Koditschek form, used here, raises ``gamma = d**2`` to the
       power ``k`` and uses the product ``beta`` of the obstacle functions.

    All evaluation goes through the scale-free ``psi = k log gamma - log beta``
    (``phi**k = e**psi / (1 + e**psi)``), so values and directions stay finite
    and meaningful for ``k`` up to 1000 and at points ``1e-12`` from a
    boundary.

    Parameters
    ----------
    world : topo.SphereWorld
        Workspace disk and disk obstacles.
    goal : array_like, shape (2,)
        Destination ``q_f``; must lie strictly in free space.
    k : float
        Positive, finite shape parameter (need not be an integer).

    Attributes
    ----------
    world, goal (2,), k, centers (M, 2), radii (M,), R0, c0 (2,)

    Raises
    ------
    InvalidWorldError
        When the goal is not in free space (``field="goal"``) or ``world`` is
        not a :class:`topo.SphereWorld`.
    ValueError
        When ``k`` is not positive and finite.
    TypeError
        When ``k`` is not a scalar.

    Notes
    -----
    Every method accepts a point (2,) or points (N, 2) and returns a scalar,
    (2,) or (2, 2) for a single point, else (N,), (N, 2) or (N, 2, 2).

    * In open free space every output is finite, except at the goal itself:
      there ``psi = -inf``, ``log_value = -inf`` and ``psi_gradient`` /
      ``psi_hessian`` are NaN, while ``value = 0``, ``gradient = 0``,
      ``hessian = 2 I / beta(q_f)**(1/k)`` and ``direction = 0`` are exact.
      Points closer than ~1e-154 to the goal (``gamma`` underflows) count as
      the goal.
    * On an obstacle or workspace boundary ``psi = +inf`` and ``value = 1``;
      the derivatives are NaN there.  Strictly outside free space every output
      is NaN.
    * phi's gradient and Hessian may underflow to exactly 0 for large ``k``
      (they are ``O(e**-psi)``); :meth:`direction` is computed from psi's
      gradient and stays a unit vector.

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    >>> nf = NavigationFunction(w, [-5, 0], k=3)
    >>> float(nf.value([-5, 0]))
    0.0
    >>> round(float(nf.value([0, 4])), 6)
    0.990436
    >>> (nf.direction([0, 0]).round(6) + 0.0).tolist()  # straight to the goal
    [-1.0, 0.0]
    >>> nf.value([[3, 1], [0, 10]]).tolist()  # on the boundaries
    [1.0, 1.0]
    """

    def __init__(self, world: SphereWorld, goal, k: float) -> None:
        if not isinstance(world, SphereWorld):
            raise InvalidWorldError("world", "a NavigationFunction needs a SphereWorld")
        if np.ndim(k) != 0:
            raise TypeError("k must be a scalar")
        k = float(k)
        if not (np.isfinite(k) and k > 0):
            raise ValueError(f"k must be positive and finite, got {k}")
        g = np.asarray(goal, dtype=float)
        if g.shape != (2,) or not np.all(np.isfinite(g)):
            raise InvalidWorldError("goal", f"expected a finite 2-vector, got {goal!r}")
        if not world.contains(g):
            raise InvalidWorldError("goal", "not in free space")
        g = g.copy()
        g.setflags(write=False)
        self.world = world
        self.goal = g
        self.k = k
        self.centers = np.array(world.centers, dtype=float).reshape(-1, 2)
        self.radii = np.array(world.radii, dtype=float)
        self.R0 = float(world.boundary.radius)
        self.c0 = np.array(world.boundary.center, dtype=float)
        self._geo = _k.geometry(world)
        self._gc = g - self._geo.c0

    def __repr__(self) -> str:
        return (
            f"NavigationFunction(goal={self.goal.tolist()}, k={self.k}, "
            f"M={len(self.radii)})"
        )

    # ------------------------------------------------------------ kernels
    def _prep(self, points) -> tuple[np.ndarray, bool]:
        pts, single = as_points(points)
        return pts - self.c0, single

    @staticmethod
    def _out(arr: np.ndarray, single: bool):
        if single:
            return float(arr[0]) if arr.ndim == 1 else arr[0]
        return arr

    # ------------------------------------------------------------------ psi
    def psi(self, points) -> np.ndarray | float:
        """``psi = k log gamma - log beta`` (= logit of ``phi**k``).

        Parameters
        ----------
        points : array_like, shape (2,) or (N, 2)

        Returns
        -------
        float or ndarray, shape (N,)
            ``-inf`` at the goal, ``+inf`` on a boundary, NaN outside.

        Examples
        --------
        >>> from topo import Disk, SphereWorld
        >>> nf = NavigationFunction(SphereWorld(Disk([0, 0], 2)), [0, 0], k=2)
        >>> round(float(nf.psi([1, 0])), 6)  # 2 log 1 - log 3
        -1.098612
        """
        q, single = self._prep(points)
        return self._out(_k.psi(self._geo, q, self._gc, self.k), single)

    def psi_gradient(self, points) -> np.ndarray:
        """Analytic gradient of psi, ``2k (q - q_f)/gamma - grad log beta``.

        This is the fast kernel (only (rows, M) temporaries, matrix products,
        blocked rows); NaN at the goal and outside open free space.

        Parameters
        ----------
        points : array_like, shape (2,) or (N, 2)

        Returns
        -------
        ndarray, shape (2,) or (N, 2)

        Examples
        --------
        >>> from topo import Disk, SphereWorld
        >>> nf = NavigationFunction(SphereWorld(Disk([0, 0], 2)), [0, 0], k=2)
        >>> nf.psi_gradient([1, 0]).round(6).tolist()  # 4/1 + 2/3
        [4.666667, 0.0]
        """
        q, single = self._prep(points)
        return self._out(_k.psi_gradient(self._geo, q, self._gc, self.k), single)

    def psi_hessian(self, points) -> np.ndarray:
        """Analytic Hessian of psi, shape (2, 2) or (N, 2, 2).

        ``k (2 I / gamma - grad log gamma grad log gamma^T) - hess log beta``;
        NaN at the goal and outside open free space.

        Examples
        --------
        >>> from topo import Disk, SphereWorld
        >>> nf = NavigationFunction(SphereWorld(Disk([0, 0], 2)), [0, 0], k=2)
        >>> nf.psi_hessian([1, 0]).round(6).tolist()
        [[-2.888889, 0.0], [0.0, 4.666667]]
        """
        q, single = self._prep(points)
        return self._out(_k.psi_hessian(self._geo, q, self._gc, self.k), single)

    # ------------------------------------------------------------------ phi
    def log_value(self, points) -> np.ndarray | float:
        """``log phi = -softplus(-psi) / k``, computed stably.

        Examples
        --------
        >>> from topo import Disk, SphereWorld
        >>> nf = NavigationFunction(SphereWorld(Disk([0, 0], 2)), [0, 0], k=1000)
        >>> round(float(nf.log_value([1, 0])), 8)  # log(1/4) / 1000
        -0.00138629
        >>> round(float(nf.psi([1.9, 0])), 3)
        1284.649
        >>> float(nf.log_value([1.9, 0])), float(nf.value([1.9, 0]))
        (-0.0, 1.0)
        """
        psi = np.asarray(self.psi(points), dtype=float)
        with np.errstate(invalid="ignore"):
            out = -_k.softplus(-psi) / self.k
        return float(out) if out.ndim == 0 else out

    def value(self, points) -> np.ndarray | float:
        """phi itself, in ``[0, 1]``: 0 at the goal, 1 on every boundary.

        Examples
        --------
        >>> from topo import Disk, SphereWorld
        >>> nf = NavigationFunction(SphereWorld(Disk([0, 0], 2)), [0, 0], k=1)
        >>> round(float(nf.value([1, 0])), 6)  # 1 / (1 + 3)
        0.25
        """
        lv = np.asarray(self.log_value(points), dtype=float)
        out = np.exp(lv)
        return float(out) if out.ndim == 0 else out

    def _phi_parts(self, points, hess: bool):
        q, single = self._prep(points)
        return (q, single, *_k.phi_parts(self._geo, q, self._gc, self.k, hess))

    def gradient(self, points) -> np.ndarray:
        """Analytic gradient of phi: ``(1 - s)[2 (phi/gamma) d - (phi/k) grad log beta]``.

        Here ``s = phi**k`` and ``d = q - q_f``.  Exactly 0 at the goal; may
        underflow to 0 elsewhere for large ``k``; NaN outside open free space.

        Examples
        --------
        >>> from topo import Disk, SphereWorld
        >>> nf = NavigationFunction(SphereWorld(Disk([0, 0], 2)), [0, 0], k=1)
        >>> nf.gradient([1, 0]).round(6).tolist()  # d/dx x^2/(x^2 + 4 - x^2)
        [0.5, 0.0]
        """
        q, single, p, phi, one_ms, pg, _ = self._phi_parts(points, hess=False)
        g = one_ms[:, None] * (
            2.0 * pg[:, None] * p["d"] - (phi / self.k)[:, None] * p["gb"]
        )
        g[~p["ok"]] = np.nan
        return self._out(g, single)

    def hessian(self, points) -> np.ndarray:
        """Analytic Hessian of phi, shape (2, 2) or (N, 2, 2).

        Written without the ``1/gamma**2`` cancellations of the chain rule, so
        it is accurate next to the goal, where it tends to
        ``2 I / beta(q_f)**(1/k)``.

        Examples
        --------
        >>> from topo import Disk, SphereWorld
        >>> nf = NavigationFunction(SphereWorld(Disk([0, 0], 2)), [0, 0], k=1)
        >>> nf.hessian([0, 0]).round(6).tolist()  # 2 I / 4
        [[0.5, 0.0], [0.0, 0.5]]
        """
        q, single, p, phi, one_ms, pg, sp_neg = self._phi_parts(points, hess=True)
        h = _k.phi_hessian(self.k, p, phi, one_ms, pg, sp_neg)
        h[~p["ok"]] = np.nan
        return self._out(h, single)

    def direction(self, points) -> np.ndarray:
        """Unit vector of ``-grad phi`` (= unit vector of ``-grad psi``).

        Computed as the normalised ``-(2k d - gamma grad log beta)`` (psi's
        gradient times ``gamma > 0``), so it is well defined for any ``k``
        and near the goal.  Zero at the goal and at critical points; NaN
        outside open free space.

        Examples
        --------
        >>> from topo import Disk, SphereWorld
        >>> nf = NavigationFunction(SphereWorld(Disk([0, 0], 2)), [0, 0], k=1000)
        >>> (nf.direction([[1, 0], [0, 0]]).round(6) + 0.0).tolist()
        [[-1.0, 0.0], [0.0, 0.0]]
        """
        q, single = self._prep(points)
        return self._out(_k.direction(self._geo, q, self._gc, self.k), single)


class NavigationFunctions:
    r"""``n`` navigation functions in one sphere world, evaluated row by row.

    Function ``i`` has goal ``goals[i]`` and shape parameter ``ks[i]``; every
    method takes points (n, 2) and evaluates row ``i`` with function ``i``,
    in one vectorized call over the (n, M) robot-obstacle pairs (the same
    kernel as :class:`NavigationFunction`, so each row matches
    ``F[i].method(points[i])`` to the last bit).  This is what a simulator
    calls every step for every robot.

    Parameters
    ----------
    world : topo.SphereWorld
        Workspace disk and disk obstacles, shared by all functions.
    goals : array_like, shape (n, 2)
        One goal per function, each strictly in free space.
    ks : float or array_like, shape (n,)
        One positive, finite ``k`` per function, or one for all.

    Attributes
    ----------
    world : topo.SphereWorld
    goals : ndarray, shape (n, 2)
        Read-only.
    ks : ndarray, shape (n,)
        Read-only.

    Raises
    ------
    InvalidWorldError
        When ``world`` is not a :class:`topo.SphereWorld` (``field="world"``)
        or a goal is not a finite point of free space (``field="goals[i]"``).
    ValueError
        When ``goals`` or ``ks`` has the wrong shape, or a ``k`` is not
        positive and finite.

    Notes
    -----
    The values at the goal, on boundaries and outside free space follow
    :class:`NavigationFunction` row by row (``psi = -inf`` and NaN
    derivatives at a row's own goal, ``direction = 0`` there; ``+inf`` psi
    on a boundary; NaN outside).  ``len(F)`` is ``n`` and ``F[i]`` is the
    single :class:`NavigationFunction` of row ``i`` (a slice gives a
    :class:`NavigationFunctions`).

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    >>> F = NavigationFunctions(w, [[-5, 0], [0, -5]], ks=[3, 4])
    >>> len(F), F[1].k
    (2, 4.0)
    >>> (F.direction([[0, 0], [0, -5]]).round(6) + 0.0).tolist()
    [[-1.0, 0.0], [0.0, 0.0]]
    >>> bool(F.psi([[1, 1], [2, 2]])[1] == F[1].psi([2, 2]))
    True
    """

    def __init__(self, world: SphereWorld, goals, ks) -> None:
        if not isinstance(world, SphereWorld):
            raise InvalidWorldError("world", "NavigationFunctions need a SphereWorld")
        g = np.array(goals, dtype=float)
        if g.size == 0:
            g = g.reshape(0, 2)
        if g.ndim != 2 or g.shape[1] != 2:
            raise ValueError(f"goals: expected shape (n, 2), got {g.shape}")
        n = len(g)
        bad = ~np.all(np.isfinite(g), axis=1)
        if np.any(bad):
            i = int(np.flatnonzero(bad)[0])
            raise InvalidWorldError(f"goals[{i}]", "not finite")
        free = world.contains(g) if n else np.zeros(0, bool)
        if not np.all(free):
            i = int(np.flatnonzero(~free)[0])
            raise InvalidWorldError(f"goals[{i}]", "not in free space")
        k = np.array(ks, dtype=float)
        if k.ndim == 0:
            k = np.full(n, float(k))
        if k.shape != (n,):
            raise ValueError(f"ks: expected a scalar or shape ({n},), got {k.shape}")
        if not np.all(np.isfinite(k) & (k > 0)):
            raise ValueError(f"ks must be positive and finite, got {k.tolist()}")
        g.setflags(write=False)
        k.setflags(write=False)
        self.world = world
        self.goals = g
        self.ks = k
        self._geo = _k.geometry(world)
        self._gc = g - self._geo.c0
        self._functions: dict[int, NavigationFunction] = {}

    @classmethod
    def from_functions(cls, functions) -> NavigationFunctions:
        """The batch of a sequence of :class:`NavigationFunction` in one world.

        Parameters
        ----------
        functions : sequence of NavigationFunction
            Non-empty; all with the same (or an equal) world.

        Returns
        -------
        NavigationFunctions

        Raises
        ------
        ValueError
            When the sequence is empty or the worlds differ.

        Examples
        --------
        >>> from topo import Disk, SphereWorld
        >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
        >>> F = NavigationFunctions.from_functions(
        ...     [NavigationFunction(w, [-5, 0], 2), NavigationFunction(w, [0, 5], 3)]
        ... )
        >>> F.ks.tolist()
        [2.0, 3.0]
        """
        nfs = list(functions)
        if not nfs:
            raise ValueError("functions: need at least one NavigationFunction")
        w = nfs[0].world
        if any(f.world is not w and f.world != w for f in nfs):
            raise ValueError("functions: all functions must share one world")
        out = cls(w, np.array([f.goal for f in nfs]), np.array([f.k for f in nfs]))
        out._functions = dict(enumerate(nfs))
        return out

    def __len__(self) -> int:
        return len(self.ks)

    def __getitem__(self, i):
        if isinstance(i, slice):
            return NavigationFunctions(self.world, self.goals[i], self.ks[i])
        n = len(self)
        i = int(i)
        if not -n <= i < n:
            raise IndexError(f"index {i} out of range for {n} functions")
        i %= n
        f = self._functions.get(i)
        if f is None:
            f = self._functions[i] = NavigationFunction(
                self.world, self.goals[i], self.ks[i]
            )
        return f

    def __iter__(self):
        return (self[i] for i in range(len(self)))

    def __repr__(self) -> str:
        return f"NavigationFunctions(n={len(self)}, M={self._geo.m})"

    def _prep(self, points) -> np.ndarray:
        q = np.asarray(points, dtype=float)
        if q.shape != (len(self), 2):
            raise ValueError(
                f"points: expected shape ({len(self)}, 2) (one row per function), "
                f"got {q.shape}"
            )
        return q - self._geo.c0

    def psi(self, points) -> np.ndarray:
        """Row ``i``: ``psi_i(points[i])``, shape (n,).

        Examples
        --------
        >>> from topo import Disk, SphereWorld
        >>> F = NavigationFunctions(SphereWorld(Disk([0, 0], 2)), [[0, 0]] * 2, [2, 1])
        >>> F.psi([[1, 0], [1, 0]]).round(6).tolist()  # k log 1 - log 3
        [-1.098612, -1.098612]
        """
        return _k.psi(self._geo, self._prep(points), self._gc, self.ks)

    def psi_gradient(self, points) -> np.ndarray:
        """Row ``i``: ``grad psi_i(points[i])``, shape (n, 2).

        Examples
        --------
        >>> from topo import Disk, SphereWorld
        >>> F = NavigationFunctions(SphereWorld(Disk([0, 0], 2)), [[0, 0]] * 2, [2, 1])
        >>> F.psi_gradient([[1, 0], [1, 0]]).round(6).tolist()  # 2k + 2/3
        [[4.666667, 0.0], [2.666667, 0.0]]
        """
        return _k.psi_gradient(self._geo, self._prep(points), self._gc, self.ks)

    def psi_hessian(self, points) -> np.ndarray:
        """Row ``i``: psi_i's Hessian at ``points[i]``, shape (n, 2, 2).

        Examples
        --------
        >>> from topo import Disk, SphereWorld
        >>> F = NavigationFunctions(SphereWorld(Disk([0, 0], 2)), [[0, 0]], 2)
        >>> F.psi_hessian([[1, 0]]).round(6).tolist()
        [[[-2.888889, 0.0], [0.0, 4.666667]]]
        """
        return _k.psi_hessian(self._geo, self._prep(points), self._gc, self.ks)

    def direction(self, points) -> np.ndarray:
        """Row ``i``: unit ``-grad phi_i(points[i])``, shape (n, 2).

        Zero at a row's own goal and at its critical points; NaN outside
        open free space.

        Examples
        --------
        >>> from topo import Disk, SphereWorld
        >>> F = NavigationFunctions(SphereWorld(Disk([0, 0], 2)), [[0, 0], [1, 0]], 3)
        >>> (F.direction([[1, 0], [1, 0]]).round(6) + 0.0).tolist()
        [[-1.0, 0.0], [0.0, 0.0]]
        """
        return _k.direction(self._geo, self._prep(points), self._gc, self.ks)

    def log_value(self, points) -> np.ndarray:
        """Row ``i``: ``log phi_i(points[i])``, shape (n,).

        Examples
        --------
        >>> from topo import Disk, SphereWorld
        >>> F = NavigationFunctions(SphereWorld(Disk([0, 0], 2)), [[0, 0]], 1)
        >>> F.log_value([[1, 0]]).round(6).tolist()  # log(1/4)
        [-1.386294]
        """
        psi = self.psi(points)
        with np.errstate(invalid="ignore"):
            return -_k.softplus(-psi) / self.ks

    def value(self, points) -> np.ndarray:
        """Row ``i``: ``phi_i(points[i])`` in ``[0, 1]``, shape (n,).

        Examples
        --------
        >>> from topo import Disk, SphereWorld
        >>> F = NavigationFunctions(SphereWorld(Disk([0, 0], 2)), [[0, 0]], 1)
        >>> F.value([[1, 0]]).round(6).tolist()
        [0.25]
        """
        return np.exp(self.log_value(points))
