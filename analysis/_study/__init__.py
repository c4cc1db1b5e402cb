"""Private pieces of :mod:`analysis.study` (one concept per module).

* :mod:`.storage` - the SQLite database (``study``, ``trials``, ``links``);
* :mod:`.trial` - trial functions (the conjecture trial, a null trial);
* :mod:`.execute` - running trials: one trial, local pool, Dask, resume;
* :mod:`.stats` - exact binomial confidence bounds;
* :mod:`.report` - the study report and its plots;
* :mod:`.shrink` - shrinking a counterexample to a minimal one;
* :mod:`.artefacts` - counterexample files, and the search that shrinks them;
* :mod:`.cli` - the ``swarmlink study`` commands.
"""
