"""Path classes of a navigation function, separated by its stable manifolds (Remark 4.2).

Not a figure of the paper, but the picture behind its conjecture: a sphere
world with M = 4 obstacles, one robot's navigation function (contours of
psi), its M saddles, both branches of every saddle's stable manifold, and
descent paths from pairs of starts placed just on either side of each
branch.  Each descent is coloured by its crossing word (``topo.crossing_word``:
its homotopy class as a path, read on the world's cut system), so the two
members of a pair show up in different classes.

Checks (printed; exit 1 when one fails):

* the function is valid at its k and has exactly M saddles (Remark 4.2);
* for every branch, both starts of its pair descend to the goal, the
  segment between them crosses that saddle's stable manifold
  (``navfn.crosses_separatrix``) and ``topo.same_side`` on the two descents
  is False: they pass an obstacle on opposite sides;
* for every branch, a control pair on one side of it (offsets delta and
  3 delta) gives ``same_side`` True.

Run ``python papers/fig_classes.py [--out DIR]``; writes ``fig_classes.png``.
"""

from __future__ import annotations

import sys

import matplotlib.pyplot as plt
import numpy as np
from _figkit import Checks, parser

import navfn
from analysis.plot import plot_navfn
from topo import Disk, SphereWorld, crossing_word, cut_system, same_side

WORLD = SphereWorld(
    Disk([0.0, 0.0], 10.0),
    [Disk([1.0, 3.2], 1.4), Disk([2.2, -2.6], 1.2), Disk([-2.0, 0.2], 0.9),
     Disk([5.0, 0.8], 0.8)],
)  # fmt: skip
GOAL = np.array([-7.0, 0.5])
K = 4.0


def branch_pair(world, branch: np.ndarray, delta: float, fraction: float = 0.5):
    """Starts ``mid +- delta n`` at ``fraction`` of the branch's arclength."""
    seg = np.diff(branch, axis=0)
    s = np.r_[0.0, np.cumsum(np.hypot(*seg.T))]
    k = int(np.clip(np.searchsorted(s, fraction * s[-1]), 1, len(branch) - 1))
    tangent = branch[k] - branch[k - 1]
    tangent = tangent / np.hypot(*tangent)
    normal = np.array([-tangent[1], tangent[0]])
    mid = branch[k - 1] + (fraction * s[-1] - s[k - 1]) * tangent
    d = min(delta, 0.2 * float(world.clearance(mid)))
    return mid, normal, d


def main(argv=None) -> int:
    args = parser(__doc__.splitlines()[0]).parse_args(argv)
    ck = Checks("fig_classes")
    nf = navfn.NavigationFunction(WORLD, GOAL, K)
    valid = navfn.validity(nf)
    cps = navfn.critical_points(nf)
    saddles = [c for c in cps if c.kind == "saddle"]
    m = len(WORLD.obstacles)
    ck(bool(valid.valid), f"navigation function valid at k = {K:g}")
    ck(len(saddles) == m, f"{len(saddles)} saddles for M = {m} obstacles (Remark 4.2)")
    seps = navfn.separatrices(nf)

    starts, tags = [], []
    for si, (_, a, b) in enumerate(seps):
        for bi, br in enumerate((a, b)):
            br = np.asarray(br)
            mid, n, d = branch_pair(WORLD, br, 0.25)
            starts += [mid + d * n, mid - d * n, mid + 3 * d * n]
            tags.append((si, bi, d))
    starts = np.asarray(starts)
    ck(bool(np.all(WORLD.contains(starts))), "every start is in free space")
    flows = navfn.trace_flows(nf, starts)
    ck(all(f.status == navfn.FlowStatus.GOAL for f in flows),
       f"all {len(flows)} descents reach the goal")  # fmt: skip
    paths = [np.asarray(f.path) for f in flows]
    words = [crossing_word(WORLD, p) for p in paths]

    for t, (si, bi, d) in enumerate(tags):
        p, q, r = paths[3 * t : 3 * t + 3]
        sp, sq = starts[3 * t], starts[3 * t + 1]
        crossing = [c for c in navfn.crosses_separatrix(nf, sp, sq, seps=seps)
                    if np.allclose(c.saddle.position, saddles_pos(seps)[si])]  # fmt: skip
        split = same_side(WORLD, p, q)
        control = same_side(WORLD, p, r)
        print(f"  saddle S{si} branch {'ab'[bi]}: starts +-{d:.3g} across it, words "
              f"{words[3 * t]} | {words[3 * t + 1]}; same_side = {split}; "
              f"control pair same_side = {control}")  # fmt: skip
        ck(
            len(crossing) > 0,
            f"S{si}{'ab'[bi]}: the pair's segment crosses S{si}'s manifold",
        )
        ck(not split, f"S{si}{'ab'[bi]}: descents across it pass on opposite sides")
        ck(
            control,
            f"S{si}{'ab'[bi]}: descents on one side of it pass on the same side",
        )

    fig, ax = plt.subplots(figsize=(10.5, 9.5), layout="constrained")
    plot_navfn(nf, ax=ax, seps=seps)
    for si, (s, a, b) in enumerate(seps):
        for br in (a, b):
            ax.plot(*np.asarray(br).T, color="tab:red", lw=2.4, zorder=5)
        ax.annotate(f"S{si}", s.position, xytext=(7, -14), textcoords="offset points",
                    fontsize=10, fontweight="bold", zorder=8,
                    bbox={"boxstyle": "round,pad=0.1", "fc": "white", "ec": "none",
                          "alpha": 0.8})  # fmt: skip
    cuts = cut_system(WORLD)
    for p0, p1 in zip(*cuts.segments(25.0), strict=True):
        end = p0 + (p1 - p0) * ray_length(WORLD, p0, cuts.direction) / 25.0
        ax.plot(*np.c_[p0, end], color="0.35", ls=":", lw=1.0, zorder=3)
    ax.plot([], [], color="0.35", ls=":", lw=1.0, label="cuts (words read here)")
    palette = [c for i, c in enumerate(plt.get_cmap("tab10").colors) if i != 3]
    classes = {w: palette[c % 10] for c, w in enumerate(dict.fromkeys(words))}
    seen = set()
    for t in range(len(tags)):
        for k in (0, 1):
            idx = 3 * t + k
            w = words[idx]
            ax.plot(*paths[idx].T, color=classes[w], lw=1.4, zorder=4,
                    label=None if w in seen else f"descent, word {w}")  # fmt: skip
            seen.add(w)
            ax.scatter(*starts[idx], s=22, color=classes[w], edgecolor="black",
                       lw=0.5, zorder=7)  # fmt: skip
    ax.text(0.0, -0.09, "crossing word: x_j for each crossing of cut j (obstacle "
            "O(j-1)) from its right to its left, looking up the cut; x_j^-1 the other "
            "way", transform=ax.transAxes, fontsize=8)  # fmt: skip
    ax.set_title(
        f"Remark 4.2: {len(saddles)} saddles, both branches of each stable manifold (red),\n"
        f"descents from either side of every branch, coloured by crossing word "
        f"(goal {GOAL.tolist()}, k = {K:g})",
        fontsize=11,
    )
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False)
    ck.save(fig, args.out, "fig_classes.png")
    plt.close(fig)
    return ck.exit_status()


def ray_length(world, p, d) -> float:
    """Length of the ray p + t d up to the workspace circle."""
    c, r = world.boundary.center, world.boundary.radius
    f = p - c
    b = f @ d
    return float(-b + np.sqrt(b * b - (f @ f - r * r)))


def saddles_pos(seps) -> list[np.ndarray]:
    return [np.asarray(s.position) for s, _, _ in seps]


if __name__ == "__main__":
    sys.exit(main())
