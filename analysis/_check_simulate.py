"""``swarmlink check --simulate``: run Algorithm 1 and look for a counterexample.

Private helper of :mod:`analysis.report`.  The run uses margin mode with the
scenario's method and coupling.  A ``covered`` problem is a *candidate*
counterexample when its run does not end in ``success``, or when a covered
link has ``own_infeasible_counts > 0``: at some tick a robot of the link had
no feasible direction for its goal together with *that link's own* range and
line-of-sight constraints.  The conjecture is stated per link ("given any
e_ij in G*, ... a feasible direction always exists"; Sect. V-C and Fig. 6
reason about one pair), so a robot with several links whose goal is
infeasible only with all of them together (*joint* infeasibility) does not
contradict it: that is reported as ``joint_infeasible_links``, not as a
counterexample.  A failing run is no candidate when a covered link starts or
ends inside a margin band of margin mode (:func:`analysis.margin_band_links`:
``d > rho_max - range_margin`` or ``clearance < los_margin``): margin mode
cannot enter the band, so such a failure says nothing about the paper's law;
the links are reported as ``margin_band_links``.  A candidate is rerun at ``dt / 2`` (the simulator certifies
each step exactly, so dt is the one discretisation parameter).  Only when the
rerun fails too is it a confirmed counterexample; otherwise it is reported
as a discretisation artefact.
"""

from __future__ import annotations

import math
from typing import Any

from topo import SwarmlinkError

from . import simulation

__all__: list[str] = []


def _covered_links(report) -> set[tuple[int, int]]:
    return {(lk["i"], lk["j"]) for lk in report.links if lk["covered"]}


def _norm(a, b) -> tuple[int, int]:
    return (min(int(a), int(b)), max(int(a), int(b)))


def _attributed(result) -> tuple[set[tuple[int, int]], set[tuple[int, int]]]:
    """Links with an infeasible direction: (per-link rule, joint whole set).

    From ``own_infeasible_counts`` and ``infeasible_counts`` when the result
    has them, else from the ``infeasible_direction`` events (``own_links``;
    ``links``; an event without ``own_links`` attributes nothing per link).
    """
    links = getattr(result, "links", None)
    own_c = getattr(result, "own_infeasible_counts", None)
    joint_c = getattr(result, "infeasible_counts", None)
    if links is not None and own_c is not None and joint_c is not None:
        own = {_norm(*lk) for lk, c in zip(links, own_c, strict=True) if c > 0}
        joint = {_norm(*lk) for lk, c in zip(links, joint_c, strict=True) if c > 0}
        return own, joint | own
    own, joint = set(), set()
    for e in result.events:
        if e.kind != "infeasible_direction":
            continue
        detail = e.detail or {}
        own |= {_norm(*x) for x in detail.get("own_links", [])}
        joint |= {_norm(*x) for x in detail.get("links", [])}
        if e.link is not None:
            joint.add(_norm(*e.link))
    return own, joint | own


def _infeasible_on(result, covered: set[tuple[int, int]]) -> list[list[int]]:
    """Covered links with an infeasible direction by the per-link rule.

    A link counts when, at some tick, a robot of it had no feasible
    direction for its goal and the link's own constraints
    (``own_infeasible_counts > 0``): the conjecture's first clause, read per
    link, fails there.
    """
    cov = {_norm(*lk) for lk in covered}
    return [list(lk) for lk in sorted(_attributed(result)[0] & cov)]


def _joint_infeasible_on(result, covered: set[tuple[int, int]]) -> list[list[int]]:
    """Covered links with joint-only infeasibility (not a counterexample).

    A robot of the link had no feasible direction for its goal and *all* its
    links' constraints together (``infeasible_counts > 0``), but never for
    the goal and this link's own constraints alone.
    """
    cov = {_norm(*lk) for lk in covered}
    own, joint = _attributed(result)
    return [list(lk) for lk in sorted((joint - own) & cov)]


def _json_safe(x: Any) -> Any:
    """Plain JSON types; a non-finite float becomes None."""
    if isinstance(x, dict):
        return {str(k): _json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    if hasattr(x, "tolist"):
        return _json_safe(x.tolist())
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def _failure(run: dict[str, Any]) -> str:
    parts = [] if run["outcome"] == "success" else [f"outcome {run['outcome']}"]
    if run["infeasible_on_covered"]:
        n = len(run["infeasible_on_covered"])
        parts.append(
            f"no feasible direction for the goal and the link's own constraints "
            f"on {n} covered link{'s' * (n != 1)}"
        )
    return " and ".join(parts) or "none"


def _fails(run: dict[str, Any]) -> bool:
    """The candidate rule: not ``success``, or per-link infeasibility."""
    return run["outcome"] != "success" or bool(run["infeasible_on_covered"])


def _joint_note(run: dict[str, Any]) -> str:
    n = len(run["joint_infeasible_links"])
    if not n:
        return ""
    return (
        f"; joint-only infeasibility on {n} covered link{'s' * (n != 1)} "
        "(the goal with each link's own constraints was feasible, with all "
        "the robot's links together it was not: not what the conjecture, "
        "stated per link, claims)"
    )


def _run(simulate, s, label: str, covered, **kw) -> tuple[dict[str, Any], Any]:
    res = simulate(s, mode="margin", **kw)
    opts = dict(getattr(res, "options", {}) or {})
    run = {
        "label": label,
        "dt": float(opts.get("dt", kw.get("dt") or s.control.dt)),
        "goal_tolerance": opts.get("goal_tolerance"),
        "outcome": res.outcome,
        "infeasible_on_covered": _infeasible_on(res, covered),
        "joint_infeasible_links": _joint_infeasible_on(res, covered),
        "summary": _json_safe(res.summary()),
    }
    return run, res


def attach_simulation(report, s) -> None:
    """Fill ``report.simulation`` and ``report.counterexample`` (in place)."""
    simulate = simulation.simulate  # looked up per call (tests replace it)
    covered = _covered_links(report)
    sim: dict[str, Any] = {"mode": "margin", "runs": [], "candidate": False,
                           "confirmed": False, "artefact": False,
                           "joint_infeasible_links": [], "note": ""}  # fmt: skip
    report.simulation = sim
    report.counterexample = False
    try:
        first, res = _run(simulate, s, "run", covered)
    except SwarmlinkError as exc:  # polygon world, links broken at start
        sim["note"] = f"not simulated: {exc}"
        return
    sim["runs"].append(first)
    sim["joint_infeasible_links"] = first["joint_infeasible_links"]
    failed = _fails(first)
    if report.verdict != "covered":
        sim["note"] = (
            f"verdict {report.verdict}: the conjecture predicts nothing; "
            f"the run ends in {first['outcome']}"
        )
        return
    if not failed:
        sim["note"] = "the run agrees with the conjecture (success)" + _joint_note(
            first
        )
        return
    band = [b for b in simulation.margin_band_links(s) if tuple(b["link"]) in covered]
    if band:
        sim["margin_band_links"] = band
        sim["note"] = (
            f"not a counterexample: the run fails ({_failure(first)}), but "
            + "; ".join(
                f"link ({b['link'][0]}, {b['link'][1]}) {b['at']}s inside the "
                f"{b['reason']} margin band ({b['value']:.4g} vs {b['bound']:.4g})"
                for b in band
            )
            + ", which margin mode cannot enter (analysis.margin_band_links)"
        )
        return
    sim["candidate"] = True
    # The simulator certifies every step exactly (closed-form link events),
    # so the one discretisation parameter to refine is the tick dt.
    second, _ = _run(simulate, s, "rerun at dt/2", covered, dt=first["dt"] / 2)
    sim["runs"].append(second)
    if _fails(second):
        sim["confirmed"] = True
        report.counterexample = True
        sim["note"] = (
            "COUNTEREXAMPLE to the conjecture: covered, yet both runs fail ("
            + "; ".join(f"{r['label']}: {_failure(r)}" for r in (first, second))
            + ")"
        )
    else:
        sim["artefact"] = True
        sim["note"] = (
            f"discretisation artefact: the run fails ({_failure(first)}), "
            "the rerun at dt/2 does not"
        )
