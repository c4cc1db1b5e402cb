"""Plain-text rendering of a FeasibilityReport (private; see analysis.report)."""

from __future__ import annotations

from typing import Any

__all__: list[str] = []

_SHORT = {
    "links_at_start": "start",
    "links_at_goal": "goal",
    "navfn_validity": "navfn",
    "separatrix_crossing": "separatrix",
    "flow_same_side": "same_side",
}


def _link_line(lk: dict[str, Any]) -> str:
    cells = " ".join(f"{lk.get(n, 'skip'):>{len(s)}}" for n, s in _SHORT.items())
    return f"{lk['i']:>5} {lk['j']:>4}  {cells}  {'yes' if lk['covered'] else 'NO'}"


def _simulation_lines(sim: dict[str, Any]) -> list[str]:
    out = ["", "simulation (margin mode):"]
    for run in sim.get("runs", []):
        out.append(
            f"  {run['label']}: outcome {run['outcome']} "
            f"(dt {run['dt']:g}); "
            f"no feasible direction for the goal and a covered link's own "
            f"constraints: {run['infeasible_on_covered'] or 'none'}; joint only "
            f"(not a counterexample): {run.get('joint_infeasible_links') or 'none'}"
        )
    if sim.get("note"):
        out.append(f"  {sim['note']}")
    return out


def _simulated(report) -> str:
    sim = report.simulation
    if sim is None:
        return ""
    if not sim["runs"]:
        return "  (not simulated)"
    out = f"  (simulated: {sim['runs'][0]['outcome']}"
    if report.counterexample:
        out += "; COUNTEREXAMPLE confirmed"
    elif sim["artefact"]:
        out += "; discretisation artefact"
    return out + ")"


def format_report(report, name: str) -> str:
    """Verdict, compact table of checks, per-link table, details."""
    sm = report.summary
    world = "sphere world" if sm["sphere_world"] else "polygon world"
    lines = [
        f"{name}: {sm['n_robots']} robots, {sm['n_links']} links, "
        f"{sm['n_obstacles']} obstacles ({world})",
        f"verdict: {report.verdict.upper()}" + _simulated(report),
    ]
    lines += [f"  {r}" for r in report.reasons]
    lines += ["", f"{'check':<20} {'status':<7} {'effect':<11} detail"]
    for c in report.checks:
        lines.append(f"{c.name:<20} {c.status:<7} {c.effect:<11} {c.detail}")
    links = report.links
    if links:
        n_cov = sum(lk["covered"] for lk in links)
        lines += ["", f"links: {n_cov} of {len(links)} covered"]
        shown = links if len(links) <= 20 else [lk for lk in links if not lk["covered"]]
        if shown:
            head = " ".join(_SHORT.values())
            lines.append(f"{'i':>5} {'j':>4}  {head}  covered")
            lines += [_link_line(lk) for lk in shown]
        if len(shown) < len(links):
            lines.append(f"  ({len(links) - len(shown)} covered links not listed)")
    details = []
    for lk in links:
        for c in lk.get("crossings", []):
            details.append(
                f"  link ({lk['i']}, {lk['j']}): {c['segment']} segment crosses "
                f"branch {c['branch']} of robot {c['function']}'s saddle "
                f"[{c['saddle'][0]:.4g}, {c['saddle'][1]:.4g}] (obstacle "
                f"{c['obstacle']}) at [{c['point'][0]:.4g}, {c['point'][1]:.4g}], "
                f"t = {c['t']:.3f}"
            )
        if lk.get("same_side", {}).get("status") == "fail":
            details.append(
                f"  link ({lk['i']}, {lk['j']}): descents on opposite sides, "
                f"lambda_ij = {lk['same_side']['word']}"
            )
    for r in report.robots:
        if r["status"] == "fail":
            fl = r["flow"]
            details.append(
                f"  robot {r['i']}: {', '.join(r['reasons'])}; k_bound "
                f"{r['k_bound']:.4g}; descent ends at [{fl['end'][0]:.4g}, "
                f"{fl['end'][1]:.4g}] ({fl['status']})"
            )
        if "k_intervals" in r:
            iv = ", ".join(f"[{a:.4g}, {b:.4g}]" for a, b in r["k_intervals"])
            details.append(
                f"  robot {r['i']}: valid k intervals {iv or 'none'}; k = "
                f"{r['k']:g} {'inside' if r['k_in_valid_interval'] else 'OUTSIDE'}"
            )
    if details:
        lines += ["", "details:", *details]
    if report.simulation is not None:
        lines += _simulation_lines(report.simulation)
    return "\n".join(lines)
