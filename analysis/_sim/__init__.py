"""Private pieces of :mod:`analysis.simulation` (one concept per module).

* :mod:`.geometry` - vectorized clearances of robots, robot paths and links;
* :mod:`.certify` - exact certification of one linear step (cheap filter,
  then :func:`topo.links_broken_during`) and bisection shortening;
* :mod:`.result` - :class:`Event` and :class:`SimulationResult` with their
  JSON (``swarmlink.run/1``) and ``.npz`` forms;
* :mod:`.goals` - the navigation-function directions of all robots;
* :mod:`.controller` - the control law, one tick at a time;
* :mod:`.loop` - the simulation loop, events and outcomes.
"""
