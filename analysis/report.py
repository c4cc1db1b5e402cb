"""The feasibility report of ``swarmlink check`` (issue 10).

:func:`feasibility_report` runs every check of a scenario once and decides a
verdict:

* ``infeasible`` - a check *proved* that no motion keeps G*: a desired link
  does not hold at the start or the goal (Problem 2.1 asks for G(q) ⊇ G*
  there), or the cycles of G* cannot be carried from start to goal
  (Sect. III.B, Fig. 2: the start and goal tuples of fundamental cycles are
  not simultaneously conjugate).  The certificate is named.
* ``covered`` - nothing is infeasible and every check with an effect passed:
  the paper's Conjecture (end of Sect. V) predicts that Algorithm 1 keeps
  every link of G* and brings every robot to its goal.
* ``open`` - nothing rules the problem out, but a hypothesis or standing
  assumption of the Conjecture fails (or cannot be checked); the reasons name
  which.

The Conjecture is stated per link, so every link-level check reports per link
and each link gets its own ``covered`` flag.  All navigation-function work
(critical points, separatrices, descent flows) is done once per robot,
batched across robots, and shared by the checks (see
:mod:`analysis._evidence`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from topo import SphereWorld

from . import _evidence as ev
from .scenario import Scenario

__all__ = [
    "REPORT_SCHEMA",
    "CHECK_NAMES",
    "CHECK_EFFECTS",
    "LINK_CHECKS",
    "VERDICTS",
    "Check",
    "FeasibilityReport",
    "feasibility_report",
]

REPORT_SCHEMA = "swarmlink.check/1"
"""The ``schema`` string of :meth:`FeasibilityReport.to_dict`."""

CHECK_EFFECTS: dict[str, str] = {
    "links_at_start": "infeasible",
    "links_at_goal": "infeasible",
    "cycle_homotopy": "infeasible",
    "cycles_trivial": "open",
    "graph_connected": "none",
    "navfn_validity": "open",
    "separatrix_crossing": "open",
    "convex_obstacles": "open",
    "flow_same_side": "none",
}
"""Each check's effect when it does not pass: ``infeasible`` (a failure is a
certificate of infeasibility), ``open`` (a failure or skip caps the verdict
at ``open``) or ``none`` (information only)."""

CHECK_NAMES: tuple[str, ...] = tuple(CHECK_EFFECTS)
"""The checks, in report order."""

LINK_CHECKS: tuple[str, ...] = (
    "links_at_start",
    "links_at_goal",
    "navfn_validity",
    "separatrix_crossing",
    "flow_same_side",
)
"""Checks reported per link (``navfn_validity``: of both its robots)."""

VERDICTS: tuple[str, ...] = ("covered", "open", "infeasible")
"""The possible verdicts."""

_COVERED_TEXT = (
    "the conjecture predicts that Algorithm 1 keeps every link of G* and "
    "brings every robot to its goal"
)


@dataclass(frozen=True)
class Check:
    """One check of the report.

    Attributes
    ----------
    name : str
        One of :data:`CHECK_NAMES`.
    status : {"pass", "fail", "warn", "skip"}
        ``warn`` only for ``graph_connected``; ``skip`` when the check cannot
        be run (polygon obstacles for the navigation-function checks, links
        without line of sight for the cycle words), with the reason.
    detail : str
        One line a person can verify (the evidence is in
        :attr:`FeasibilityReport.links`, ``cycles`` and ``robots``).
    effect : {"infeasible", "open", "none"}
        :data:`CHECK_EFFECTS` of the check.

    Examples
    --------
    >>> Check("convex_obstacles", "pass", "2 disks").to_dict()["effect"]
    'open'
    """

    name: str
    status: str
    detail: str
    effect: str = ""

    def __post_init__(self) -> None:
        if self.name not in CHECK_EFFECTS:
            raise ValueError(f"unknown check {self.name!r}")
        if self.status not in ("pass", "fail", "warn", "skip"):
            raise ValueError(f"unknown status {self.status!r}")
        if not self.effect:
            object.__setattr__(self, "effect", CHECK_EFFECTS[self.name])

    def to_dict(self) -> dict[str, str]:
        """``{name, status, detail, effect}``."""
        return {
            "name": self.name,
            "status": self.status,
            "detail": self.detail,
            "effect": self.effect,
        }


@dataclass
class FeasibilityReport:
    """Result of :func:`feasibility_report` (fields are fixed).

    Attributes
    ----------
    verdict : {"covered", "open", "infeasible"}
    reasons : list of str
        Why: the certificate (``infeasible``), the failing hypotheses
        (``open``) or the prediction (``covered``); each starts with a check
        name.
    checks : list of Check
        In :data:`CHECK_NAMES` order.
    links : list of dict
        Per desired link, in G* order: ``i``, ``j``, one status per
        :data:`LINK_CHECKS` name, ``covered`` (bool) and the evidence
        ``start`` / ``goal`` (``distance``, ``in_range``, ``line_of_sight``,
        ``blocking`` obstacles, ``clearance``, ``reasons``), ``crossings``
        (``segment``, ``function`` (robot), ``saddle``, ``obstacle``,
        ``branch``, ``point``, ``t``) and ``same_side`` (``status``,
        ``reason``, ``word`` of the loop lambda_ij).
    cycles : dict
        :func:`topo.check_cycles` on the links with line of sight at both
        ends (``CycleReport.to_dict()``, ``checked``, ``omitted`` links).
    robots : list of dict
        Per robot: ``status``, ``reasons``, ``k``, ``valid``, ``certified``,
        ``spurious_minima``, ``degenerate``, ``n_saddles``, ``saddles``,
        ``k_bound``, ``k_above_bound``, ``flow`` (``status``,
        ``descends_to_goal``, ``end``, ``length``, ``n_points``,
        ``message``) and, with ``k_intervals``, ``k_intervals`` and
        ``k_in_valid_interval``.  In a polygon world only ``i``, ``status``
        (``skip``) and ``reasons``.
    graphs : dict
        ``start`` / ``goal``: ``connected`` and ``components`` of G(q);
        ``desired_components`` of G*.
    obstacles : list of dict
        Per obstacle: ``kind``, ``convex``, ``reflex_vertices``.
    counterexample : bool or None
        With ``simulate``: whether a counterexample to the conjecture was
        confirmed; None otherwise.
    simulation : dict or None
        With ``simulate``: the run(s) (see the README).
    summary : dict
        ``n_robots``, ``n_links``, ``n_obstacles``, ``rho_max``,
        ``sphere_world``.
    work : object
        The shared navigation-function results (not serialised); None in a
        polygon world.
    """

    verdict: str
    reasons: list[str]
    checks: list[Check]
    links: list[dict[str, Any]]
    cycles: dict[str, Any]
    robots: list[dict[str, Any]]
    graphs: dict[str, Any]
    obstacles: list[dict[str, Any]]
    summary: dict[str, Any]
    counterexample: bool | None = None
    simulation: dict[str, Any] | None = None
    work: Any = field(default=None, repr=False)

    def check(self, name: str) -> Check:
        """The check called ``name``.

        Examples
        --------
        >>> from topo import Disk, SphereWorld
        >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
        >>> s = Scenario(w, [[-6, 0], [-6, 2]], [[-6, -2], [-4, -2]], [(0, 1)], 3.0)
        >>> feasibility_report(s).check("convex_obstacles").status
        'pass'
        """
        for c in self.checks:
            if c.name == name:
                return c
        raise KeyError(name)

    @property
    def failing(self) -> list[Check]:
        """Checks that did not pass (fail, warn or skip)."""
        return [c for c in self.checks if c.status != "pass"]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form, schema ``swarmlink.check/1`` (see the README).

        Examples
        --------
        >>> from topo import Disk, SphereWorld
        >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
        >>> s = Scenario(w, [[-6, 0], [-6, 2]], [[-6, -2], [-4, -2]], [(0, 1)], 3.0)
        >>> d = feasibility_report(s).to_dict()
        >>> d["schema"], d["verdict"], [c["name"] for c in d["checks"]][:2]
        ('swarmlink.check/1', 'covered', ['links_at_start', 'links_at_goal'])
        """
        return {
            "schema": REPORT_SCHEMA,
            "verdict": self.verdict,
            "reasons": list(self.reasons),
            "counterexample": self.counterexample,
            "summary": dict(self.summary),
            "checks": [c.to_dict() for c in self.checks],
            "links": self.links,
            "cycles": self.cycles,
            "robots": self.robots,
            "graphs": self.graphs,
            "obstacles": self.obstacles,
            "simulation": self.simulation,
        }

    def format(self, name: str = "scenario") -> str:
        """Human-readable text: verdict, table of checks, then the details.

        Examples
        --------
        >>> from topo import Disk, SphereWorld
        >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
        >>> s = Scenario(w, [[-6, 0], [-6, 2]], [[-6, -2], [-4, -2]], [(0, 1)], 3.0)
        >>> print(feasibility_report(s).format("s.json"))  # doctest: +ELLIPSIS
        s.json: 2 robots, 1 links, 1 obstacles (sphere world)
        verdict: COVERED
          every check with an effect passed: the conjecture predicts ...
        <BLANKLINE>
        check                status  effect      detail
        links_at_start       pass    infeasible  all 1 links hold ...
        ...
        """
        from ._format import format_report

        return format_report(self, name)


# ------------------------------------------------------------------ checks


def _vacuous(s: Scenario) -> str:
    return "no links in G*: passes vacuously (the conjecture says nothing here)"


def _links_check(s: Scenario, name: str, at: str, states: list[dict]) -> Check:
    if not s.links:
        return Check(name, "pass", _vacuous(s))
    bad = [(e, st) for e, st in zip(s.links, states, strict=True) if not st["holds"]]
    if not bad:
        return Check(
            name, "pass", f"all {len(s.links)} links hold (range and line of sight)"
        )

    def why(bad_link: tuple) -> str:
        (i, j), st = bad_link
        reasons = []
        if not st["in_range"]:
            reasons.append(f"range {st['distance']:.4g} > rho_max {s.rho_max:g}")
        if not st["line_of_sight"]:
            reasons.append(
                "line of sight blocked by obstacle "
                + ", ".join(map(str, st["blocking"]))
            )
        return f"({i}, {j}) {' and '.join(reasons)}"

    return Check(
        name,
        "fail",
        f"{len(bad)} of {len(s.links)} links do not hold at the {at}: "
        + _first_five(bad, why),
    )


def _first_five(items: list, describe: Callable[[Any], str]) -> str:
    """``describe`` of the first five items, ``"; "``-joined, then how many more."""
    more = f"; {len(items) - 5} more" if len(items) > 5 else ""
    return "; ".join(describe(x) for x in items[:5]) + more


def _cycle_checks(cyc: dict[str, Any]) -> tuple[Check, Check]:
    note = ""
    if cyc["omitted"]:
        note = (
            f" (on the links with line of sight at both ends; "
            f"{len(cyc['omitted'])} omitted)"
        )
    cycles = cyc["cycles"]

    def name(c: dict) -> str:
        return (
            f"cycle {c['index']} (robots {'-'.join(map(str, c['robots']))}): "
            f"{c['word_start_text']} at start, {c['word_goal_text']} at goal"
        )

    if cyc["necessary"]:
        txt = (
            f"{len(cycles)} fundamental cycle{'s' if len(cycles) != 1 else ''}, "
            "start and goal simultaneously conjugate"
            if cycles
            else "no cycles in G*: passes trivially"
        )
        homotopy = Check("cycle_homotopy", "pass", txt + note)
    else:
        w = cyc["witness"]
        wc = [cycles[k] for k in w["cycles"]]
        kind = (
            "not conjugate (Fig. 2)"
            if w["kind"] == "single"
            else "conjugate one by one, not jointly"
        )
        homotopy = Check(
            "cycle_homotopy",
            "fail",
            f"component {w['component']}: " + "; ".join(map(name, wc)) + f": {kind}",
        )
    if cyc["omitted"]:
        trivial = Check(
            "cycles_trivial",
            "skip",
            "links without line of sight at start or goal: their cycles are no loops",
        )
    elif cyc["all_cycles_trivial"]:
        trivial = Check(
            "cycles_trivial",
            "pass",
            "every cycle null-homotopic at start and goal (Remark 3.1)"
            if cycles
            else "no cycles in G*",
        )
    else:
        bad = [c for c in cycles if not (c["trivial_start"] and c["trivial_goal"])]
        trivial = Check(
            "cycles_trivial",
            "fail",
            "Remark 3.1 fails: " + "; ".join(map(name, bad[:5])),
        )
    return homotopy, trivial


def _graph_check(g: dict[str, Any]) -> Check:
    parts = []
    for at in ("start", "goal"):
        comps = g[at]["components"]
        parts.append(
            f"G(q_{at}) connected"
            if len(comps) == 1
            else f"G(q_{at}) has {len(comps)} components"
        )
    nd = len(g["desired_components"])
    parts.append(f"G* has {nd} component{'s' if nd != 1 else ''}")
    ok = g["start"]["connected"] and g["goal"]["connected"]
    return Check("graph_connected", "pass" if ok else "warn", "; ".join(parts))


def _convex_check(obs: list[dict]) -> Check:
    bad = [o for o in obs if not o["convex"]]
    if bad:
        return Check(
            "convex_obstacles",
            "fail",
            "; ".join(
                f"obstacle {o['obstacle']} (polygon) is not convex: reflex vertices "
                f"{o['reflex_vertices']}"
                for o in bad
            ),
        )
    nd = sum(o["kind"] == "disk" for o in obs)
    npoly = len(obs) - nd
    parts = [f"{nd} disk{'s' if nd != 1 else ''}"] if nd else []
    parts += [f"{npoly} convex polygon{'s' if npoly != 1 else ''}"] if npoly else []
    return Check("convex_obstacles", "pass", ", ".join(parts) or "no obstacles")


def _robot_check(robots: list[dict]) -> Check:
    bad = [r for r in robots if r["status"] == "fail"]
    if not bad:
        return Check(
            "navfn_validity",
            "pass",
            f"all {len(robots)} robots: the function is valid at its k and the "
            "descent from the start reaches the goal",
        )

    def why(r: dict) -> str:
        return f"robot {r['i']} (k={r['k']:g}): " + ", ".join(r["reasons"])

    return Check("navfn_validity", "fail", _first_five(bad, why))


def _crossing_check(s: Scenario, links: list[dict]) -> Check:
    if not s.links:
        return Check("separatrix_crossing", "pass", _vacuous(s))
    bad = [lk for lk in links if lk["separatrix_crossing"] == "fail"]
    if not bad:
        return Check(
            "separatrix_crossing",
            "pass",
            f"no start or goal segment of the {len(links)} links crosses a "
            "stable manifold of its robots' functions",
        )

    def why(lk: dict) -> str:
        c = lk["crossings"][0]
        return (
            f"({lk['i']}, {lk['j']}) {c['segment']} segment crosses the separatrix "
            f"of robot {c['function']}'s saddle at "
            f"[{c['saddle'][0]:.4g}, {c['saddle'][1]:.4g}] (obstacle {c['obstacle']})"
            f" at [{c['point'][0]:.4g}, {c['point'][1]:.4g}]"
        )

    return Check(
        "separatrix_crossing",
        "fail",
        f"{len(bad)} of {len(links)} links: " + _first_five(bad, why),
    )


def _same_side_check(s: Scenario, links: list[dict]) -> Check:
    if not s.links:
        return Check("flow_same_side", "pass", _vacuous(s))
    st = [lk["flow_same_side"] for lk in links]
    bad = [lk for lk in links if lk["flow_same_side"] == "fail"]
    skipped = st.count("skip")
    note = f" ({skipped} links skipped)" if skipped else ""
    if bad:
        return Check(
            "flow_same_side",
            "fail",
            f"{len(bad)} of {len(links)} links: the descents of "
            + "; ".join(
                f"({lk['i']}, {lk['j']}) [lambda = {_short(lk['same_side']['word'])}]"
                for lk in bad[:5]
            )
            + " pass an obstacle on opposite sides"
            + note,
        )
    if skipped == len(links):
        return Check("flow_same_side", "skip", links[0]["same_side"]["reason"] + note)
    return Check(
        "flow_same_side",
        "pass",
        "the pure descents of both robots of every link pass every obstacle on "
        "the same side" + note,
    )


def _short(text: str, n: int = 40) -> str:
    return text if len(text) <= n else text[: n - 3] + "..."


def _skip_links(links: list[dict], names: tuple[str, ...], reason: str) -> None:
    for lk in links:
        for n in names:
            lk[n] = "skip"
        lk["crossings"] = []
        lk["same_side"] = {"status": "skip", "reason": reason, "word": None}


def _verdict(s: Scenario, checks: list[Check]) -> tuple[str, list[str]]:
    proof = [c for c in checks if c.effect == "infeasible" and c.status == "fail"]
    if proof:
        return "infeasible", [f"{c.name}: {c.detail}" for c in proof]
    caps = [c for c in checks if c.effect != "none" and c.status != "pass"]
    if caps:
        return "open", [f"{c.name} ({c.status}): {c.detail}" for c in caps]
    txt = f"every check with an effect passed: {_COVERED_TEXT}"
    if not s.links:
        txt += " (no links in G*: the conjecture says nothing about links)"
    return "covered", [txt]


def feasibility_report(
    scenario: Scenario,
    *,
    simulate: bool = False,
    k_intervals: bool = False,
    tol: float | None = None,
) -> FeasibilityReport:
    """Run every check of ``swarmlink check`` on ``scenario`` and decide a verdict.

    Parameters
    ----------
    scenario : Scenario
    simulate : bool
        Also run the simulator (margin mode, the file's method and coupling)
        and look for a counterexample to the conjecture; see the README.
    k_intervals : bool
        Also compute, per robot, the intervals of ``k`` on which its
        navigation function is valid (``navfn.valid_k_intervals`` on
        ``[min(1, k), max(k_bound, k)]``; about 1-5 s per robot).
    tol : float, optional
        Tracing tolerance of the separatrices and descent flows (relative to
        the workspace radius); default :data:`analysis._evidence.TRACE_TOL`,
        chosen by ``benchmarks/check_report_tolerance.py``.

    Returns
    -------
    FeasibilityReport

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([0, 0], 1)])
    >>> ring = [[-3, -3], [3, -3], [0, 3]]     # a triangle around obstacle 0
    >>> side = [[-7, 2], [-4, 2], [-5.5, 5]]   # a triangle beside it
    >>> r = feasibility_report(Scenario(w, ring, side, [(0, 1), (1, 2), (0, 2)], 7.0))
    >>> r.verdict, r.check("cycle_homotopy").status
    ('infeasible', 'fail')
    >>> r.reasons[0]
    'cycle_homotopy: component 0: cycle 0 (robots 0-1-2-0): x1 at start, 1 at goal: not conjugate (Fig. 2)'
    >>> [lk["covered"] for lk in r.links]
    [False, False, False]
    """
    s = scenario
    if not isinstance(s, Scenario):
        raise TypeError(f"expected a Scenario, got {type(s).__name__}")
    start = ev.link_states(s, "start")
    goal = ev.link_states(s, "goal")
    usable = [
        a["line_of_sight"] and b["line_of_sight"]
        for a, b in zip(start, goal, strict=True)
    ]
    cyc = ev.cycle_evidence(s, usable)
    graphs = ev.graph_evidence(s)
    obstacles = ev.convexity(s.world)
    links: list[dict[str, Any]] = [
        {
            "i": i,
            "j": j,
            "links_at_start": "pass" if st["holds"] else "fail",
            "links_at_goal": "pass" if gl["holds"] else "fail",
            "start": st,
            "goal": gl,
        }
        for (i, j), st, gl in zip(s.links, start, goal, strict=True)
    ]
    homotopy, trivial = _cycle_checks(cyc)
    checks = [
        _links_check(s, "links_at_start", "start", start),
        _links_check(s, "links_at_goal", "goal", goal),
        homotopy,
        trivial,
        _graph_check(graphs),
    ]
    work = None
    nav = ("navfn_validity", "separatrix_crossing", "flow_same_side")
    if isinstance(s.world, SphereWorld):
        work = ev.navfn_work(
            s, k_intervals=k_intervals, tol=ev.TRACE_TOL if tol is None else tol
        )
        robots = [ev.robot_record(s, work, i) for i in range(s.n_robots)]
        crossings = ev.link_crossings(s, work)
        sides = ev.link_same_side(s, work, usable)
        for lk, cr, sd in zip(links, crossings, sides, strict=True):
            ok = robots[lk["i"]]["status"] == robots[lk["j"]]["status"] == "pass"
            lk["navfn_validity"] = "pass" if ok else "fail"
            lk["separatrix_crossing"] = "fail" if cr else "pass"
            lk["flow_same_side"] = sd["status"]
            lk["crossings"] = cr
            lk["same_side"] = sd
        checks.append(_robot_check(robots))
        checks.append(_crossing_check(s, links))
    else:
        poly = [o["obstacle"] for o in obstacles if o["kind"] == "polygon"]
        reason = (
            f"polygon obstacle{'s' if len(poly) > 1 else ''} "
            f"{', '.join(map(str, poly))}: navigation functions need a sphere world"
        )
        robots = [{"i": i, "status": "skip", "reasons": [reason]} for i in range(s.n_robots)]  # fmt: skip
        _skip_links(links, nav, reason)
        checks.append(Check("navfn_validity", "skip", reason))
        checks.append(Check("separatrix_crossing", "skip", reason))
    checks.append(_convex_check(obstacles))
    if work is not None:
        checks.append(_same_side_check(s, links))
    else:
        checks.append(Check("flow_same_side", "skip", reason))
    verdict, reasons = _verdict(s, checks)
    by_name = {c.name: c.status for c in checks}
    global_ok = all(
        by_name[n] == "pass"
        for n in ("cycle_homotopy", "cycles_trivial", "convex_obstacles")
    )
    for lk in links:
        lk["covered"] = global_ok and all(
            lk[n] == "pass"
            for n in (
                "links_at_start",
                "links_at_goal",
                "navfn_validity",
                "separatrix_crossing",
            )
        )
    report = FeasibilityReport(
        verdict=verdict,
        reasons=reasons,
        checks=checks,
        links=links,
        cycles=cyc,
        robots=robots,
        graphs=graphs,
        obstacles=obstacles,
        summary={
            "n_robots": s.n_robots,
            "n_links": len(s.links),
            "n_obstacles": s.world.n_obstacles,
            "rho_max": s.rho_max,
            "sphere_world": isinstance(s.world, SphereWorld),
        },
        work=work,
    )
    if simulate:
        from ._check_simulate import attach_simulation

        attach_simulation(report, s)
    return report
