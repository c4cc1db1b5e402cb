"""Certified simulation of the paper's control law (Sects. IV-VI).

:func:`simulate` moves every robot of a scenario with the :class:`Controller`
(goal direction from its navigation function, link constraints, Algorithm 1
or the goal-closest rule, cooperative or one-sided coupling) and certifies
every step exactly: each robot's straight path stays in open free space and,
for every link of G*, :func:`topo.links_broken_during` decides whether it
fails inside the step (after a sound cheap filter clears the links that are
far from failing).  In margin mode a failing step is shortened by bisection,
so links are never lost; in paper mode links may be lost and the loss is
reported with its exact time and depth.
"""

from __future__ import annotations

import numpy as np

from topo import comm_graph

from ._sim.certify import StepCheck
from ._sim.controller import Controller
from ._sim.loop import LinksBrokenAtStart, run
from ._sim.result import EVENT_KINDS, OUTCOMES, RUN_SCHEMA, Event, SimulationResult

__all__ = [
    "simulate",
    "margin_band_links",
    "Controller",
    "SimulationResult",
    "Event",
    "StepCheck",
    "LinksBrokenAtStart",
    "RUN_SCHEMA",
    "EVENT_KINDS",
    "OUTCOMES",
]


def simulate(
    scenario,
    *,
    mode: str | None = None,
    method: str | None = None,
    coupling: str | None = None,
    dt: float | None = None,
    max_time: float | None = None,
    tol: float | None = None,
    progress: bool = False,
) -> SimulationResult:
    """Simulate a scenario until success, loss, deadlock or ``max_time``.

    Parameters
    ----------
    scenario : analysis.Scenario
        A sphere world (disk obstacles only).
    mode : {"margin", "paper"}, optional
    method : {"paper", "goal_closest"}, optional
    coupling : {"cooperative", "one_sided"}, optional
    dt, max_time : float, optional
        Tick length and time limit.
    tol : float, optional
        Goal tolerance.
    progress : bool
        Show a progress bar on stderr when it is a terminal.

    Every option left None is taken from ``scenario.control``.

    Returns
    -------
    SimulationResult
        ``outcome`` is one of ``success``, ``link_lost``, ``blocked``,
        ``stalled``, ``timeout`` (see :data:`OUTCOMES`); bit-identical for the
        same scenario and options.

    Raises
    ------
    topo.ScenarioError
        ``world.obstacles[i]: polygon obstacle: simulation needs a sphere world``.
    LinksBrokenAtStart
        A link of G* does not hold at the start (range or line of sight).
    ValueError
        An unknown ``mode``/``method``/``coupling`` or a bad ``dt``,
        ``max_time`` or ``tol``.

    Notes
    -----
    Per tick: the controller's velocities ``V``; the proposed step ``P + dt
    V`` is certified (robots: closed-form disk entry times; links: filter
    ``rho_max - d > |dp_j - dp_i|`` and clearance ``> max(|dp_i|, |dp_j|)``,
    else :func:`topo.links_broken_during`).  Margin mode halves the steps of
    the robots involved until it is certified (counted in
    ``shortened_steps``); both modes shorten a robot step that would leave
    free space.  A robot within ``tol`` of its goal stops.  The run ends with
    ``success`` when every robot has reached its goal, ``blocked`` when no
    robot that is not at its goal moved in a tick, ``stalled`` when the
    running minimum of the summed distance to the goals fell by less than
    ``tol`` over the last ``stall_window`` seconds, ``timeout`` at
    ``max_time``; and ``link_lost`` replaces any of these when a link of G*
    failed at some instant (paper mode).

    Examples
    --------
    >>> from analysis import Scenario
    >>> from topo import Disk, SphereWorld
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([0, 3], 1)])
    >>> s = Scenario(w, [[-5, 0], [-3, 0]], [[3, 0], [5, 0]], [(0, 1)], 3.0)
    >>> r = simulate(s, dt=0.05, max_time=30)
    >>> r.outcome, bool(r.reached.all()), bool(r.min_range_margin[0] >= 0)
    ('success', True, True)
    """
    return run(
        scenario,
        mode=mode,
        method=method,
        coupling=coupling,
        dt=dt,
        max_time=max_time,
        tol=tol,
        progress=progress,
    )


def margin_band_links(scenario) -> list[dict]:
    """Links of G* that start or end inside a margin band of margin mode.

    Margin mode keeps a link's distance from growing once it is at least
    ``rho_max - control.range_margin``, and its clearance from shrinking once
    it is at most ``control.los_margin``.  A link whose start or goal lies
    strictly inside such a band (``d > rho_max - range_margin`` or
    ``clearance < los_margin``) asks margin mode for a configuration it can
    only reach along the band's edge: a failed margin-mode run on such a
    problem says nothing about the paper's law (whose potentials wake only
    at ``rho_max`` and at the loss of line of sight), so ``swarmlink check
    --simulate`` and the studies do not count it as a counterexample.

    Parameters
    ----------
    scenario : analysis.Scenario

    Returns
    -------
    list of dict
        One entry per (link, end, condition): ``link`` ``[i, j]``, ``at``
        (``"start"`` or ``"goal"``), ``reason`` (``"range"`` or ``"line of
        sight"``), ``value`` (the distance or the clearance) and ``bound``
        (``rho_max - range_margin`` or ``los_margin``).  Links that do not
        hold at all are left to the feasibility report.

    Examples
    --------
    >>> from analysis import Scenario
    >>> from topo import Disk, SphereWorld
    >>> s = Scenario(SphereWorld(Disk([0, 0], 10)), [[0, 0], [2.95, 0]],
    ...              [[0, 5], [2.0, 5]], [(0, 1)], 3.0)
    >>> margin_band_links(s)
    [{'link': [0, 1], 'at': 'start', 'reason': 'range', 'value': 2.95, 'bound': 2.9}]
    """
    c = scenario.control
    out: list[dict] = []
    if not len(scenario.links):
        return out
    for at, pos in (("start", scenario.starts), ("goal", scenario.goals)):
        g = comm_graph(scenario.world, np.asarray(pos, float), scenario.rho_max)
        for i, j in scenario.links:
            i, j = int(i), int(j)
            if not g.has_edge(i, j):
                continue
            e = g.edges[i, j]
            band = scenario.rho_max - c.range_margin
            if e["distance"] > band:
                out.append({"link": [i, j], "at": at, "reason": "range",
                            "value": float(e["distance"]), "bound": band})  # fmt: skip
            if e["clearance"] < c.los_margin:
                out.append({"link": [i, j], "at": at, "reason": "line of sight",
                            "value": float(e["clearance"]),
                            "bound": c.los_margin})  # fmt: skip
    return out
