"""Shared body of ``papers/fig7.py`` and ``papers/fig8.py`` (not a public API).

Runs a bundled scenario with :func:`analysis.simulate` (options from the
file unless given on the command line), draws frames in the style of the
paper's Figs. 7 and 8 (robots as red circles, links green when kept, orange
when a constraint is active, red when lost), writes an animation, and checks
- independently of the simulator's own bookkeeping, with
:func:`topo.links_broken_during` over every recorded step - that every link
of G* was kept and that every robot reached its goal.
"""

from __future__ import annotations

import numpy as np
from _figkit import EXAMPLES, Checks, parser

from analysis import load_scenario, simulate
from analysis.plot import animate, plot_run
from topo import links_broken_during


def links_kept(s, r) -> list[bool]:
    """Per link: held over every recorded step (exact swept test)."""
    X = r.positions
    ok = []
    for i, j in s.links:
        t = links_broken_during(
            s.world, X[:-1, i], X[1:, i], X[:-1, j], X[1:, j], s.rho_max
        )
        ok.append(bool(np.all(np.isnan(t))))
    return ok


def main(name: str, description: str, argv=None, frames: int = 4) -> int:
    p = parser(description)
    p.add_argument("--mode", choices=["margin", "paper"], default=None)
    p.add_argument("--method", choices=["paper", "goal_closest"], default=None)
    p.add_argument("--coupling", choices=["cooperative", "one_sided"], default=None)
    p.add_argument("--no-animation", action="store_true")
    args = p.parse_args(argv)
    import matplotlib.pyplot as plt

    ck = Checks(name)
    s = load_scenario(EXAMPLES / f"{name}.json")
    r = simulate(s, mode=args.mode, method=args.method, coupling=args.coupling)
    o = r.options
    tag = (
        ""
        if (args.mode, args.method, args.coupling) == (None, None, None)
        else (f"_{o['mode']}_{o['method']}_{o['coupling']}")
    )
    print(
        f"{name}: {s.n_robots} robots, {len(s.links)} links; mode {o['mode']}, "
        f"method {o['method']}, coupling {o['coupling']}, dt {o['dt']}"
    )
    print(r.format(f"{name}.json"))
    # frames like the paper's: the swarm at evenly spaced instants
    times = np.linspace(0, r.times[-1], frames)
    fig, axes = plt.subplots(1, frames, figsize=(4.2 * frames, 4.6))
    for k, (ax, t) in enumerate(zip(axes, times, strict=True)):
        plot_run(r, s, ax=ax, snapshots=0, time=t)
        ax.set_title(f"frame {k + 1}: t = {t:.1f} s", fontsize=11)
        ax.set_xlabel("")
        ax.set_ylabel("")
    fig.suptitle(
        f"{name}: {s.n_robots} robots keeping {len(s.links)} links "
        f"({o['mode']} mode, method {o['method']}) - outcome {r.outcome}",
        fontsize=12,
    )
    fig.tight_layout()
    ck.save(fig, args.out, f"{name}{tag}_frames.png")
    plt.close(fig)
    ax = plot_run(r, s, snapshots=5)
    ax.set_title(
        f"{name}: trajectories, outcome {r.outcome} at t = {r.times[-1]:.1f} s"
    )
    ck.save(ax.figure, args.out, f"{name}{tag}_run.png")
    plt.close(ax.figure)
    if not args.no_animation:
        path = animate(r, s, args.out / f"{name}{tag}.gif", max_frames=150)
        ck.written.append(path)
        print(f"  wrote {path}")
    kept = links_kept(s, r)
    ck(
        all(kept),
        f"every link of G* kept at every instant (exact swept check of "
        f"{len(r.times) - 1} steps): {sum(kept)} of {len(kept)}",
    )
    ck(
        bool(r.reached.all()),
        f"every robot reached its goal: {int(r.reached.sum())} of {s.n_robots}",
    )
    ck(r.outcome == "success", f"outcome success (got {r.outcome}: {r.message})")
    return ck.exit_status()
