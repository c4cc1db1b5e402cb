"""Generate the bundled scenarios ``examples/fig7.{json,toml}``, ``fig8.json``,
``fig2_infeasible.json`` and ``split.json``.

In the spirit of Figs. 7 and 8 of the paper: a disk workspace with disk
obstacles (a sphere world), a group of robots on the left that must reach a
formation on the right through a gate between two obstacles.  Each desired
link is 0.7-0.95 rho_max long at start and goal (so range constraints become
active when the group squeezes through), has line of sight there, and no
cycle of G* encloses an obstacle at start or goal.

Run ``python papers/make_examples.py`` from the repository root.  The output
is deterministic (seeded jitter, rejection sampling with a fixed seed).
"""

from __future__ import annotations

import sys
from pathlib import Path

import networkx as nx
import numpy as np

from analysis import Control, Scenario, save_scenario
from topo import Disk, ScenarioError, SphereWorld, comm_graph

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
LENGTH_RANGE = (0.7, 0.95)  # link length / rho_max at start and goal
MIN_CLEARANCE = 0.5  # robots keep this distance from every boundary
MIN_SEPARATION = 1.0  # between robots


def winding_number(polygon: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Winding number of closed ``polygon`` (k, 2) around each point (m, 2)."""
    a = polygon[None, :, :] - points[:, None, :]
    b = np.roll(polygon, -1, axis=0)[None, :, :] - points[:, None, :]
    cross = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    up = (a[..., 1] <= 0) & (b[..., 1] > 0) & (cross > 0)
    down = (a[..., 1] > 0) & (b[..., 1] <= 0) & (cross < 0)
    return up.sum(axis=1) - down.sum(axis=1)


def feasible(s: Scenario) -> bool:
    """All the properties promised above, at start and at goal."""
    gstar = nx.Graph(s.links)
    cycles = list(nx.simple_cycles(gstar))
    centers = s.world.disk_centers
    for pos in (s.starts, s.goals):
        G = comm_graph(s.world, pos, s.rho_max)
        if not all(G.has_edge(i, j) for i, j in s.links):
            return False
        d = s.link_array
        ratio = np.hypot(*(pos[d[:, 0]] - pos[d[:, 1]]).T) / s.rho_max
        if ratio.min() < LENGTH_RANGE[0] or ratio.max() > LENGTH_RANGE[1]:
            return False
        if np.min(s.world.clearance(pos)) < MIN_CLEARANCE:
            return False
        gaps = np.hypot(*(pos[:, None] - pos[None, :]).transpose(2, 0, 1))
        if np.min(gaps[np.triu_indices(len(pos), 1)]) < MIN_SEPARATION:
            return False
        for cyc in cycles:
            if np.any(winding_number(pos[cyc], centers) != 0):
                return False
    return True


def place(template: np.ndarray, center, angle: float, rng, jitter: float):
    c, s = np.cos(angle), np.sin(angle)
    rot = template @ np.array([[c, s], [-s, c]])
    noise = rng.uniform(-jitter, jitter, size=template.shape)
    return np.round(rot + np.asarray(center) + noise, 3)


def build(world, template, links, rho, start, goal, angles, control, seed):
    rng = np.random.default_rng(seed)
    for _ in range(10_000):
        starts = place(template, start, angles[0], rng, 0.12)
        goals = place(template, goal, angles[1], rng, 0.12)
        try:
            s = Scenario(world, starts, goals, links, rho, control)
        except ScenarioError:  # a robot landed in an obstacle
            continue
        if feasible(s):
            return s
    raise RuntimeError("no feasible jitter found")


def fig7() -> Scenario:
    """5 robots on a pentagon ring (5 links) through a gate of two disks."""
    world = SphereWorld(
        Disk([0.0, 0.0], 10.0),
        [
            Disk([0.0, 2.6], 1.4),
            Disk([0.4, -2.4], 1.3),
            Disk([4.3, 4.4], 0.9),
            Disk([-3.6, -5.4], 1.0),
        ],
    )
    rho = 3.0
    side = 0.85 * rho
    radius = side / (2 * np.sin(np.pi / 5))
    ang = np.pi / 2 + 2 * np.pi * np.arange(5) / 5
    template = radius * np.column_stack([np.cos(ang), np.sin(ang)])
    links = [(i, (i + 1) % 5) for i in range(5)]
    return build(
        world, template, links, rho, (-6.0, 0.0), (6.0, 0.3), (0.0, np.pi / 5),
        Control(), seed=7,
    )  # fmt: skip


def fig8() -> Scenario:
    """12 robots on a 3 x 4 grid (15 links) through a gate of two disks."""
    world = SphereWorld(
        Disk([0.0, 0.0], 14.0),
        [
            Disk([0.0, 3.3], 1.8),
            Disk([0.3, -3.2], 1.7),
            Disk([-3.8, 7.0], 1.2),
            Disk([4.5, 6.2], 1.1),
            Disk([4.2, -6.8], 1.3),
            Disk([-4.5, -7.2], 1.0),
        ],
    )
    rho = 2.5
    side = 0.85 * rho
    rows, cols = 3, 4
    grid = [(r, c) for r in range(rows) for c in range(cols)]
    template = side * np.array([[c - 1.5, 1.0 - r] for r, c in grid])
    node = {rc: i for i, rc in enumerate(grid)}
    links = [(node[r, c], node[r, c + 1]) for r in range(rows) for c in range(cols - 1)]
    dropped = {((0, 1), (1, 1)), ((1, 2), (2, 2))}
    links += [
        (node[r, c], node[r + 1, c])
        for r in range(rows - 1)
        for c in range(cols)
        if ((r, c), (r + 1, c)) not in dropped
    ]
    return build(
        world, template, links, rho, (-8.0, 0.0), (8.0, 0.0), (0.0, np.pi / 2),
        Control(k=10.0), seed=8,
    )  # fmt: skip


def fig2_infeasible() -> Scenario:
    """Fig. 2: a triangle of links around an obstacle at the start, beside it
    at the goal.  Every link holds at both ends, but the cycle's loop changes
    homotopy class: no motion keeps all three links (verdict infeasible)."""
    world = SphereWorld(
        Disk([0.0, 0.0], 10.0), [Disk([0.0, 0.0], 1.2), Disk([0.5, 6.0], 1.0)]
    )
    ang = np.deg2rad([90.0, 210.0, 330.0])
    tri = 2.6 * np.column_stack([np.cos(ang), np.sin(ang)])
    starts, goals = np.round(tri, 3), np.round(tri + [6.0, -1.0], 3)
    links = [(0, 1), (1, 2), (0, 2)]
    return Scenario(world, starts, goals, links, 5.0, Control(k=6.0))


def split() -> Scenario:
    """A link whose start segment crosses the stable manifold behind an
    obstacle: each robot's descent passes the obstacle on its own side
    (hypothesis 1 of the conjecture fails; verdict open)."""
    world = SphereWorld(Disk([0.0, 0.0], 10.0), [Disk([0.0, 0.0], 1.5)])
    starts = [[-6.0, 1.0], [-6.0, -1.0]]
    goals = [[6.0, 0.6], [6.0, -0.6]]
    return Scenario(world, starts, goals, [(0, 1)], 3.0, Control(k=4.0))


def _toml_value(x) -> str:
    if isinstance(x, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(v)}" for k, v in x.items()) + " }"
    if isinstance(x, list):
        return "[" + ", ".join(_toml_value(v) for v in x) + "]"
    if isinstance(x, str):
        return '"' + x + '"'
    return repr(x)


def to_toml(s: Scenario) -> str:
    """The same keys as the JSON form, written as TOML."""
    d = s.to_dict()
    out = [
        "# Same scenario as fig7.json, in TOML (generated by papers/make_examples.py).",
        f"schema = {_toml_value(d['schema'])}",
        f"rho_max = {_toml_value(d['rho_max'])}",
        f"links = {_toml_value(d['links'])}",
        "",
        "[world]",
        f"boundary = {_toml_value(d['world']['boundary'])}",
        "obstacles = [",
        *[f"  {_toml_value(o)}," for o in d["world"]["obstacles"]],
        "]",
    ]
    for r in d["robots"]:
        out += ["", "[[robots]]", *[f"{k} = {_toml_value(v)}" for k, v in r.items()]]
    out += [
        "",
        "[control]",
        *[f"{k} = {_toml_value(v)}" for k, v in d["control"].items()],
    ]
    return "\n".join(out) + "\n"


def main() -> int:
    EXAMPLES.mkdir(exist_ok=True)
    s7, s8 = fig7(), fig8()
    save_scenario(s7, EXAMPLES / "fig7.json")
    save_scenario(s8, EXAMPLES / "fig8.json")
    (EXAMPLES / "fig7.toml").write_text(to_toml(s7), encoding="utf-8")
    save_scenario(fig2_infeasible(), EXAMPLES / "fig2_infeasible.json")
    save_scenario(split(), EXAMPLES / "split.json")
    print(f"fig7: {s7!r}\nfig8: {s8!r}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
