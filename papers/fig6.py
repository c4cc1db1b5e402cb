"""Fig. 6 of the paper: goal directions with no feasible direction.

A pair of robots whose range and line-of-sight constraints are both active.
For each robot, goal directions are swept around the full circle and each
one is passed with the robot's two constraint vectors to
:func:`analysis.feasible_direction`; the wedge drawn at each robot is made of
the swept directions for which it returned None (nothing is drawn by hand).

Left: margin mode (the simulator's default): the vectors are ``q_j - q_i``
(range) and ``(1 - s) n`` (LOS) from :func:`analysis.range_constraint` and
:func:`analysis.los_constraint`; the closest point is interior, so they are
perpendicular and each infeasible wedge spans 90 degrees.  Right: paper mode
after both constraints are violated with the link turned away from OL:
``-grad phi_range`` and ``-grad phi_los`` from the potentials are not
perpendicular (Remark 5.4 is looser than what holds), and the wedges are
narrower or wider than 90 degrees.

Checks: both constraints active (violated on the right); for each robot the
swept infeasible set is one arc, bounded by the directions of ``-v_range``
and ``-v_los`` to within the sweep step, as wide as the angle between
``v_range`` and ``v_los``; the bounding directions themselves are feasible
(closed half-planes); the batched :func:`analysis.feasible_directions`
agrees, and :func:`analysis.compose_directions` drops the goal exactly on
the arc while its direction keeps both constraints everywhere.

Run ``python papers/fig6.py [--out DIR] [--steps N] [--quick]``; writes ``fig6.png``.
"""

from __future__ import annotations

import sys

import matplotlib.pyplot as plt
import numpy as np
from _figkit import Checks, parser
from matplotlib.patches import Circle, Polygon

from analysis import (
    compose_directions,
    feasible_direction,
    feasible_directions,
    los_constraint,
    los_gradients,
    occlusion_line,
    range_constraint,
    range_gradients,
)
from topo import Disk, SphereWorld, line_of_sight

RHO, RANGE_MARGIN, LOS_MARGIN = 4.9, 0.2, 0.15


def _deg(v) -> float:
    return float(np.degrees(np.arctan2(v[1], v[0])) % 360)


def _angle(a, b) -> float:
    c = a @ b / np.hypot(*a) / np.hypot(*b)
    return float(np.degrees(np.arccos(np.clip(c, -1, 1))))


def sweep(vr, vl, steps: int):
    """Goal angles (deg), where feasible_direction returned None, and checks.

    Each goal direction goes through :func:`feasible_direction` one at a
    time; the batched :func:`feasible_directions` and
    :func:`compose_directions` are run on the same sweep for comparison.
    """
    th = np.arange(steps) * 360.0 / steps
    t = np.radians(th)
    G = np.stack([np.cos(t), np.sin(t)], axis=1)
    bad = np.array([feasible_direction([g, vr, vl]) is None for g in G])
    V = np.stack([G, np.broadcast_to(vr, G.shape), np.broadcast_to(vl, G.shape)], 1)
    same = np.array_equal(np.isnan(feasible_directions(V)[:, 0]), bad)
    U, dropped, _ = compose_directions(G, V[:, 1:])
    worst = min(
        float(np.min(U @ vr)) / np.hypot(*vr), float(np.min(U @ vl)) / np.hypot(*vl)
    )
    return th, bad, same and np.array_equal(dropped, bad), worst


def arc_of(th, bad):
    """(start, end) in degrees of the single circular run of True, or None."""
    if not bad.any() or bad.all():
        return None
    edges = np.flatnonzero(np.diff(bad.astype(int), append=int(bad[0])))
    if len(edges) != 2:
        return None  # more than one run
    step = th[1] - th[0]
    i0 = edges[0] + 1 if not bad[edges[0]] else edges[1] + 1  # first True index
    i0 %= len(th)
    i1 = edges[1] if bad[edges[1]] else edges[0]  # last True index
    return th[i0] - step / 2, th[i1] + step / 2


def check_robot(ck, name, vr, vl, steps):
    th, bad, dropped, worst = sweep(vr, vl, steps)
    step = 360.0 / steps
    arc = arc_of(th, bad)
    ck(arc is not None, f"{name}: the infeasible goal directions form one arc")
    if arc is None:
        return th, bad
    lo, hi = _deg(-vr), _deg(-vl)

    def cdist(a, b):
        return abs((a - b + 180) % 360 - 180)

    off = min(max(cdist(arc[0], lo), cdist(arc[1], hi)),
              max(cdist(arc[0], hi), cdist(arc[1], lo)))  # fmt: skip
    width = (arc[1] - arc[0]) % 360
    expect = _angle(vr, vl)
    ck(off <= step,
       f"{name}: arc {arc[0] % 360:.2f}..{arc[1] % 360:.2f} deg is bounded by -v_range "
       f"({lo:.2f}) and -v_los ({hi:.2f}) within the step {step:.3f}")  # fmt: skip
    ck(abs(width - expect) <= step,
       f"{name}: width {width:.2f} deg = angle(v_range, v_los) = {expect:.2f}")  # fmt: skip
    edge_ok = all(feasible_direction([-v, vr, vl]) is not None for v in (vr, vl))
    ck(edge_ok, f"{name}: the bounding goal directions themselves are feasible")
    ck(dropped and worst >= -1e-12,
       f"{name}: feasible_directions agrees; compose_directions drops the goal "
       f"exactly there and keeps both constraints (min u . v/|v| = {worst:.3f})")  # fmt: skip
    return th, bad


def draw_pair(ax, world, qi, qj, vecs, fans, title, ol=None):
    c, r = world.disk_centers[0], world.disk_radii[0]
    ax.add_patch(Circle(c, r, facecolor="0.75", edgecolor="0.3", zorder=1))
    ax.add_patch(Circle(c, r + LOS_MARGIN, fill=False, ls=":", ec="0.5", lw=1))
    if ol is not None:
        xs = np.array([-4.5, 4.5])
        tt = (xs - ol.point[0]) / ol.direction[0]
        ax.plot(*(ol.point + tt[:, None] * ol.direction).T, "--", color="tab:blue",
                lw=1.2, label="occlusion line OL")  # fmt: skip
    ax.plot(*np.stack([qi, qj]).T, "-", color="tab:orange", lw=2, label="link")
    R = 1.3
    for q, (th, bad), (vr, vl), name in zip(
        (qi, qj), fans, vecs, ("$q_i$", "$q_j$"), strict=True
    ):
        t = np.radians(th[bad])
        # the swept infeasible directions, in angular order around the robot
        t = np.sort((t - t[0] + np.pi) % (2 * np.pi) + t[0] - np.pi)
        pts = np.vstack([q, q + R * np.stack([np.cos(t), np.sin(t)], 1)])
        ax.add_patch(Polygon(pts, closed=True, color="tab:red", alpha=0.3, lw=0))
        for v, col in ((vr, "tab:green"), (vl, "tab:purple")):
            ax.annotate("", xy=q + 1.1 * v / np.hypot(*v), xytext=q,
                        arrowprops={"arrowstyle": "-|>", "color": col, "lw": 2})  # fmt: skip
        ax.plot(*q, "o", color="k", ms=7, zorder=5)
        dx = -0.3 if q[0] < 0 else 0.3
        ax.annotate(name, q, xytext=(q[0] + dx, q[1] + 0.3), fontsize=12, ha="center")
    ax.plot([], [], color="tab:green", lw=2, label="range direction")
    ax.plot([], [], color="tab:purple", lw=2, label="LOS direction")
    ax.plot([], [], lw=8, color="tab:red", alpha=0.3,
            label="goal directions with no feasible u")  # fmt: skip
    ax.set_title(title)
    ax.set_aspect("equal")
    ax.set_xlim(-4.5, 4.5)
    ax.set_ylim(-1.5, 2.7)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, fontsize=9)


def main(argv=None) -> int:
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=1440, help="goal directions swept")
    p.add_argument("--quick", action="store_true", help="sweep 360 directions only")
    args = p.parse_args(argv)
    if args.quick:
        args.steps = 360
    ck = Checks("fig6")
    world = SphereWorld(Disk([0, 0], 20), [Disk([0, 0], 1.0)])

    # ---- margin mode
    qi, qj = np.array([-2.2, 1.12]), np.array([2.55, 1.12])
    act_r, ri, rj = range_constraint(qi, qj, RHO, RANGE_MARGIN)
    act_l, li, lj, _ = los_constraint(world, qi, qj, LOS_MARGIN)
    ck(act_r and act_l, "margin mode: range and LOS constraints both active")
    ck(abs(ri @ li) < 1e-12 and abs(rj @ lj) < 1e-12,
       "margin mode: range and LOS vectors perpendicular (interior closest point)")  # fmt: skip
    fi = check_robot(ck, "margin q_i", ri, li, args.steps)
    fj = check_robot(ck, "margin q_j", rj, lj, args.steps)

    # ---- paper mode: both violated, link turned away from OL
    ol = occlusion_line([-2.2, 1.0], [2.2, 1.0])  # tangent to the disk
    pi, pj = np.array([-2.3, 0.55]), np.array([2.85, 0.85])
    ck(not line_of_sight(world, pi, pj) and np.hypot(*(pj - pi)) > RHO,
       "paper mode: LOS lost and out of range")  # fmt: skip
    gri, grj = range_gradients(pi, pj, RHO)
    gli, glj = los_gradients(pi, pj, ol, False)
    vi, vj = (-gri, -gli), (-grj, -glj)
    ang_i, ang_j = _angle(*vi), _angle(*vj)
    ck(abs(ang_i - 90) > 1 and abs(ang_j - 90) > 1,
       f"paper mode: -grad phi_range and -grad phi_los are not perpendicular "
       f"({ang_i:.1f} and {ang_j:.1f} deg; Remark 5.4 is looser)")  # fmt: skip
    pfi = check_robot(ck, "paper q_i", *vi, args.steps)
    pfj = check_robot(ck, "paper q_j", *vj, args.steps)

    fig, axes = plt.subplots(1, 2, figsize=(13, 5.6), layout="constrained")
    draw_pair(axes[0], world, qi, qj, ((ri, li), (rj, lj)), (fi, fj),
              "margin mode: both constraints active")  # fmt: skip
    draw_pair(axes[1], world, pi, pj, (vi, vj), (pfi, pfj),
              "paper mode: both violated, link turned", ol=ol)  # fmt: skip
    ck.save(fig, args.out, "fig6.png")
    plt.close(fig)
    return ck.exit_status()


if __name__ == "__main__":
    sys.exit(main())
