"""Fig. 2 of the paper: a cycle of G* whose loop changes homotopy class.

``examples/fig2_infeasible.json``: three robots linked in a triangle.  At the
start the triangle's loop encloses obstacle O0 (word ``x1``); at the goal it
encloses nothing (word ``1``).  Every link holds at both ends, yet no motion
keeps all three links: a loop cannot change its free homotopy class while
its edges stay in free space.  The script draws both frames with the loop
and its word, and states the verdict of ``swarmlink check`` (computed by
:func:`analysis.feasibility_report`).

Checks: the start word is not trivial, the goal word is trivial, they are
not conjugate, every link holds at both ends, and the report's verdict is
``infeasible`` with ``cycle_homotopy`` failing on cycle 0.

Run ``python papers/fig2.py [--out DIR]``; writes ``fig2.png``.
"""

from __future__ import annotations

import sys

import matplotlib.pyplot as plt
from _figkit import EXAMPLES, Checks, parser

from analysis import feasibility_report, load_scenario
from analysis.plot import plot_scenario
from topo import comm_graph, loop_word


def main(argv=None) -> int:
    args = parser(__doc__.splitlines()[0]).parse_args(argv)
    ck = Checks("fig2")
    s = load_scenario(EXAMPLES / "fig2_infeasible.json")
    cyc = [0, 1, 2, 0]
    words = {}
    for name, pos in (("start", s.starts), ("goal", s.goals)):
        words[name] = loop_word(s.world, pos[cyc])
        G = comm_graph(s.world, pos, s.rho_max)
        ck(
            all(G.has_edge(i, j) for i, j in s.links),
            f"every link of G* holds at {name}",
        )
    ws, wg = words["start"], words["goal"]
    print(f"  loop 0-1-2-0: word at start {ws}, at goal {wg}")
    ck(not ws.is_trivial, f"start loop encloses an obstacle (word {ws})")
    ck(wg.is_trivial, f"goal loop is null-homotopic (word {wg})")
    ck(ws.is_conjugate(wg) is None, "the two words are not conjugate")

    report = feasibility_report(s)
    chk = {c.name: c for c in report.checks}
    witness = (report.cycles.get("witness") or {}).get("cycles", [])
    print(f"  swarmlink check verdict: {report.verdict}")
    print(f"  cycle_homotopy: {chk['cycle_homotopy'].detail}")
    ck(report.verdict == "infeasible", "feasibility_report verdict is infeasible")
    ck(chk["cycle_homotopy"].status == "fail" and witness == [0],
       "cycle_homotopy fails with cycle 0 as the witness")  # fmt: skip

    fig, axes = plt.subplots(1, 2, figsize=(11, 5.6), layout="constrained")
    for ax, name, pos, w in zip(
        axes, ("start", "goal"), (s.starts, s.goals), (ws, wg), strict=True
    ):
        plot_scenario(s, ax=ax, at=name)
        ax.get_legend().remove()
        loop = pos[cyc]
        col = "tab:red" if not w.is_trivial else "tab:green"
        ax.fill(*loop.T, color=col, alpha=0.18, zorder=2)
        ax.plot(*loop.T, color=col, lw=2.2, zorder=3)
        what = "encloses O0" if not w.is_trivial else "null-homotopic"
        sym = "q°" if name == "start" else "qᶠ"
        ax.set_title(f"{name} {sym}: loop 0-1-2-0, word {w} ({what})", fontsize=11)
        ax.set_xlim(-10.5, 10.5)
        ax.set_ylim(-10.5, 10.5)
    fig.suptitle(
        f"Fig. 2: the cycle's loop changes class ({ws} -> {wg}, not conjugate)\n"
        f"swarmlink check: {report.verdict.upper()} (cycle_homotopy fails on cycle 0)",
        fontsize=12,
    )
    ck.save(fig, args.out, "fig2.png")
    plt.close(fig)
    return ck.exit_status()


if __name__ == "__main__":
    sys.exit(main())
