"""Fig. 3 of the paper: trajectories that keep line of sight and ones that do not.

One disk obstacle.  Robot i passes above it in both frames; robot j passes
above it too (right frame) or below it (left frame).  For each pair the
script computes, from the trajectories alone:

* ``topo.same_side(world, path_i, path_j)``: whether the loop
  ``lambda_ij = [q_i(t)] . [q_i^f -> q_j^f] . [q_j(t)]^-1 . [q_j^o -> q_i^o]``
  is null-homotopic (its word is ``topo.lambda_word``);
* the exact first instant at which the link's segment meets the obstacle,
  from ``topo.links_broken_during`` on every linear step of the
  synchronised polylines (range is not at issue here: rho_max is huge).

Checks: the pair on the same side keeps line of sight at every instant and
``same_side`` is True; the split pair loses it and ``same_side`` is False
(Sect. III.C: same side is necessary for keeping the link).

Run ``python papers/fig3.py [--out DIR]``; writes ``fig3.png``.
"""

from __future__ import annotations

import sys

import matplotlib.pyplot as plt
import numpy as np
from _figkit import Checks, parser

from topo import Disk, World, lambda_word, links_broken_during, same_side

WORLD = World(Disk([0.0, 0.0], 8.0), [Disk([0.0, 0.0], 1.5)])
T = np.linspace(0.0, 1.0, 61)
X = -6.0 + 12.0 * T
PATH_I = np.c_[X, 2.2 + 1.2 * np.sin(np.pi * T)]  # above the disk
PATHS_J = {
    "keeps": np.c_[X, 0.6 + 1.6 * np.sin(np.pi * T)],  # above, under robot i
    "loses": np.c_[X, 0.6 - 2.8 * np.sin(np.pi * T)],  # below the disk
}


def first_loss(path_i: np.ndarray, path_j: np.ndarray) -> float | None:
    """Exact first time (in [0, 1]) the link fails, or None if it never does."""
    t = links_broken_during(
        WORLD, path_i[:-1], path_i[1:], path_j[:-1], path_j[1:], 1e6
    )
    bad = np.flatnonzero(np.isfinite(t))
    if not len(bad):
        return None
    k = int(bad[0])
    return float(T[k] + t[k] * (T[k + 1] - T[k]))


def draw(ax, path_i, path_j, title: str) -> None:
    from matplotlib.patches import Circle

    ax.add_patch(Circle((0, 0), 1.5, color="0.6", zorder=1))
    ax.annotate("O0", (0, 0), ha="center", va="center", fontsize=9, zorder=2)
    loop = np.vstack([path_i, path_j[::-1], path_i[:1]])
    lam = lambda_word(WORLD, path_i, path_j)
    ax.fill(*loop.T, color="tab:green" if lam.is_trivial else "tab:red", alpha=0.12,
            zorder=0, label=f"loop lambda_ij, word {lam}")  # fmt: skip
    for k in range(0, len(T), 6):
        a, b = path_i[k], path_j[k]
        ok = np.isnan(links_broken_during(WORLD, a, a, b, b, 1e6)[0])
        ax.plot(*np.c_[a, b], color="tab:green" if ok else "tab:red",
                ls="-" if ok else "--", lw=1.0, zorder=2)  # fmt: skip
    ax.plot([], [], color="tab:green", lw=1, label="link segment, line of sight")
    ax.plot([], [], color="tab:red", ls="--", lw=1, label="link segment, blocked")
    ax.plot(*path_i.T, color="tab:blue", lw=2.2, zorder=3, label="robot i")
    ax.plot(*path_j.T, color="tab:orange", lw=2.2, zorder=3, label="robot j")
    for p, c in ((path_i, "tab:blue"), (path_j, "tab:orange")):
        ax.scatter(*p[0], marker="o", s=40, color=c, zorder=4)
        ax.scatter(*p[-1], marker="s", s=40, color=c, zorder=4)
    ax.annotate("start", path_i[0], xytext=(-6.3, 4.2), fontsize=9, ha="center")
    ax.annotate("goal", path_i[-1], xytext=(6.3, 4.2), fontsize=9, ha="center")
    ax.set_xlim(-7.2, 7.2)
    ax.set_ylim(-3.6, 4.8)
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_title(title, fontsize=10)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, fontsize=8,
              frameon=False)  # fmt: skip


def main(argv=None) -> int:
    args = parser(__doc__.splitlines()[0]).parse_args(argv)
    ck = Checks("fig3")
    fig, axes = plt.subplots(1, 2, figsize=(12, 5.4), layout="constrained")
    for ax, name in zip(axes, ("loses", "keeps"), strict=True):
        pj = PATHS_J[name]
        ss = same_side(WORLD, PATH_I, pj)
        lam = lambda_word(WORLD, PATH_I, pj)
        t_loss = first_loss(PATH_I, pj)
        lost = "never" if t_loss is None else f"at t = {t_loss:.3f}"
        print(f"  pair that {name} LOS: same_side = {ss}, lambda_ij = {lam}, "
              f"line of sight first lost: {lost}")  # fmt: skip
        if name == "keeps":
            ck(ss, "same-side pair: topo.same_side is True")
            ck(
                t_loss is None,
                "same-side pair keeps line of sight at every instant (exact)",
            )
        else:
            ck(not ss, "split pair: topo.same_side is False")
            ck(t_loss is not None, "split pair loses line of sight (exact event time)")
        head = "keeps line of sight" if t_loss is None else "loses line of sight"
        draw(ax, PATH_I, pj,
             f"{head}: same_side = {ss}, lambda_ij = {lam}\n"
             f"line of sight first lost: {lost}")  # fmt: skip
    fig.suptitle("Fig. 3: a link survives only if both robots pass the obstacle "
                 "on the same side", fontsize=12)  # fmt: skip
    ck.save(fig, args.out, "fig3.png")
    plt.close(fig)
    return ck.exit_status()


if __name__ == "__main__":
    sys.exit(main())
