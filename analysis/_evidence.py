"""Evidence gathering for the feasibility report (private; see analysis.report).

Each function computes the raw evidence of one check, once, batched over
links or robots; :mod:`analysis.report` turns it into statuses and a verdict.
The navigation-function work (critical points, separatrices, descent flows)
is done once per robot in :func:`robot_evidence` and reused by every check.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import networkx as nx
import numpy as np

import navfn
from topo import (
    PathError,
    Polygon,
    SphereWorld,
    Word,
    World,
    check_cycles,
    comm_graph,
    crossing_word,
    line_of_sight,
)

from ._validate import one_line
from .scenario import Scenario

__all__: list[str] = []

TRACE_TOL = 1e-6
"""Tracing tolerance of the separatrices and descents (navfn's default is
1e-8).  ``benchmarks/check_report_tolerance.py`` shows that on 200 seeded
random scenarios 1e-6 changes no check's status and no per-link flag, at
about half the cost."""


def _pt(p) -> list[float]:
    return [float(x) for x in np.asarray(p, dtype=float).ravel()[:2]]


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


# --------------------------------------------------------------------- links


def link_states(s: Scenario, at: str) -> list[dict[str, Any]]:
    """Per desired link at ``at`` ("start"/"goal"): range, LOS, blockers."""
    pos = s.starts if at == "start" else s.goals
    if not s.links:
        return []
    idx = np.array(s.links, dtype=int)
    a, b = pos[idx[:, 0]], pos[idx[:, 1]]
    dist = np.hypot(*(b - a).T)
    los = np.atleast_1d(line_of_sight(s.world, a, b))
    G = comm_graph(s.world, pos, s.rho_max)
    single: dict[int, World] = {}
    out = []
    for k, (i, j) in enumerate(s.links):
        in_range = bool(dist[k] <= s.rho_max)
        blocking: list[int] = []
        if not los[k]:
            for o, ob in enumerate(s.world.obstacles):
                if o not in single:
                    single[o] = World(s.world.boundary, [ob])
                if not line_of_sight(single[o], a[k], b[k]):
                    blocking.append(o)
        reasons = ([] if in_range else ["range"]) + (
            [] if los[k] else ["line of sight"]
        )
        clear = G.edges[i, j]["clearance"] if G.has_edge(i, j) else None
        out.append(
            {
                "holds": not reasons,
                "distance": float(dist[k]),
                "in_range": in_range,
                "line_of_sight": bool(los[k]),
                "blocking": blocking,
                "clearance": None if clear is None else _finite(clear),
                "reasons": reasons,
            }
        )
    return out


def graph_evidence(s: Scenario) -> dict[str, Any]:
    """Connectivity of G(q_start), G(q_goal) and the components of G*."""
    out: dict[str, Any] = {}
    for at, pos in (("start", s.starts), ("goal", s.goals)):
        G = comm_graph(s.world, pos, s.rho_max)
        comps = sorted((sorted(c) for c in nx.connected_components(G)), key=min)
        out[at] = {"connected": len(comps) == 1, "components": comps}
    gs = nx.Graph()
    gs.add_nodes_from(range(s.n_robots))
    gs.add_edges_from(s.links)
    out["desired_components"] = sorted(
        (sorted(c) for c in nx.connected_components(gs)), key=min
    )
    return out


def cycle_evidence(s: Scenario, usable: list[bool]) -> dict[str, Any]:
    """``topo.check_cycles`` on the links with line of sight at both ends.

    A link without line of sight at start or goal is no path, so its cycles
    cannot be read; the condition on the remaining links is still necessary.
    """
    links = [e for e, ok in zip(s.links, usable, strict=True) if ok]
    omitted = [list(e) for e, ok in zip(s.links, usable, strict=True) if not ok]
    try:
        rep = check_cycles(s.world, links, s.starts, s.goals)
    except PathError as exc:  # pragma: no cover - usable links have LOS
        return {"checked": False, "reason": one_line(str(exc)), "omitted": omitted}
    return {"checked": True, "omitted": omitted, **rep.to_dict()}


def convexity(world: World) -> list[dict[str, Any]]:
    """Per obstacle: kind, convex, reflex vertex indices (polygons)."""
    out = []
    for o, ob in enumerate(world.obstacles):
        if isinstance(ob, Polygon):
            v = ob.vertices  # counter-clockwise
            e = np.roll(v, -1, axis=0) - v
            cross = e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - (
                e[:, 1] * np.roll(e, -1, axis=0)[:, 0]
            )
            reflex = ((np.flatnonzero(cross < 0) + 1) % len(v)).tolist()
            out.append({"obstacle": o, "kind": "polygon", "convex": not reflex,
                        "reflex_vertices": sorted(reflex)})  # fmt: skip
        else:
            out.append({"obstacle": o, "kind": "disk", "convex": True,
                        "reflex_vertices": []})  # fmt: skip
    return out


# -------------------------------------------------------------------- robots


@dataclass
class NavfnWork:
    """Navigation-function results per robot, computed once and shared."""

    functions: list
    critical: list[list]
    certified: list[bool]
    validity: list
    separatrices: list[list[tuple]]
    flows: list[np.ndarray]
    flow_status: list[str]
    flow_message: list[str]
    k_bounds: list[float]
    k_intervals: list[list[tuple[float, float]]] | None = None
    words: list[Word | None] = field(default_factory=list)


def _flow_results(nfs, starts: np.ndarray, tol: float):
    """Descent paths with their end status (``navfn.FlowStatus`` values)."""
    res = navfn.trace_flows(nfs, starts, tol=tol)
    return (
        [np.asarray(r.path, dtype=float) for r in res],
        [r.status.value for r in res],
        [str(r.message or "") for r in res],
    )


def navfn_work(
    s: Scenario, k_intervals: bool = False, tol: float = TRACE_TOL
) -> NavfnWork:
    """All navigation-function work of the report, batched across robots."""
    assert isinstance(s.world, SphereWorld)
    ks = s.robot_k
    F = navfn.NavigationFunctions(s.world, s.goals, ks)  # one batch for the flows
    nfs = [F[i] for i in range(len(F))]  # one function per robot: critical points
    cps, cert = [], []
    for nf in nfs:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", navfn.CertificationWarning)
            cps.append(navfn.critical_points(nf))
        cert.append(
            not any(issubclass(w.category, navfn.CertificationWarning) for w in caught)
        )
    val = [navfn.validity(nf, c) for nf, c in zip(nfs, cps, strict=True)]
    saddles = [[c for c in cc if c.kind == "saddle"] for cc in cps]
    seps = navfn.separatrices_many(F, saddles=saddles, tol=tol)
    paths, status, msgs = _flow_results(F, s.starts, tol)
    kb = [float(navfn.k_bound(s.world, g)) for g in s.goals]
    kint = None
    if k_intervals:
        kint = [
            navfn.valid_k_intervals(
                s.world, g, min(1.0, float(k)), max(b if math.isfinite(b) else 1e3, k)
            )
            for g, k, b in zip(s.goals, ks, kb, strict=True)
        ]
    words: list[Word | None] = []
    for p, st in zip(paths, status, strict=True):
        try:
            words.append(crossing_word(s.world, p) if st == "goal" else None)
        except PathError:
            words.append(None)
    return NavfnWork(nfs, cps, cert, val, seps, paths, status, msgs, kb, kint, words)


def robot_record(s: Scenario, w: NavfnWork, i: int) -> dict[str, Any]:
    """JSON-ready evidence of robot ``i``'s navigation function and flow."""
    v = w.validity[i]
    k = float(s.robot_k[i])
    p = w.flows[i]
    reasons = []
    for c in v.spurious_minima:
        x, y = _pt(c.position)
        reasons.append(f"spurious minimum at [{x:.4g}, {y:.4g}]")
    if v.degenerate:
        reasons.append(f"{len(v.degenerate)} degenerate critical point(s)")
    if not v.saddle_count_ok:
        reasons.append(f"{v.n_saddles} saddles for {v.n_obstacles} obstacles")
    if not v.index_ok:
        reasons.append(f"Poincare-Hopf index {v.index} != {1 - v.n_obstacles}")
    if not w.certified[i]:
        reasons.append("critical points not certified complete (validity unproven)")
    if w.flow_status[i] != "goal":
        reasons.append(f"descent from the start ends at a {w.flow_status[i]}")
    rec: dict[str, Any] = {
        "i": i,
        "status": "fail" if reasons else "pass",
        "reasons": reasons,
        "k": k,
        "valid": bool(v.valid),
        "certified": bool(w.certified[i]),
        "spurious_minima": [_pt(c.position) for c in v.spurious_minima],
        "degenerate": [_pt(c.position) for c in v.degenerate],
        "n_saddles": int(v.n_saddles),
        "saddles": [
            {"position": _pt(c.position), "obstacle": c.obstacle}
            for c, _, _ in w.separatrices[i]
        ],
        "k_bound": _finite(w.k_bounds[i]),
        "k_above_bound": bool(k > w.k_bounds[i]),
        "flow": {
            "status": w.flow_status[i],
            "descends_to_goal": w.flow_status[i] == "goal",
            "end": _pt(p[-1]),
            "length": float(np.hypot(*np.diff(p, axis=0).T).sum()),
            "n_points": len(p),
            "message": w.flow_message[i],
        },
    }
    if w.k_intervals is not None:
        iv = [[float(a), float(b)] for a, b in w.k_intervals[i]]
        rec["k_intervals"] = iv
        rec["k_in_valid_interval"] = any(a <= k <= b for a, b in iv)
    return rec


class _Edges:
    """The edges of one function's separatrix polylines, concatenated once."""

    def __init__(self, seps: list[tuple]) -> None:
        polys, sid, bid = [], [], []
        for i, (_, ba, bb) in enumerate(seps):
            for j, br in enumerate((ba, bb)):
                br = np.asarray(br, dtype=float)
                polys.append(br)
                sid.append(np.full(len(br) - 1, i))
                bid.append(np.full(len(br) - 1, j))
        self.seps = seps
        if polys:
            self.start = np.concatenate([p[:-1] for p in polys])
            self.end = np.concatenate([p[1:] for p in polys])
            self.sid, self.bid = np.concatenate(sid), np.concatenate(bid)

    def crossings(self, a: np.ndarray, b: np.ndarray) -> list[tuple]:
        """``navfn.crosses_separatrix`` of segment a-b, sorted by ``t``.

        The same predicates, with every function's separatrix edges
        concatenated once; returns ``(saddle, point, branch, t)`` tuples.
        """
        ab = b - a
        if not np.any(ab != 0) or not self.seps:
            return []
        start, end = self.start, self.end
        o1 = ab[0] * (start[:, 1] - a[1]) - ab[1] * (start[:, 0] - a[0])
        o2 = ab[0] * (end[:, 1] - a[1]) - ab[1] * (end[:, 0] - a[0])
        cand = np.flatnonzero((o1 >= 0) != (o2 >= 0))
        if not cand.size:
            return []
        e = end[cand] - start[cand]
        st = start[cand]
        den = ab[0] * e[:, 1] - ab[1] * e[:, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = ((st[:, 0] - a[0]) * e[:, 1] - (st[:, 1] - a[1]) * e[:, 0]) / den
        ok = (t >= 0) & (t <= 1)
        idx, t, e, st = cand[ok], t[ok], e[ok], st[ok]
        p1, p2 = o1[idx], o2[idx]
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = p1 / (p1 - p2)
        pts = st + e * lam[:, None]
        pts = np.where((p1 == 0)[:, None], st, pts)
        pts = np.where((p2 == 0)[:, None], end[idx], pts)
        touch = np.zeros(len(idx), bool)
        if len(idx) > 1:  # a touch from the right at a vertex: both its edges
            same = (np.diff(idx) == 1) & (p2[:-1] == 0) & (p1[1:] == 0)
            same &= self.sid[idx[:-1]] == self.sid[idx[1:]]
            same &= self.bid[idx[:-1]] == self.bid[idx[1:]]
            touch[:-1] |= same
            touch[1:] |= same
        out = [
            (self.seps[self.sid[i]][0], pts[m], int(self.bid[i]), float(t[m]))
            for m, i in enumerate(idx)
            if not touch[m]
        ]
        out.sort(key=lambda c: c[3])
        return out


def link_crossings(s: Scenario, w: NavfnWork) -> list[list[dict[str, Any]]]:
    """Per link: its start and goal segments' separatrix crossings.

    The separatrices are those of both robots' functions; the crossings are
    :func:`navfn.crosses_separatrix`'s.
    """
    edges: dict[int, _Edges] = {}
    out = []
    for i, j in s.links:
        found = []
        for at, pos in (("start", s.starts), ("goal", s.goals)):
            for r in (i, j):
                if r not in edges:
                    edges[r] = _Edges(w.separatrices[r])
                for sad, point, branch, t in edges[r].crossings(pos[i], pos[j]):
                    found.append(
                        {
                            "segment": at,
                            "function": r,
                            "saddle": _pt(getattr(sad, "position", sad)),
                            "obstacle": getattr(sad, "obstacle", None),
                            "branch": branch,
                            "point": _pt(point),
                            "t": t,
                        }
                    )
        out.append(found)
    return out


def link_same_side(s: Scenario, w: NavfnWork, usable: list[bool]) -> list[dict]:
    """Per link: whether the two pure descent flows pass obstacles on the same side.

    The word is ``lambda_ij = W_i e_f W_j^-1 e_o^-1`` (:func:`topo.same_side`).
    """
    out = []
    for (i, j), ok in zip(s.links, usable, strict=True):
        if not ok:
            out.append({"status": "skip", "reason": "link has no line of sight "
                        "at start or goal", "word": None})  # fmt: skip
            continue
        bad = [r for r in (i, j) if w.words[r] is None]
        if bad:
            r = bad[0]
            why = (
                f"descent of robot {r} ends at a {w.flow_status[r]}"
                if w.flow_status[r] != "goal"
                else f"descent of robot {r} leaves free space"
            )
            out.append({"status": "skip", "reason": why, "word": None})
            continue
        e_o = crossing_word(s.world, [s.starts[i], s.starts[j]], check=False)
        e_f = crossing_word(s.world, [s.goals[i], s.goals[j]], check=False)
        lam = w.words[i] * e_f * w.words[j].inverse() * e_o.inverse()
        out.append(
            {
                "status": "pass" if lam.is_trivial else "fail",
                "reason": ""
                if lam.is_trivial
                else "the flows pass an obstacle on opposite sides",
                "word": str(lam),
            }
        )
    return out
