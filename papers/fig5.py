"""Fig. 5 of the paper: Algorithm 1 on a set of vectors.

Left: five vectors of very different lengths (Algorithm 1 normalises them),
the cone they span, its extreme vectors ``v_a`` and ``v_b``, their rotations
``Rot(+90) v_a`` and ``Rot(-90) v_b``, the set of feasible directions (the
intersection of the half-planes ``u . v_i >= 0``) and the returned ``u`` for
``alpha = 0.5``.  ``v_a`` and ``v_b`` are read back from
:func:`analysis.feasible_direction` itself: with ``alpha = 1`` it returns
``Rot(+90) v_a``, with ``alpha = 0`` ``Rot(-90) v_b``.  Right: a set that
positively spans the plane, for which it returns None.

Checks: ``v_a`` and ``v_b`` are input directions; every input lies in the
cone from ``v_a`` counter-clockwise to ``v_b`` (``v_a x v_i >= 0``,
``v_b x v_i <= 0``, as in Algorithm 1); ``u . v_i >= 0`` for every input and
every alpha in a sweep; at ``alpha = 0.5`` ``u`` is the cone's bisector; the
answer does not change when the vectors are rescaled; the right-hand set
gives None, agreeing with ``scipy.optimize.linprog``.

Run ``python papers/fig5.py [--out DIR]``; writes ``fig5.png``.
"""

from __future__ import annotations

import sys

import matplotlib.pyplot as plt
import numpy as np
from _figkit import Checks, parser
from matplotlib.patches import Wedge
from scipy.optimize import linprog

from analysis import feasible_direction

V_FEASIBLE = np.array([[2.0, 0.4], [0.9, 1.3], [0.05, 0.6], [-0.55, 0.7], [3e-4, 1e-4]])
V_SPANNING = np.array([[1.0, 0.2], [-0.4, 1.0], [-0.9, -0.6], [0.3, -1.0]])


def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _unit(v):
    return v / np.hypot(v[..., 0], v[..., 1])[..., None]


def _deg(v):
    return float(np.degrees(np.arctan2(v[1], v[0])))


def _arrow(ax, v, color, lw=2.0, ls="-", label=None, text=None, off=(0, 0), ha="left"):
    ax.annotate("", xy=v, xytext=(0, 0),
                arrowprops={"arrowstyle": "-|>", "color": color, "lw": lw, "ls": ls})  # fmt: skip
    if label:
        ax.plot([], [], color=color, lw=lw, ls=ls, label=label)
    if text:
        ax.annotate(text, v, xytext=off, textcoords="offset points", fontsize=11,
                    color=color, ha=ha)  # fmt: skip


def lp_positive_margin(V) -> float:
    """max t s.t. u . v_i/|v_i| >= t, d . u = 1 for the best d of +-e1, +-e2."""
    W = _unit(V)
    A = np.hstack([-W, np.ones((len(W), 1))])
    best = -np.inf
    for d in ([1, 0], [-1, 0], [0, 1], [0, -1]):
        res = linprog([0, 0, -1], A_ub=A, b_ub=np.zeros(len(W)),
                      A_eq=[[d[0], d[1], 0]], b_eq=[1],
                      bounds=[(-1, 1), (-1, 1), (-2, 2)], method="highs")  # fmt: skip
        best = max(best, -res.fun)
    return best


def main(argv=None) -> int:
    args = parser(__doc__.splitlines()[0]).parse_args(argv)
    ck = Checks("fig5")
    V, W = V_FEASIBLE, _unit(V_FEASIBLE)
    u = feasible_direction(V, alpha=0.5)
    ra = feasible_direction(V, alpha=1.0)  # Rot(+90) v_a
    rb = feasible_direction(V, alpha=0.0)  # Rot(-90) v_b
    va = np.array([ra[1], -ra[0]])
    vb = np.array([-rb[1], rb[0]])
    ck(np.min(np.hypot(*(W - va).T)) < 1e-12 and np.min(np.hypot(*(W - vb).T)) < 1e-12,
       f"v_a ({_deg(va):.1f} deg) and v_b ({_deg(vb):.1f} deg) are input directions")  # fmt: skip
    ck(np.all(_cross(va, W) >= -1e-12) and np.all(_cross(vb, W) <= 1e-12),
       "every v_i lies between them: v_a x v_i >= 0 and v_b x v_i <= 0")  # fmt: skip
    alphas = np.linspace(0, 1, 101)
    worst = min(float(np.min(W @ feasible_direction(V, alpha=a))) for a in alphas)
    ck(worst >= -1e-12, f"u . v_i >= 0 for every alpha in [0, 1] (min {worst:.3f})")
    bis = _unit(va + vb)
    ck(np.allclose(u, bis, atol=1e-12), "alpha = 0.5 gives the cone's bisector")
    scales = np.array([1e-300, 1.0, 1e200, 7.0, 1e5])[:, None]
    ck(np.allclose(feasible_direction(V * scales), u, atol=1e-12),
       "magnitudes do not matter (vectors rescaled by 1e-300 .. 1e200)")  # fmt: skip
    ck(feasible_direction(V_SPANNING) is None, "the spanning set gives None")
    t = lp_positive_margin(V_SPANNING)
    ck(t < -1e-6, f"linprog agrees: no u != 0 with u . v_i >= 0 (best margin {t:.3f})")
    t = lp_positive_margin(V)
    ck(t > 1e-6, f"linprog agrees the left set is feasible (margin {t:.3f})")

    fig, axes = plt.subplots(1, 2, figsize=(12.5, 6.2), layout="constrained")
    ax = axes[0]
    # feasible directions: the arc from Rot(-90) v_b to Rot(+90) v_a
    ax.add_patch(Wedge((0, 0), 1.45, _deg(rb), _deg(ra), color="tab:green", alpha=0.12))
    ax.add_patch(Wedge((0, 0), 1.0, _deg(va), _deg(vb), color="tab:blue", alpha=0.18))
    ax.plot([], [], lw=8, color="tab:blue", alpha=0.3, label="cone of the $v_i$")
    ax.plot([], [], lw=8, color="tab:green", alpha=0.25,
            label=r"feasible: $u \cdot v_i \geq 0\ \forall i$")  # fmt: skip
    offsets = [(8, -10), (4, 0), (-16, 6), (-22, -2), (6, 2)]
    for k, w in enumerate(W):
        _arrow(ax, w, "0.35", lw=1.5, label="unit $v_i$" if k == 0 else None)
        ax.annotate(f"$v_{k + 1}$", w, xytext=offsets[k], textcoords="offset points",
                    fontsize=11, color="0.3")  # fmt: skip
    mags = "\n".join(f"$|v_{k + 1}|$ = {np.hypot(*v):.2g}" for k, v in enumerate(V))
    ax.text(1.65, -0.05, "input lengths\n" + mags, va="top", ha="right", fontsize=9,
            bbox={"fc": "white", "ec": "0.7"})  # fmt: skip
    _arrow(ax, va * 1.15, "tab:blue", lw=2.5, text="$v_a$", off=(6, -4))
    _arrow(ax, vb * 1.15, "tab:blue", lw=2.5, text="$v_b$", off=(-20, 2))
    _arrow(
        ax,
        ra,
        "tab:orange",
        ls="--",
        text=r"$\bar v_a$ = Rot(+90) $v_a$",
        off=(-4, 8),
        ha="right",
    )
    _arrow(
        ax, rb, "tab:orange", ls="--", text=r"$\bar v_b$ = Rot(-90) $v_b$", off=(8, 4)
    )
    _arrow(ax, 1.3 * u, "tab:red", lw=3, label=r"$u$, $\alpha = 0.5$",
           text="u", off=(4, 2))  # fmt: skip
    ax.set_title("Algorithm 1: a feasible set of vectors")
    ax = axes[1]
    for k, w in enumerate(_unit(V_SPANNING)):
        _arrow(ax, w, "0.35", lw=1.5)
        off = (4, 3) if w[0] > -0.5 else (-22, -8)
        ax.annotate(f"$v_{k + 1}$", w, xytext=off, textcoords="offset points",
                    fontsize=10, color="0.3")  # fmt: skip
    ax.text(0, -1.45, "they positively span the plane:\nfeasible_direction returns None",
            ha="center", va="center", fontsize=11)  # fmt: skip
    ax.set_title("no closed half-plane holds them all")
    for ax, ylim in zip(axes, ((-0.7, 1.75), (-1.7, 1.7)), strict=True):
        ax.set_aspect("equal")
        ax.set_xlim(-1.7, 1.7)
        ax.set_ylim(*ylim)
        ax.axhline(0, color="0.85", lw=0.8, zorder=0)
        ax.axvline(0, color="0.85", lw=0.8, zorder=0)
        ax.set_xlabel("x")
        ax.set_ylabel("y")
    axes[0].legend(loc="lower left", fontsize=9)
    ck.save(fig, args.out, "fig5.png")
    plt.close(fig)
    return ck.exit_status()


if __name__ == "__main__":
    sys.exit(main())
