"""``swarmlink check --simulate``: run Algorithm 1 and look for a counterexample.

Private helper of :mod:`analysis.report`.  The run uses margin mode with the
scenario's method and coupling.  A ``covered`` problem whose run does not end
in ``success``, or logs an ``infeasible_direction`` on a covered link, is a
*candidate* counterexample; it is rerun at ``dt / 2`` (and a ten times
tighter event tolerance).  Only when the rerun fails too is it a confirmed
counterexample; otherwise it is reported as a discretisation artefact.
"""

from __future__ import annotations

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
        if e.link is not None:
            link = (min(e.link), max(e.link))
            if link in covered:
                hit.add(link)
        else:
            robots = set(e.robots)
            hit.update(lk for lk in covered if robots & set(lk))
    return [list(lk) for lk in sorted(hit)]


def _run(simulate, s, label: str, covered, **kw) -> tuple[dict[str, Any], Any]:
    res = simulate(s, mode="margin", **kw)
    opts = dict(getattr(res, "options", {}) or {})
    run = {
        "label": label,
        "dt": float(opts.get("dt", kw.get("dt") or s.control.dt)),
        "tol": float(opts.get("tol", kw.get("tol") or float("nan"))),
        "outcome": res.outcome,
        "infeasible_on_covered": _infeasible_on(res, covered),
        "summary": res.summary(),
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
    kw: dict[str, Any] = {"dt": first["dt"] / 2}
    if first["tol"] == first["tol"]:  # not NaN
        kw["tol"] = first["tol"] / 10
    second, _ = _run(simulate, s, "rerun at dt/2", covered, **kw)
    sim["runs"].append(second)
    if second["outcome"] != "success" or second["infeasible_on_covered"]:
        sim["confirmed"] = True
        report.counterexample = True
        sim["note"] = (
            "COUNTEREXAMPLE to the conjecture: covered, yet both runs fail "
            f"({first['outcome']}, {second['outcome']})"
        )
    else:
        sim["artefact"] = True
        sim["note"] = (
            f"discretisation artefact: the run ended in {first['outcome']}, "
            "the rerun at dt/2 succeeds"
        )
