"""Seeded random sphere worlds for the navfn tests (no hypothesis inside)."""

from __future__ import annotations

import numpy as np

from topo import Disk, SphereWorld


def random_world(
    seed: int, m: int, R0: float = 10.0, rmin: float = 0.4, rmax: float = 2.0
) -> SphereWorld:
    """A workspace ``Disk(c0, R0)`` with ``m`` disjoint disks (gap >= 0.3)."""
    rng = np.random.default_rng(seed)
    c0 = rng.uniform(-5, 5, 2)
    obs: list[Disk] = []
    tries = 0
    while len(obs) < m and tries < 10000:
        tries += 1
        r = rng.uniform(rmin, rmax)
        rho = (R0 - r - 0.3) * np.sqrt(rng.uniform())
        th = rng.uniform(0, 2 * np.pi)
        c = c0 + rho * np.array([np.cos(th), np.sin(th)])
        if all(np.hypot(*(c - o.center)) > r + o.radius + 0.3 for o in obs):
            obs.append(Disk(c, r))
    return SphereWorld(Disk(c0, R0), obs)


def random_free_points(world, n: int, seed: int, margin: float = 0.0) -> np.ndarray:
    """``n`` uniform points with clearance > ``margin``."""
    rng = np.random.default_rng(seed)
    c0, R0 = world.boundary.center, world.boundary.radius
    out = np.empty((0, 2))
    while len(out) < n:
        rho = R0 * np.sqrt(rng.uniform(size=4 * n))
        th = rng.uniform(0, 2 * np.pi, 4 * n)
        p = c0 + rho[:, None] * np.c_[np.cos(th), np.sin(th)]
        p = p[world.clearance(p) > margin]
        out = np.vstack([out, p])
    return out[:n]


def psi_record(nf):
    """The certificate's :class:`navfn._kernels.Psi` record of ``nf``."""
    from navfn._kernels import geometry, psi_of

    return psi_of(geometry(nf.world), nf.goal, nf.k)
