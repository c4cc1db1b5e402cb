"""Fig. 7 of the paper: 5 robots keep 5 links on their way to the goals.

Runs ``examples/fig7.json`` with :func:`analysis.simulate` (the file's
control keys: margin mode, Algorithm 1, cooperative coupling; override with
``--mode``, ``--method``, ``--coupling``), writes ``fig7_frames.png`` (four
frames like the paper's), ``fig7_run.png`` (trajectories) and ``fig7.gif``,
and checks that every link was kept (exact swept test of every step) and
every robot reached its goal; exits 1 otherwise.

Run ``python papers/fig7.py [--out DIR] [--method goal_closest]``.
"""

from __future__ import annotations

import sys

from _simfig import main

if __name__ == "__main__":
    sys.exit(main("fig7", __doc__.splitlines()[0]))
