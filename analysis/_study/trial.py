"""Trial functions: what a study records for one scenario.

A trial function is ``trial(scenario, options) -> dict`` of ``trials``
columns plus ``"links"``, a list of ``links`` rows.  It must be a
module-level function (workers receive it pickled by name) and deterministic:
the same scenario gives the same row on any worker.

* :func:`conjecture_trial` (the default) - the feasibility report, a
  margin-mode simulation and, for a candidate counterexample, the ``dt/2``
  rerun that confirms or dismisses it.
* :func:`null_trial` - no analysis, for tests and for measuring the study's
  own overhead; ``options`` can make it sleep, fail, crash or hang.
"""

from __future__ import annotations

import os
import time
from collections import Counter
from typing import Any

from .. import simulation
from .._check_simulate import _covered_links, _fails, _infeasible_on, _run
from ..report import feasibility_report

__all__ = ["conjecture_trial", "null_trial", "link_failures"]


def null_trial(scenario, options: dict[str, Any]) -> dict[str, Any]:
    """A trial that analyses nothing (tests, overhead benchmark).

    ``options`` keys: ``sleep`` (seconds), ``spin`` (CPU seconds of busy
    work), and ``fail_robots``,
    ``crash_robots``, ``hang_robots``, ``planted_robots``: for scenarios with
    that many robots, raise ``ValueError``, kill the process
    (``os._exit(3)``), sleep for an hour, or report a (fake) covered and
    confirmed counterexample.

    Examples
    --------
    >>> from analysis.families import sample_scenario
    >>> s = sample_scenario("tiny", 0, 0)
    >>> r = null_trial(s, {})
    >>> r["verdict"], len(r["links"]) == len(s.links)
    ('open', True)
    """
    n = scenario.n_robots
    if options.get("sleep"):
        time.sleep(float(options["sleep"]))
    if options.get("spin"):  # busy CPU work (benchmarks of the pool)
        end = time.process_time() + float(options["spin"])
        while time.process_time() < end:
            pass
    if options.get("fail_robots") == n:
        raise ValueError(f"planted failure ({n} robots)")
    if options.get("crash_robots") == n:
        os._exit(3)
    if options.get("hang_robots") == n:
        time.sleep(3600)
    x = float(scenario.starts.sum())
    if options.get("planted_robots") == n:  # a planted confirmed counterexample
        return {
            "verdict": "covered",
            "outcome": "link_lost",
            "candidate": True,
            "rerun_outcome": "link_lost",
            "confirmed": True,
            "links": [
                {
                    "link": k,
                    "i": i,
                    "j": j,
                    "covered": True,
                    "failed": True,
                    "confirmed": True,
                }
                for k, (i, j) in enumerate(scenario.links)
            ],
        }
    return {
        "verdict": "open",
        "outcome": "success",
        "min_range_margin": x,
        "links": [
            {"link": k, "i": i, "j": j, "covered": False, "failed": False}
            for k, (i, j) in enumerate(scenario.links)
        ],
    }


def _status(x: Any) -> Any:
    return getattr(x, "value", x)


def link_failures(scenario, result) -> list[dict[str, Any]]:
    """Per desired link: lost, both robots reached, failed.

    ``result`` is an :class:`analysis.SimulationResult`.  A link failed when
    it was lost, an infeasible direction is attributed to it by the per-link
    rule of ``swarmlink check --simulate`` (``own_infeasible_counts > 0``: a
    robot of the link had no feasible direction for its goal and this link's
    own constraints), or one of its robots did not reach its goal: the
    conjecture's conclusion for that link is false.  Joint-only
    infeasibility (only with all of a robot's links together) does not fail
    a link.

    Examples
    --------
    >>> from analysis import SimulationResult
    >>> r = SimulationResult.empty(2, [(0, 1)])
    >>> r.reached[:] = True
    >>> s = type("S", (), {"links": [(0, 1)]})()
    >>> r.infeasible_counts[0] = 5  # joint only: not a failure
    >>> link_failures(s, r)[0]["failed"]
    False
    >>> r.own_infeasible_counts[0] = 3  # goal + this link's own constraints
    >>> link_failures(s, r)[0]["failed"]
    True
    """
    lost = {
        (min(e.link), max(e.link))
        for e in result.events
        if e.kind == "link_lost" and e.link is not None
    }
    infeasible = {tuple(x) for x in _infeasible_on(result, set(scenario.links))}
    reached = [bool(x) for x in result.reached]
    out = []
    for i, j in scenario.links:
        is_lost = (i, j) in lost
        inf = (i, j) in infeasible
        both = reached[i] and reached[j]
        out.append(
            {
                "lost": is_lost,
                "both_reached": both,
                "failed": is_lost or inf or not both,
            }
        )
    return out


def conjecture_trial(scenario, options: dict[str, Any]) -> dict[str, Any]:
    """The default trial: report, margin-mode run, dt/2 confirmation.

    Records the feasibility report (verdict, reasons, every check's status,
    per link its hypotheses and ``covered``) and a margin-mode simulation
    (outcome, event counts, minimum margins, shortened steps, ``same_side``,
    per link lost / both reached / failed, joint and own infeasible ticks).
    The run and its confirmation are exactly those of ``swarmlink check
    --simulate``: a run that does not succeed, or in which a covered link
    has ``own_infeasible_counts > 0`` (a robot of it had no feasible
    direction for its goal and that link's own constraints), makes a
    ``covered`` (here also an ``open``) trial a *candidate*; joint-only
    infeasibility is recorded (``joint_infeasible_on_covered``) but makes
    no candidate.  A candidate is rerun at ``dt/2`` and is *confirmed* when
    the rerun fails too (otherwise a discretisation artefact).  With
    ``options["paper_mode"]`` a paper-mode run's outcome is recorded too.

    Examples
    --------
    >>> from analysis.families import sample_scenario
    >>> s = sample_scenario("tiny", 0, 0)
    >>> row = conjecture_trial(s, {})
    >>> row["verdict"], row["outcome"], row["candidate"], len(row["links"])
    ('covered', 'success', False, 1)
    """
    t0 = time.perf_counter()
    rep = feasibility_report(scenario)
    t1 = time.perf_counter()
    checks = {c.name: _status(c.status) for c in rep.checks}
    row: dict[str, Any] = {
        "verdict": _status(rep.verdict),
        "reasons": [str(r) for r in rep.reasons],
        "checks": checks,
        "flow_same_side": checks.get("flow_same_side"),
        "covered_links": sum(bool(lk.get("covered")) for lk in rep.links),
        "report_seconds": t1 - t0,
    }
    by_pair = {(int(lk["i"]), int(lk["j"])): lk for lk in rep.links}
    links: list[dict[str, Any]] = []
    for k, (i, j) in enumerate(scenario.links):
        lk = by_pair.get((i, j), {})
        hyp = {  # the link-level check statuses ("pass"/"fail"/"skip")
            str(name): _status(v)
            for name, v in lk.items()
            if name not in ("i", "j", "covered") and isinstance(_status(v), str)
        }
        links.append(
            {
                "link": k,
                "i": i,
                "j": j,
                "covered": None if not lk else bool(lk.get("covered")),
                "hypotheses": hyp,
                "flow_same_side": hyp.get("flow_same_side"),
            }
        )
    covered = _covered_links(rep)
    try:
        first, res = _run(simulation.simulate, scenario, "run", covered)
    except simulation.LinksBrokenAtStart:
        row["simulate_seconds"] = time.perf_counter() - t1
        row["outcome"] = "broken_at_start"
        return {**row, "links": links}
    t2 = time.perf_counter()
    row["simulate_seconds"] = t2 - t1
    row.update(_sim_columns(res))
    row["infeasible_on_covered"] = first["infeasible_on_covered"]
    row["joint_infeasible_on_covered"] = first["joint_infeasible_links"]
    per_link = link_failures(scenario, res)
    same = list(res.same_side)
    for k, lk in enumerate(links):
        lk.update(per_link[k])
        lk.update(
            min_range_margin=float(res.min_range_margin[k]),
            min_los_margin=float(res.min_los_margin[k]),
            active_count=int(res.active_counts[k]),
            infeasible_count=int(res.infeasible_counts[k]),
            own_infeasible_count=int(res.own_infeasible_counts[k]),
            same_side=None if same[k] is None else bool(same[k]),
        )
    failed = _fails(first)
    # a failure on a problem that starts or ends inside a margin band is
    # margin mode's own limit, not the conjecture's (analysis.margin_band_links)
    band = simulation.margin_band_links(scenario)
    candidate = row["verdict"] in ("covered", "open") and failed and not band
    row["candidate"] = candidate
    if candidate:
        dt = first["dt"] / 2
        second, rerun = _run(simulation.simulate, scenario, "rerun", covered, dt=dt)
        row["rerun_seconds"] = time.perf_counter() - t2
        row["rerun_outcome"] = second["outcome"]
        row["confirmed"] = _fails(second)
        again = link_failures(scenario, rerun)
        for k, lk in enumerate(links):
            lk["rerun_failed"] = again[k]["failed"]
            lk["confirmed"] = bool(lk["failed"] and again[k]["failed"])
    if options.get("paper_mode"):
        t3 = time.perf_counter()
        try:
            row["paper_outcome"] = simulation.simulate(scenario, mode="paper").outcome
        except simulation.LinksBrokenAtStart:
            row["paper_outcome"] = "broken_at_start"
        row["paper_seconds"] = time.perf_counter() - t3
    return {**row, "links": links}


def _sim_columns(res) -> dict[str, Any]:
    rm = [float(x) for x in res.min_range_margin]
    lm = [float(x) for x in res.min_los_margin]
    return {
        "outcome": res.outcome,
        "sim_time": float(res.times[-1]) if len(res.times) else 0.0,
        "reached": int(sum(bool(x) for x in res.reached)),
        "event_counts": dict(sorted(Counter(e.kind for e in res.events).items())),
        "min_range_margin": min(rm) if rm else None,
        "min_los_margin": min(lm) if lm else None,
        "min_robot_distance": float(res.min_robot_distance),
        "shortened_steps": int(res.shortened_steps),
        "infeasible_steps": int(sum(int(x) for x in res.infeasible_counts)),
        "own_infeasible_steps": int(sum(int(x) for x in res.own_infeasible_counts)),
        "same_side": [None if x is None else bool(x) for x in res.same_side],
    }
