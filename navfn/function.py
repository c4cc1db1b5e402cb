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

__all__ = ["NavigationFunction"]

# Kernel constants and helpers live in ``_kernels``; the old private names
# stay importable from here.
_CHUNK = _k.CHUNK
_FIX_REL = _k.FIX_REL
_softplus = _k.softplus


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
        _k.setup(self)  # the centred arrays the kernels read

    def __repr__(self) -> str:
        return (
            f"NavigationFunction(goal={self.goal.tolist()}, k={self.k}, "
            f"M={len(self.radii)})"
        )

    # ------------------------------------------------------------ kernels
    def _prep(self, points) -> tuple[np.ndarray, bool]:
        pts, single = as_points(points)
        return pts - self.c0, single

    def _log_beta(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(log beta, status)``; status 1 free, 0 on a boundary, -1 outside."""
        return _k.log_beta(self, q)

    def _grad_log_beta(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Fast ``grad log beta`` (N, 2) and a free-space mask (N,)."""
        return _k.grad_log_beta(self, q)

    def _derivs(self, q: np.ndarray, hess: bool):
        """Precise ``(log beta, grad log beta, hess log beta | None, free)``."""
        return _k.derivs(self, q, hess)

    def _psi_parts(self, q: np.ndarray, hess: bool):
        """psi with its gradient (and Hessian) plus the shared pieces."""
        return _k.psi_parts(self, q, hess)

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
        lb, stat = self._log_beta(q)
        d = q - self._gc
        with np.errstate(divide="ignore", invalid="ignore"):
            psi = self.k * np.log(d[:, 0] ** 2 + d[:, 1] ** 2) - lb
        psi = np.where(stat > 0, psi, np.where(stat == 0, np.inf, np.nan))
        return self._out(psi, single)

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
        gb, ok = self._grad_log_beta(q)
        d = q - self._gc
        gam = d[:, 0] ** 2 + d[:, 1] ** 2
        with np.errstate(divide="ignore", invalid="ignore"):
            g = (2.0 * self.k / gam)[:, None] * d - gb
        g[~ok] = np.nan
        return self._out(g, single)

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
        p = self._psi_parts(q, hess=True)
        h = p["hpsi"]
        h[~p["ok"]] = np.nan
        return self._out(h, single)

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
            out = -_softplus(-psi) / self.k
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
        return (q, single, *_k.phi_parts(self, q, hess))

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
        h = _k.phi_hessian(self, p, phi, one_ms, pg, sp_neg)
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
        gb, ok = self._grad_log_beta(q)
        d = q - self._gc
        gam = d[:, 0] ** 2 + d[:, 1] ** 2
        v = 2.0 * self.k * d - gam[:, None] * gb
        nrm = np.hypot(v[:, 0], v[:, 1])
        with np.errstate(divide="ignore", invalid="ignore"):
            u = np.where(nrm[:, None] > 0, -v / nrm[:, None], 0.0)
        u[~ok] = np.nan
        return self._out(u, single)

    # ---------------------------------------------------------- k selection
    @classmethod
    def auto(cls, world: SphereWorld, goal, **kwargs) -> NavigationFunction:
        """The function with the smallest ``k`` valid all the way to the bound.

        ``k = navfn.auto_k(world, goal, **kwargs)``: the lower end of the last
        interval of ``navfn.valid_k_intervals(world, goal, 1, k_bound)`` that
        reaches ``navfn.k_bound(world, goal)``; see :func:`navfn.auto_k`.

        Examples
        --------
        >>> from topo import Disk, SphereWorld
        >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
        >>> NavigationFunction.auto(w, [-5, 0]).k
        1.0
        """
        from .validity import auto_k  # lazy: validity imports this module

        return cls(world, goal, auto_k(world, goal, **kwargs))
