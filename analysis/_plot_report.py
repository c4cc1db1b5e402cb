"""Figures of scenarios, navigation functions and feasibility reports.

Private implementation of :func:`analysis.plot.plot_scenario`,
:func:`analysis.plot.plot_navfn` and :func:`analysis.plot.plot_report`.
"""

from __future__ import annotations

import numpy as np

from topo import Polygon

__all__ = ["plot_scenario", "plot_navfn", "plot_report"]

_START, _GOAL = "tab:blue", "tab:green"
_BAD = "tab:red"
_MANY = 30  # robots or cycles: above this, label only what is offending
_SEP_COLORS = ("tab:purple", "tab:orange", "tab:brown", "tab:pink", "tab:olive")


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(8, 6.5))
    return ax


def _legend(ax) -> None:
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False)


def _world(ax, world) -> None:
    from matplotlib.patches import Circle
    from matplotlib.patches import Polygon as MPolygon

    c, r = world.boundary.center, world.boundary.radius
    ax.add_patch(Circle(c, r, fill=False, lw=1.5, color="black"))
    for o, ob in enumerate(world.obstacles):
        if isinstance(ob, Polygon):
            ax.add_patch(MPolygon(ob.vertices, closed=True, color="0.6", zorder=1))
            p = ob.representative_point()
        else:
            ax.add_patch(Circle(ob.center, ob.radius, color="0.6", zorder=1))
            p = ob.center
        ax.annotate(f"O{o}", p, ha="center", va="center", fontsize=8, zorder=2)
    m = 0.04 * r
    ax.set_xlim(c[0] - r - m, c[0] + r + m)
    ax.set_ylim(c[1] - r - m, c[1] + r + m)
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")


def _graph(ax, s, pos, color: str, label: str, marker: str, holds=None) -> None:
    for k, (i, j) in enumerate(s.links):
        ok = True if holds is None else holds[k]
        ax.plot(
            *pos[[i, j]].T,
            color=color if ok else _BAD,
            ls="-" if ok else "--",
            lw=1.2 if ok else 2.0,
            zorder=3,
        )
    ax.scatter(*pos.T, s=28 if len(pos) <= _MANY else 8, marker=marker,
               color=color, zorder=4, label=label)  # fmt: skip
    if len(pos) <= _MANY:  # beyond that the numbers would only hide the robots
        for i, p in enumerate(pos):
            ax.annotate(
                str(i), p, xytext=(3, 3), textcoords="offset points", fontsize=7
            )


def plot_scenario(scenario, ax=None, at: str = "start"):
    """Draw the world, the robots and G* at the start, the goal or both.

    Parameters
    ----------
    scenario : Scenario
    ax : matplotlib.axes.Axes, optional
    at : {"start", "goal", "both"}

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg")
    >>> from analysis import load_scenario
    >>> ax = plot_scenario(load_scenario("examples/fig7.json"), at="both")
    >>> ax.get_aspect()
    1.0
    """
    if at not in ("start", "goal", "both"):
        raise ValueError(f"at must be 'start', 'goal' or 'both', got {at!r}")
    ax = _axes(ax)
    _world(ax, scenario.world)
    if at in ("start", "both"):
        _graph(ax, scenario, scenario.starts, _START, "start, G*", "o")
    if at in ("goal", "both"):
        _graph(ax, scenario, scenario.goals, _GOAL, "goal, G*", "s")
    _legend(ax)
    return ax


def _branches(ax, seps, color: str, label: str | None) -> None:
    for _, a, b in seps:
        for br in (a, b):
            ax.plot(*np.asarray(br).T, color=color, lw=1.3, zorder=5, label=label)
            label = None


def plot_navfn(nf, ax=None, seps=None, levels: int = 25):
    """Contours of psi for one robot, its critical points and separatrices.

    Parameters
    ----------
    nf : navfn.NavigationFunction
    ax : matplotlib.axes.Axes, optional
    seps : list, optional
        ``navfn.separatrices(nf)`` (computed when omitted); both branches of
        every saddle's stable manifold are drawn.
    levels : int
        Number of contour levels of ``psi = k log gamma - log beta`` (spaced
        by quantiles of psi over the grid).

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg")
    >>> from topo import Disk, SphereWorld
    >>> from navfn import NavigationFunction
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    >>> ax = plot_navfn(NavigationFunction(w, [-5, 0], k=4))
    >>> len(ax.lines) >= 2   # the two branches of the saddle's manifold
    True
    """
    import navfn

    ax = _axes(ax)
    world = nf.world
    _world(ax, world)
    c, r = world.boundary.center, world.boundary.radius
    g = np.linspace(-r, r, 240)
    X, Y = np.meshgrid(g + c[0], g + c[1])
    pts = np.column_stack([X.ravel(), Y.ravel()])
    free = np.asarray(world.contains(pts))
    Z = np.full(len(pts), np.nan)
    Z[free] = nf.psi(pts[free])
    Z[~np.isfinite(Z)] = np.nan
    Z = Z.reshape(X.shape)
    fin = Z[np.isfinite(Z)]
    if fin.size:
        lv = np.unique(np.quantile(fin, np.linspace(0.01, 0.99, levels)))
        cs = ax.contour(X, Y, Z, levels=lv, cmap="viridis", linewidths=0.6, zorder=2)
        cb = ax.figure.colorbar(
            cs,
            ax=ax,
            shrink=0.7,
            location="bottom",
            label="psi = k log gamma - log beta",
        )
        cb.set_ticks(lv[:: max(1, len(lv) // 6)])
        cb.ax.xaxis.set_major_formatter("{x:.3g}")
    cps = navfn.critical_points(nf)
    if seps is None:
        seps = navfn.separatrices(nf)
    _branches(ax, seps, "tab:red", "stable manifolds")
    style = {
        "goal": ("*", "gold", 160),
        "minimum": ("v", "tab:red", 60),
        "saddle": ("X", "black", 60),
        "maximum": ("^", "tab:blue", 60),
        "degenerate": ("D", "magenta", 60),
    }
    seen = set()
    for cp in cps:
        kind = "goal" if cp.is_goal else cp.kind
        m, col, size = style[kind]
        lab = (
            None
            if kind in seen
            else ("spurious minimum" if kind == "minimum" else kind)
        )
        seen.add(kind)
        ax.scatter(*cp.position, marker=m, s=size, color=col, edgecolor="black",
                   zorder=6, label=lab)  # fmt: skip
    ax.set_title(
        f"navigation function, goal {np.round(nf.goal, 3).tolist()}, k = {nf.k:g}"
    )
    _legend(ax)
    return ax


def _loop(pos, robots) -> np.ndarray:
    return pos[np.asarray(robots, dtype=int)]


def plot_report(report, scenario, ax=None):
    """Draw a feasibility report: world, G*, cycles, offending evidence.

    Shows the world and G* at start (blue) and goal (green); each
    fundamental cycle of G* labelled with its words at start and goal (the
    witness cycles in red); links that do not hold (red dashed); the
    separatrices of the robots named in failing checks, with each offending
    link segment and its crossing point highlighted; and, for links whose
    descents pass an obstacle on opposite sides, the two descent paths.

    Parameters
    ----------
    report : FeasibilityReport
    scenario : Scenario
        The scenario the report was made from.
    ax : matplotlib.axes.Axes, optional

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> import matplotlib; matplotlib.use("Agg")
    >>> from analysis import load_scenario, feasibility_report
    >>> s = load_scenario("examples/fig7.json")
    >>> ax = plot_report(feasibility_report(s), s)
    >>> ax.get_title().splitlines()[0]
    'verdict: COVERED'
    """
    s = scenario
    ax = _axes(ax)
    _world(ax, s.world)
    hs = [lk["links_at_start"] == "pass" for lk in report.links]
    hg = [lk["links_at_goal"] == "pass" for lk in report.links]
    _graph(ax, s, s.starts, _START, "start, G*", "o", hs)
    _graph(ax, s, s.goals, _GOAL, "goal, G*", "s", hg)
    cyc = report.cycles
    witness = set((cyc.get("witness") or {}).get("cycles", []))
    rows, bad_rows = [], []
    all_cycles = cyc.get("cycles", [])
    for c in all_cycles:
        bad = c["index"] in witness or not (c["trivial_start"] and c["trivial_goal"])
        if len(all_cycles) > 12 and not bad:
            continue  # many cycles: draw and list only the offending ones
        for pos in (s.starts, s.goals):
            loop = _loop(pos, c["robots"])
            if bad:
                ax.fill(*loop.T, color=_BAD, alpha=0.15, zorder=2)
                ax.plot(*loop.T, color=_BAD, lw=2.5, zorder=3)
            mid = pos[list(c["edge"])].mean(axis=0)  # the cycle's closing link
            ax.annotate(f"c{c['index']}", mid, ha="center", va="center", fontsize=7,
                        color=_BAD if bad else "0.2", zorder=7,
                        bbox={"boxstyle": "round,pad=0.15", "fc": "white",
                              "ec": _BAD if bad else "0.5", "alpha": 0.85})  # fmt: skip
        path = "-".join(map(str, c["robots"]))
        path = path if len(path) <= 24 else path[:21] + "..."
        (bad_rows if bad else rows).append(
            f"c{c['index']} ({path}): {c['word_start_text']} -> {c['word_goal_text']}"
            + ("  NOT conjugate" if c["index"] in witness else "")
        )
    rows = bad_rows + rows
    if all_cycles:
        head = f"{len(all_cycles)} cycles, word at start -> goal"
        if len(all_cycles) > 12:
            head += f" ({len(bad_rows)} not trivial)" if bad_rows else ": all 1 -> 1"
        more = f"\n... {len(rows) - 12} more" if len(rows) > 12 else ""
        ax.text(1.02, 0.0, head + (":\n" if rows else "") + "\n".join(rows[:12]) + more,
                transform=ax.transAxes, fontsize=7, va="bottom",
                family="monospace")  # fmt: skip
    work = report.work
    named: list[int] = []
    for lk in report.links:
        for cr in lk.get("crossings", []):
            named.append(cr["function"])
    named += [r["i"] for r in report.robots if r["status"] == "fail"]
    named = list(dict.fromkeys(named))
    if work is not None:
        for n, r in enumerate(named[:5]):
            _branches(ax, work.separatrices[r], _SEP_COLORS[n % 5],
                      f"separatrices of robot {r}")  # fmt: skip
    first = True
    for lk in report.links:
        for cr in lk.get("crossings", []):
            pos = s.starts if cr["segment"] == "start" else s.goals
            seg = pos[[lk["i"], lk["j"]]]
            ax.plot(*seg.T, color="orange", lw=4, alpha=0.8, zorder=4,
                    label="segment crossing a separatrix" if first else None)  # fmt: skip
            ax.scatter(*cr["point"], marker="o", s=50, facecolor="none",
                       edgecolor=_BAD, lw=2, zorder=8)  # fmt: skip
            first = False
    first = True
    if work is not None:
        for lk in report.links:
            if lk.get("flow_same_side") == "fail":
                for r in (lk["i"], lk["j"]):
                    ax.plot(*work.flows[r].T, color="tab:cyan", lw=1, ls=":", zorder=3,
                            label="descents on opposite sides" if first else None)  # fmt: skip
                    first = False
    fails = [c.name for c in report.checks if c.status in ("fail", "skip")]
    sub = ("not passed: " + ", ".join(fails)) if fails else "all checks pass"
    ax.set_title(f"verdict: {report.verdict.upper()}\n{sub}", fontsize=10)
    _legend(ax)
    return ax
