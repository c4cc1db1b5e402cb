"""``swarmlink check --simulate``: run Algorithm 1 and look for a counterexample.

Private helper of :mod:`analysis.report`.  The run uses margin mode with the
scenario's method and coupling.  A ``covered`` problem whose run does not end
in ``success``, or logs an ``infeasible_direction`` on a covered link, is a
*candidate* counterexample; it is rerun at ``dt / 2`` (the simulator
certifies each step exactly, so dt is the one discretisation parameter).  Only when the rerun fails too is it a confirmed
counterexample; otherwise it is reported as a discretisation artefact.
"""

from __future__ import annotations

import math
from typing import Any

from topo import SwarmlinkError

__all__: list[str] = []


def _covered_links(report) -> set[tuple[int, int]]:
    return {(lk["i"], lk["j"]) for lk in report.links if lk["covered"]}


def _infeasible_on(result, covered: set[tuple[int, int]]) -> list[list[int]]:
    """Covered links with an ``infeasible_direction`` event in ``result``."""
    hit: set[tuple[int, int]] = set()
    for e in result.events:
        if e.kind != "infeasible_direction":
            continue
        detail = e.detail or {}
        if e.link is not None:
            cand = [tuple(e.link)]
        elif "links" in detail:  # the robot's active links at that tick
            cand = [tuple(x) for x in detail["links"]]
        else:
            cand = [lk for lk in covered if set(e.robots) & set(lk)]
        for a, b in cand:
            if (min(a, b), max(a, b)) in covered:
                hit.add((min(a, b), max(a, b)))
    return [list(lk) for lk in sorted(hit)]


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
        parts.append(f"infeasible_direction on {n} covered link{'s' * (n != 1)}")
    return " and ".join(parts) or "none"


def _run(simulate, s, label: str, covered, **kw) -> tuple[dict[str, Any], Any]:
    res = simulate(s, mode="margin", **kw)
    opts = dict(getattr(res, "options", {}) or {})
    run = {
        "label": label,
        "dt": float(opts.get("dt", kw.get("dt") or s.control.dt)),
        "goal_tolerance": opts.get("goal_tolerance"),
        "outcome": res.outcome,
        "infeasible_on_covered": _infeasible_on(res, covered),
        "summary": _json_safe(res.summary()),
    }
    return run, res


def attach_simulation(report, s) -> None:
    """Fill ``report.simulation`` and ``report.counterexample`` (in place)."""
    import analysis

    simulate = analysis.simulate
    covered = _covered_links(report)
    sim: dict[str, Any] = {"mode": "margin", "runs": [], "candidate": False,
                           "confirmed": False, "artefact": False, "note": ""}  # fmt: skip
    report.simulation = sim
    report.counterexample = False
    try:
        first, res = _run(simulate, s, "run", covered)
    except SwarmlinkError as exc:  # polygon world, links broken at start
        sim["note"] = f"not simulated: {exc}"
        return
    sim["runs"].append(first)
    failed = first["outcome"] != "success" or bool(first["infeasible_on_covered"])
    if report.verdict != "covered":
        sim["note"] = (
            f"verdict {report.verdict}: the conjecture predicts nothing; "
            f"the run ends in {first['outcome']}"
        )
        return
    if not failed:
        sim["note"] = "the run agrees with the conjecture (success)"
        return
    sim["candidate"] = True
    # The simulator certifies every step exactly (closed-form link events),
    # so the one discretisation parameter to refine is the tick dt.
    second, _ = _run(simulate, s, "rerun at dt/2", covered, dt=first["dt"] / 2)
    sim["runs"].append(second)
    if second["outcome"] != "success" or second["infeasible_on_covered"]:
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
