"""psi's per-point kernels for the batched flow tracer of :mod:`navfn.flow` (private).

:class:`_Fields` evaluates psi, its gradient and Hessian with a goal and ``k``
per point, so that the fields of many robots are evaluated together;
``navfn.flow`` and ``navfn.manifolds`` import it from ``navfn.flow``.
"""

from __future__ import annotations

import numpy as np

__all__: list[str] = []


class _Fields:
    """psi, its gradient and Hessian with per-point goal (N, 2) and k (N,).

    Coordinates are taken relative to the workspace centre ``c0``.
    """

    def __init__(self, world) -> None:
        self.world = world
        self.c0 = np.array(world.boundary.center, dtype=float)
        self.R0 = float(world.boundary.radius)
        self.cc = np.array(world.centers, dtype=float).reshape(-1, 2) - self.c0
        self.r = np.array(world.radii, dtype=float)

    def _terms(self, q):
        d0 = np.hypot(q[:, 0], q[:, 1])
        b0 = (self.R0 - d0) * (self.R0 + d0)
        ux = q[:, 0, None] - self.cc[None, :, 0]
        uy = q[:, 1, None] - self.cc[None, :, 1]
        dj = np.hypot(ux, uy)
        bj = (dj - self.r) * (dj + self.r)
        return b0, ux, uy, bj

    def psi(self, q, goal, k):
        """psi at (N, 2) points relative to c0 (NaN/inf outside free space)."""
        b0, _, _, bj = self._terms(q)
        d = q - goal
        with np.errstate(divide="ignore", invalid="ignore"):
            return k * np.log(np.sum(d * d, axis=1)) - np.log(b0) - np.log(bj).sum(1)

    def grad(self, q, goal, k):
        """grad psi = 2k d/gamma + 2 q/beta0 - sum_j 2 u_j/beta_j; NaN if not free."""
        b0, ux, uy, bj = self._terms(q)
        d = q - goal
        gam = np.sum(d * d, axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            w = 2.0 / bj
            g = d * (2.0 * k / gam)[:, None] + q * (2.0 / b0)[:, None]
            g[:, 0] -= (w * ux).sum(axis=1)
            g[:, 1] -= (w * uy).sum(axis=1)
        g[~((b0 > 0) & np.all(bj > 0, axis=1))] = np.nan  # outside free space
        return g

    def hess(self, q, goal, k):
        """Hessian of psi, (N, 2, 2)."""
        b0, ux, uy, bj = self._terms(q)
        d = q - goal
        gam = np.sum(d * d, axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            w = 2.0 / bj
            a = 2.0 * k / gam
            c = 4.0 * k / gam**2
            w0 = 2.0 / b0
            h = np.empty((len(q), 2, 2))
            s = a + w0 - w.sum(axis=1)
            h[:, 0, 0] = s - c * d[:, 0] ** 2 + w0**2 * q[:, 0] ** 2
            h[:, 1, 1] = s - c * d[:, 1] ** 2 + w0**2 * q[:, 1] ** 2
            h[:, 0, 1] = -c * d[:, 0] * d[:, 1] + w0**2 * q[:, 0] * q[:, 1]
            ww = w * w
            h[:, 0, 0] += (ww * ux * ux).sum(axis=1)
            h[:, 1, 1] += (ww * uy * uy).sum(axis=1)
            h[:, 0, 1] += (ww * ux * uy).sum(axis=1)
            h[:, 1, 0] = h[:, 0, 1]
        return h

    def clearance(self, q):
        """Distance to the nearest boundary and that boundary (-1 = workspace)."""
        d0 = self.R0 - np.hypot(q[:, 0], q[:, 1])
        if not len(self.r):
            return d0, np.full(len(q), -1)
        dj = np.hypot(q[:, 0, None] - self.cc[:, 0], q[:, 1, None] - self.cc[:, 1])
        dj -= self.r
        j = np.argmin(dj, axis=1)
        dm = dj[np.arange(len(q)), j]
        return np.minimum(d0, dm), np.where(d0 <= dm, -1, j)

    def project(self, q):
        """Radial projection onto the nearest boundary; also returns its index."""
        _, j = self.clearance(q)
        cc = np.vstack([self.cc, [[0.0, 0.0]]])  # index -1: the workspace
        rr = np.append(self.r, self.R0)
        c, rad = cc[j], rr[j]
        u = q - c
        n = np.hypot(u[:, 0], u[:, 1])
        return c + u * (rad / n)[:, None], j

    def newton_step(self, q, goal, k):
        """``-H^{-1} grad psi`` and the Hessian's determinant and trace."""
        g = self.grad(q, goal, k)
        h = self.hess(q, goal, k)
        det = h[:, 0, 0] * h[:, 1, 1] - h[:, 0, 1] ** 2
        tr = h[:, 0, 0] + h[:, 1, 1]
        with np.errstate(divide="ignore", invalid="ignore"):
            sx = -(h[:, 1, 1] * g[:, 0] - h[:, 0, 1] * g[:, 1]) / det
            sy = -(-h[:, 0, 1] * g[:, 0] + h[:, 0, 0] * g[:, 1]) / det
        return np.stack([sx, sy], axis=1), det, tr


def _polish(fields: _Fields, q, goals, ks, iters: int = 4):
    """A few vectorized Newton steps on grad psi (finite steps only)."""
    q = q.copy()
    for _ in range(iters):
        s, _, _ = fields.newton_step(q, goals, ks)
        q = np.where(np.isfinite(s), q + s, q)
    return q
