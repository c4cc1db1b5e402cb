"""psi in mpmath, an independent oracle for the navfn tests."""

from __future__ import annotations

import mpmath as mp


def mp_psi(nf):
    """``psi(x, y) = k log gamma - log beta`` of ``nf`` evaluated in mpmath.

    The float data convert to mpf exactly; the result's precision is the
    working precision at call time (use ``mp.workdps``).
    """
    k = mp.mpf(nf.k)
    c0 = [mp.mpf(float(v)) for v in nf.c0]
    g = [mp.mpf(float(v)) for v in nf.goal]
    R0 = mp.mpf(float(nf.R0))
    obs = [
        (mp.mpf(float(c[0])), mp.mpf(float(c[1])), mp.mpf(float(r)))
        for c, r in zip(nf.centers, nf.radii, strict=True)
    ]

    def psi(x, y):
        b = R0**2 - (x - c0[0]) ** 2 - (y - c0[1]) ** 2
        for ox, oy, r in obs:
            b *= (x - ox) ** 2 + (y - oy) ** 2 - r**2
        return k * mp.log((x - g[0]) ** 2 + (y - g[1]) ** 2) - mp.log(b)

    return psi
