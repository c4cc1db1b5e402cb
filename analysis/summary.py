"""Plain-data summaries of a scenario's graphs, as JSON-ready dicts.

The communication graph at start or goal (:func:`graph_summary`) and the
homotopy check of G*'s cycles (:func:`cycles_summary`); the CLI only formats
them.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from topo import PathError, check_cycles, comm_graph, line_of_sight

from ._validate import one_line
from .scenario import Scenario

__all__ = ["graph_summary", "cycles_summary"]


def _finite_or_none(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def graph_summary(scenario: Scenario, at: str = "start") -> dict[str, Any]:
    """Communication graph of ``scenario`` at its start or goal, as plain data.

    Parameters
    ----------
    scenario : Scenario
    at : {"start", "goal"}

    Returns
    -------
    dict
        ``at``, ``n_robots``, ``rho_max``, ``n_desired``; ``edges``: one dict
        per edge of :func:`topo.comm_graph` sorted by ``(i, j)``, with ``i``,
        ``j``, ``distance``, ``clearance`` (None when there are no obstacles,
        i.e. infinite) and ``desired``; ``broken``: each desired link that
        does not hold, in G* order, with ``i``, ``j``, ``distance``,
        ``range`` (within ``rho_max``), ``line_of_sight`` and ``reasons``.

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([0, 0], 1)])
    >>> q = [[-3, 0], [3, 0], [-3, 3]]
    >>> s = Scenario(w, q, q, [(0, 1), (0, 2)], 7.0)
    >>> g = graph_summary(s)
    >>> [(e["i"], e["j"], e["desired"]) for e in g["edges"]]
    [(0, 2, True), (1, 2, False)]
    >>> g["broken"][0]["reasons"]
    ['line of sight']
    """
    if at not in ("start", "goal"):
        raise ValueError(f"at must be 'start' or 'goal', got {at!r}")
    pos = scenario.starts if at == "start" else scenario.goals
    G = comm_graph(scenario.world, pos, scenario.rho_max)
    desired = set(scenario.links)
    edges = [
        {
            "i": i,
            "j": j,
            "distance": float(a["distance"]),
            "clearance": _finite_or_none(a["clearance"]),
            "desired": (i, j) in desired,
        }
        for i, j, a in sorted(
            (min(u, w), max(u, w), a) for u, w, a in G.edges(data=True)
        )
    ]
    missing = [e for e in scenario.links if not G.has_edge(*e)]
    broken = []
    if missing:
        idx = np.array(missing, dtype=int)
        a, b = pos[idx[:, 0]], pos[idx[:, 1]]
        dist = np.hypot(*(b - a).T)
        los = np.atleast_1d(line_of_sight(scenario.world, a, b))
        for (i, j), d, ok in zip(missing, dist, los, strict=True):
            in_range = bool(d <= scenario.rho_max)
            reasons = ([] if in_range else ["range"]) + (
                [] if ok else ["line of sight"]
            )
            broken.append(
                {
                    "i": i,
                    "j": j,
                    "distance": float(d),
                    "range": in_range,
                    "line_of_sight": bool(ok),
                    "reasons": reasons,
                }
            )
    return {
        "at": at,
        "n_robots": scenario.n_robots,
        "rho_max": scenario.rho_max,
        "n_desired": len(scenario.links),
        "edges": edges,
        "broken": broken,
    }


def cycles_summary(scenario: Scenario) -> dict[str, Any]:
    """Homotopy check of G*'s cycles (Sect. III.B, Fig. 2) as plain data.

    Returns :meth:`topo.CycleReport.to_dict` with ``"checked": True``; when a
    desired link is not in free space at the start or the goal (so its
    segment is no path), ``{"checked": False, "reason": ...}`` instead.

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([0, 0], 1)])
    >>> ring = [[-3, -3], [3, -3], [0, 3]]        # encloses the obstacle
    >>> side = [[3, 2], [6, 2], [4.5, 5]]          # does not
    >>> r = cycles_summary(Scenario(w, ring, side, [(0, 1), (1, 2), (0, 2)], 7.0))
    >>> r["necessary"], r["witness"]["kind"]
    (False, 'single')
    """
    try:
        rep = check_cycles(
            scenario.world, scenario.links, scenario.starts, scenario.goals
        )
    except PathError as exc:
        return {"checked": False, "reason": one_line(str(exc))}
    return {"checked": True, **rep.to_dict()}
