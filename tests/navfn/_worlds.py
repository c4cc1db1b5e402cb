"""Fixed worlds shared by the navfn tests, and the certificate's psi record.

Each world was found once by a seeded random search for the property its
tests rely on; the coordinates are written out (to full float precision) so
that no test depends on numpy's generator.  Random worlds come from the
hypothesis strategies in :mod:`tests.strategies`.
"""

from __future__ import annotations

import numpy as np

from topo import Disk, SphereWorld

#: At k = 1 psi has a spurious minimum with clearance > 5 from every boundary.
FAR_WORLD = SphereWorld(
    Disk([-0.14238955162132427, -2.5026414093492244], 10.0),
    [
        Disk([5.12923857193762, -4.880012626400163], 2.4407623328222012),
        Disk([-8.01869512556426, -2.3342094777037845], 1.0790503091015071),
    ],
)
FAR_GOAL = np.array([-6.366811717638983, -5.8831390671399895])

#: A spurious minimum merges with a saddle (a fold) at a k in [2, 2.5].
FOLD_WORLD = SphereWorld(
    Disk([4.430561055723675, 0.11327552814361574], 10.0),
    [
        Disk([2.9322732774823583, -1.0848526346209881], 2.952487411415408),
        Disk([7.680172314084503, 6.444490751906189], 1.7529731687545451),
    ],
)
FOLD_GOAL = np.array([12.892555898034022, 3.09571340063168])


def psi_record(nf):
    """The certificate's :class:`navfn._kernels.Psi` record of ``nf``."""
    from navfn._kernels import geometry, psi_of

    return psi_of(geometry(nf.world), nf.goal, nf.k)
