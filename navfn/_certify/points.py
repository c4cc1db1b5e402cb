"""Point kernels of the certificate (see :mod:`navfn._certify.subdivision`).

psi's gradient and Hessian at centred points and the batched Newton
iteration on ``grad psi = 0`` (both from the one psi kernel), and
eigenvalue magnitudes.
"""

from __future__ import annotations

import numpy as np

from .._kernels import Psi, evaluate
from .._kernels import newton as kernel_newton

__all__ = ["grad_hess", "newton", "sym_eig_abs_min"]


# --------------------------------------------------------------------------
# point kernels
def grad_hess(ps: Psi, q: np.ndarray):
    """psi's gradient, Hessian, clearance and term scale at centred points.

    Returns ``(g (n,2), H (n,2,2), clearance (n,), tabs (n,))`` where ``tabs``
    is the sum of the magnitudes of the gradient terms (rounding scale); from
    the one psi kernel, :func:`navfn._kernels.evaluate`.
    """
    p = evaluate(ps.geo, q, ps.gc, ps.k, 2, value=False, scale=True)
    return p["gpsi"], p["hpsi"], p["clear"], p["tabs"]


def sym_eig_abs_min(h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(min |lambda|, max |lambda|)`` of symmetric 2x2 matrices."""
    a, b, c = h[:, 0, 0], h[:, 0, 1], h[:, 1, 1]
    m = 0.5 * (a + c)
    r = np.hypot(0.5 * (a - c), b)
    lo, hi = m - r, m + r
    return np.minimum(np.abs(lo), np.abs(hi)), np.maximum(np.abs(lo), np.abs(hi))


def newton(
    ps: Psi, q: np.ndarray, tol: float, max_iter: int, *, clamp: bool = True, **options
):
    """Batched Newton on grad psi = 0 for one psi (centred coords).

    The kernel's :func:`navfn._kernels.newton` on ``ps``'s geometry, goal and
    ``k``, clearance-limited unless ``clamp=False``; ``options`` are passed
    on (``nan_failed``, ``start``).
    """
    return kernel_newton(
        ps.geo, q, ps.gc, ps.k, max_iter, tol=tol, clamp=clamp, **options
    )
