"""The subdivision certificate behind :func:`navfn.critical_points` (private).

* :mod:`.subdivision` -- the cell tree and :func:`certify` (the method);
* :mod:`.cells` -- the analytic cell tests and the exclusion distance;
* :mod:`.bounds` -- box and disc distances, closed-form derivative bounds;
* :mod:`.kantorovich` -- the one-root test;
* :mod:`.points` -- point evaluations (from the psi kernel) and Newton.

Everything works in coordinates centred on the workspace centre, on the
:class:`navfn._kernels.Psi` record of one function.
"""

from .points import grad_hess, newton
from .subdivision import Certificate, certify

__all__ = ["Certificate", "certify", "grad_hess", "newton"]
