"""Fig. 8 of the paper: 12 robots keep 15 links on their way to the goals.

Runs ``examples/fig8.json`` with :func:`analysis.simulate` (the file's
control keys: margin mode, Algorithm 1, cooperative coupling; override with
``--mode``, ``--method``, ``--coupling``), writes ``fig8_frames.png`` (four
frames like the paper's), ``fig8_run.png`` (trajectories) and ``fig8.gif``,
and checks that every link was kept (exact swept test of every step) and
every robot reached its goal; exits 1 otherwise.

Run ``python papers/fig8.py [--out DIR] [--method goal_closest]``.
"""

from __future__ import annotations

import sys

from _simfig import main

if __name__ == "__main__":
    sys.exit(main("fig8", __doc__.splitlines()[0]))
