"""The one-root cell test of the certificate (see :mod:`navfn._certify.subdivision`).

A cell ``C = q +- h`` (centred coordinates) is resolved when a Newton point
``x*`` near it carries a ball ``B(x*, s)`` that contains ``C`` and in which
``grad psi`` has exactly one zero.  The argument is of Kantorovich type,
with the preconditioned directional bound of
:func:`navfn._certify.bounds.dir_bounds` (on discs):

Let ``H = D grad psi(x*)`` have eigenpairs ``(lam_e, e)`` and ``(lam_f,
f)``, ``A = H^-1``, and let ``K_e``, ``K_f`` bound the directional third
derivatives ``||D^3 psi[., e, .]||`` and ``||D^3 psi[., f, .]||`` over the
disc ``B_s = B(x*, s)``.  For ``z`` in ``B_s``, ``E(z) = D grad psi(z) - H``
satisfies ``E(z) e = int_0^1 D^3 psi(x* + t (z - x*))[z - x*, e, .] dt``,
so ``|E(z) e| <= K_e |z - x*|`` (likewise for ``f``) and ``||A E(z)|| =
||E(z) A|| <= ||E(z) A||_F <= L |z - x*|`` with ``L = (K_e^2 / lam_e^2 +
K_f^2 / lam_f^2)^(1/2)`` (``A e = e / lam_e``).

* Existence.  With ``eta >= |A grad psi(x*)|`` and ``L eta <= 1/4`` the
  chord map ``T(x) = x - A grad psi(x)`` has ``||DT|| <= L r`` on the ball
  ``B(x*, r)``, ``r = 2 eta <= s``, and maps it into itself
  (``|T(x) - x*| <= |T(x) - T(x*)| + eta <= L r^2 + eta <= r``): a zero
  ``x^`` of ``grad psi`` lies within ``eps = 2 eta`` of ``x*``.
* Uniqueness.  For ``x`` in ``B(x*, s)`` the segment from ``x^`` to ``x``
  stays in the convex ball, and ``A grad psi(x) = (x - x^) + int_0^1
  A E(x^ + t (x - x^)) (x - x^) dt`` with ``|x^ + t (x - x^) - x*| <= eps +
  t |x - x^|``, so ``|A grad psi(x)| >= |x - x^| (1 - L eps - L |x - x^| /
  2)``, which is positive for ``0 < |x - x^| < 2 (1 - L eps) / L``.  Every
  ``x`` in ``B(x*, s)`` has ``|x - x^| <= s + eps``; hence if
  ``s + eps < 2 (1 - L eps) / L``, ``x^`` is the only zero in ``B(x*, s)``.

The test takes ``x*`` two Newton steps from the cell centre (the one
Newton of :func:`navfn._kernels.newton`, starting from the centre's ``g``
and ``H``; ``eta`` is then tiny) and ``s`` the distance from ``x*`` to the cell's farthest corner, so
``C`` lies in ``B(x*, s)``; the disc must be free (psi smooth on it).
A cell whose ball holds the zero ``x^`` holds it or nothing.  The cover
radius is about ``2 / L``, against about ``0.8 / L`` for a contraction on a
doubled cell, which saves the deepest subdivision levels around saddles
close to obstacles.

Bounds are evaluated in floating point with the certificate's safety margin
(no directed rounding), so the test is rigorous up to rounding.
"""

from __future__ import annotations

import numpy as np

from .bounds import dir_bounds, eig_frame
from .points import grad_hess, newton

__all__: list[str] = []

MARGIN = 0.98  # required: s + eps <= MARGIN * 2 (1 - L eps) / L


def root_cells(ps, q, g, H, h: float, slack: float):
    """Kantorovich one-root test on the cells ``q +- h``.

    ``g`` and ``H`` are psi's gradient and Hessian at the centres; ``slack``
    is the relative rounding allowance on computed gradients.

    Returns ``(ok, x, A, eps, s)``: the resolved cells (bool, (n,)) and, for
    those, the Newton points ``x*``, the chord matrices ``A = H(x*)^-1``, the
    existence radii ``eps`` (``B(x*, eps)`` holds the unique zero, and the
    chord iteration from ``x*`` with ``A`` stays in it) and the uniqueness
    radii ``s`` (``B(x*, s)`` holds the cell and no other zero).
    """
    x, _ = newton(ps, q, 0.0, 2, clamp=False, nan_failed=True, start=(g, H))
    gx, Hx, _, tabs = grad_hess(ps, x)
    e, lam_e, lam_f = eig_frame(Hx)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        ge = e[:, 0] * gx[:, 0] + e[:, 1] * gx[:, 1]
        gf = e[:, 0] * gx[:, 1] - e[:, 1] * gx[:, 0]
        lam_min = np.minimum(np.abs(lam_e), np.abs(lam_f))
        eta = np.hypot(ge / lam_e, gf / lam_f) + slack * tabs / lam_min
        s = np.hypot(np.abs(x[:, 0] - q[:, 0]) + h, np.abs(x[:, 1] - q[:, 1]) + h)
        valid, _, Ke, Kf = dir_bounds(ps, x, s, e, full=False, ball=True)
        L = np.hypot(Ke / lam_e, Kf / lam_f)
        eps = 2.0 * eta
        ok = valid & (lam_min > 0) & (L * eta <= 0.25) & (eps <= s)
        ok &= s + eps <= MARGIN * 2.0 * (1.0 - L * eps) / L
    ii = np.flatnonzero(ok)
    A = np.empty((len(ii), 2, 2))
    if len(ii):
        a, b, c = Hx[ii, 0, 0], Hx[ii, 0, 1], Hx[ii, 1, 1]
        det = a * c - b * b
        A[:, 0, 0], A[:, 1, 1] = c / det, a / det
        A[:, 0, 1] = A[:, 1, 0] = -b / det
    return ok, x[ii], A, eps[ii], s[ii]
