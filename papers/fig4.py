"""Fig. 4 of the paper: the geometry of the line-of-sight potential.

Robot i moves up past a disk while robot j moves up less.  The exact instant
line of sight is lost comes from :func:`topo.link_broken_during`; the
occlusion line OL is :func:`analysis.occlusion_line` of the two positions at
that instant.  Left: paper mode, the distances ``d(q_i, OL)``, ``d(q_j, OL)``
and each robot's ``-grad phi_los`` after the loss.  Right: margin mode, an
earlier instant when the link is within ``los_margin`` of the disk, with the
closest point at parameter ``s``, the normal ``n`` and the constraint vectors
``(1 - s) n``, ``s n`` from :func:`analysis.los_constraint`.

Checks: LOS holds at the start and at the loss instant and fails at the end;
OL is tangent to the disk; ``los_potential`` equals the squared shapely
distance to OL; the two LOS gradients are parallel, point the same way and
differ in length (Remark 5.5 is looser); moving along ``-grad`` reduces the
distance; the margin vectors match finite differences of the clearance and
are perpendicular to the link at an interior closest point.

Run ``python papers/fig4.py [--out DIR]``; writes ``fig4.png``.
"""

from __future__ import annotations

import sys

import matplotlib.pyplot as plt
import numpy as np
import shapely
from _figkit import Checks, parser
from matplotlib.patches import Circle

from analysis import (
    los_constraint,
    los_gradients,
    los_potential,
    occlusion_line,
)
from topo import Disk, SphereWorld, line_of_sight, link_broken_during
from topo._segments import segment_point_distance

RHO = 20.0
MARGIN = 0.3


def _disk(ax, c, r):
    ax.add_patch(Circle(c, r, facecolor="0.75", edgecolor="0.3", zorder=1))
    ax.text(*c, "O", ha="center", va="center", fontsize=12, zorder=2)


def _robot(ax, q, name, color="tab:red", dx=0.0, dy=0.25):
    ax.plot(*q, "o", color=color, ms=8, zorder=5)
    ax.annotate(name, q, xytext=(q[0] + dx, q[1] + dy), fontsize=11, ha="center")


def main(argv=None) -> int:
    args = parser(__doc__.splitlines()[0]).parse_args(argv)
    ck = Checks("fig4")
    c, r = np.array([1.5, 0.0]), 1.0
    world = SphereWorld(Disk([0, 0], 30), [Disk(c, r)])
    qi0, qi1 = np.array([-4.0, -2.2]), np.array([-4.0, 1.1])
    qj0, qj1 = np.array([4.0, -1.6]), np.array([4.0, -0.4])

    # ---- the instant LOS is lost, exactly
    t = link_broken_during(world, qi0, qi1, qj0, qj1, RHO)
    ck(t is not None and 0 < t < 1, f"LOS is lost during the motion, at t* = {t:.6f}")
    qis, qjs = qi0 + t * (qi1 - qi0), qj0 + t * (qj1 - qj0)
    ck(bool(line_of_sight(world, qi0, qj0)), "LOS holds at the start")
    ck(bool(line_of_sight(world, qis, qjs)), "LOS holds at t* (tangency counts)")
    ck(not line_of_sight(world, qi1, qj1), "LOS fails at the end")
    ol = occlusion_line(qis, qjs)
    m = np.array([-ol.direction[1], ol.direction[0]])
    gap = abs((c - ol.point) @ m)
    ck(abs(gap - r) < 1e-6, f"OL is tangent to the disk: d(centre, OL) = {gap:.8f}")

    # ---- paper mode after the loss
    phi_i = los_potential(qi1, qj1, ol, False)
    phi_j = los_potential(qj1, qi1, ol, False)
    line = shapely.LineString(
        [ol.point - 50 * ol.direction, ol.point + 50 * ol.direction]
    )
    di = shapely.distance(shapely.Point(qi1), line)
    dj = shapely.distance(shapely.Point(qj1), line)
    ck(np.isclose(phi_i, di**2) and np.isclose(phi_j, dj**2),
       f"phi_los = d^2(q, OL): {phi_i:.4f} = {di:.4f}^2, {phi_j:.4f} = {dj:.4f}^2")  # fmt: skip
    gi, gj = los_gradients(qi1, qj1, ol, False)
    crs = gi[0] * gj[1] - gi[1] * gj[0]
    ck(abs(crs) < 1e-12 and gi @ gj > 0, "the two LOS gradients are parallel, same way")
    ck(not np.allclose(gi, gj),
       f"... but not equal: |g_i| = {np.hypot(*gi):.3f}, |g_j| = {np.hypot(*gj):.3f}")  # fmt: skip
    h = 1e-3
    ck(los_potential(qi1 - h * gi, qj1, ol, False) < phi_i,
       "moving along -grad phi_los brings robot i back towards OL")  # fmt: skip

    # ---- margin mode at an earlier instant
    tm = t - 0.04
    qim, qjm = qi0 + tm * (qi1 - qi0), qj0 + tm * (qj1 - qj0)
    act, vi, vj, ob = los_constraint(world, qim, qjm, MARGIN)
    clear = segment_point_distance(qim, qjm, c) - r
    ck(act and ob == 0 and 0 < clear <= MARGIN,
       f"margin mode: LOS constraint active at t = {tm:.4f}, clearance {clear:.4f}")  # fmt: skip
    e = np.eye(2) * 1e-6
    fdi = [(segment_point_distance(qim + e[k], qjm, c) - segment_point_distance(qim - e[k], qjm, c)) / 2e-6 for k in range(2)]  # fmt: skip
    fdj = [(segment_point_distance(qim, qjm + e[k], c) - segment_point_distance(qim, qjm - e[k], c)) / 2e-6 for k in range(2)]  # fmt: skip
    ck(np.allclose(vi, fdi, atol=1e-6) and np.allclose(vj, fdj, atol=1e-6),
       "(1 - s) n and s n are the clearance's gradients (finite differences)")  # fmt: skip
    s = float(np.hypot(*vj))
    n = vj / s
    ck(0 < s < 1 and abs(n @ (qjm - qim)) < 1e-9,
       f"closest point interior (s = {s:.3f}): n is perpendicular to the link")  # fmt: skip

    # ---- figure
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.6), layout="constrained")
    xs = np.array([-5.2, 5.2])
    for ax in axes:
        _disk(ax, c, r)
        ax.plot(*np.stack([qi0, qi1]).T, ":", color="0.5", lw=1)
        ax.plot(*np.stack([qj0, qj1]).T, ":", color="0.5", lw=1)
        ax.set_aspect("equal")
        ax.set_xlim(-5.6, 5.6)
        ax.set_ylim(-3.8, 2.2)
        ax.set_xlabel("x")
        ax.set_ylabel("y")
    ax = axes[0]
    # OL extended across the frame
    tt = (xs - ol.point[0]) / ol.direction[0]
    ol_pts = ol.point + tt[:, None] * ol.direction
    ax.plot(*ol_pts.T, "--", color="tab:blue", lw=1.5, label="occlusion line OL")
    ax.plot(*np.stack([qis, qjs]).T, "-", color="tab:green", lw=2,
            label="link at $t^*$ (last LOS)")  # fmt: skip
    ax.plot(
        *np.stack([qi1, qj1]).T,
        "-",
        color="tab:red",
        lw=2,
        label="link after: LOS lost",
    )
    for q, g, name, dx in ((qi1, gi, "$q_i$", -0.5), (qj1, gj, "$q_j$", 0.5)):
        foot = q - g / 2
        ax.plot(*np.stack([q, foot]).T, "-", color="k", lw=1)
        _robot(ax, q, name, dx=dx, dy=0.2)
        d = np.hypot(*(q - foot))
        ax.annotate(f"d = {d:.2f}", (q + foot) / 2, xytext=(6 if dx > 0 else -58, 0),
                    textcoords="offset points", fontsize=10)  # fmt: skip
        ax.annotate("", xy=q - 0.6 * g / np.hypot(*g), xytext=q,
                    arrowprops={"arrowstyle": "-|>", "color": "tab:purple", "lw": 2})  # fmt: skip
    ax.plot([], [], color="tab:purple", lw=2, label=r"$-\nabla\phi_{los}$ (unit)")
    _robot(ax, qis, "", color="tab:green")
    _robot(ax, qjs, "", color="tab:green")
    ax.set_title(r"paper mode: $\phi_{los} = d^2(q, OL)$ after LOS is lost")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, fontsize=9)

    ax = axes[1]
    p = qim + s * (qjm - qim)
    ax.plot(*np.stack([qim, qjm]).T, "-", color="tab:orange", lw=2,
            label=f"link, clearance {clear:.2f} <= margin {MARGIN}")  # fmt: skip
    ax.add_patch(Circle(c, r + MARGIN, fill=False, ls="--", ec="0.5", lw=1))
    ax.plot(*np.stack([c + r * n, p]).T, "-", color="k", lw=1)
    ax.plot(*p, "s", color="k", ms=5)
    ax.annotate(f"closest point, s = {s:.2f}", p, xytext=(p[0] + 0.25, p[1] + 0.35),
                fontsize=10)  # fmt: skip
    ax.annotate("", xy=p + 0.5 * n, xytext=p,
                arrowprops={"arrowstyle": "-|>", "color": "k", "lw": 1.5})  # fmt: skip
    ax.text(*(p + 0.55 * n + np.array([0.12, -0.05])), "n", fontsize=12)
    for q, v, name, dx in ((qim, vi, "$q_i$", -0.5), (qjm, vj, "$q_j$", 0.5)):
        _robot(ax, q, name, color="tab:orange", dx=dx, dy=-0.45)
        ax.annotate("", xy=q + 2.5 * v, xytext=q,
                    arrowprops={"arrowstyle": "-|>", "color": "tab:purple", "lw": 2})  # fmt: skip
    ax.annotate(f"(1-s) n = {np.hypot(*vi):.2f} n", qim + 2.5 * vi, xytext=(4, 4),
                textcoords="offset points", fontsize=10)  # fmt: skip
    ax.annotate(f"s n = {s:.2f} n", qjm + 2.5 * vj, xytext=(-60, 6),
                textcoords="offset points", fontsize=10)  # fmt: skip
    ax.plot([], [], ls="--", color="0.5", label="obstacle + los_margin")
    ax.set_title(r"margin mode: constraint vectors $u\cdot v \geq 0$ (drawn 2.5x)")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, fontsize=9)
    ck.save(fig, args.out, "fig4.png")
    plt.close(fig)
    return ck.exit_status()


if __name__ == "__main__":
    sys.exit(main())
