"""Named, parametrised families of random scenarios for Monte Carlo studies.

A :class:`Family` draws scenario ``i`` of a study with seed ``S`` from
``numpy.random.SeedSequence([S, i])`` alone, so a scenario never depends on
the order, process or host in which it is drawn.  Drawing is rejection
sampling: a candidate is kept only when its obstacles are disjoint and inside
the workspace with a gap, every start and goal is free with a clearance, and
every desired link holds (range and line of sight) both at the start and at
the goal, i.e. ``G* ⊆ G(q°)`` and ``G* ⊆ G(qᶠ)``, and holds there with margin
mode's margins (distance at most ``rho_max - range_margin``, clearance at
least ``los_margin``): margin mode cannot enter those bands, so a problem
that starts or ends inside one would fail for margin mode's own reasons
(:func:`analysis.margin_band_links`).

Geometry of a draw (placement ``"clusters"``): the obstacles fill a disk of
radius ``field_radius`` around the workspace centre; the start cluster sits at
distance ``cluster_distance`` on one side of a random axis and the goal
cluster on the other, so the swarm must cross the obstacle field.  The
formation is a random recursive tree (robot ``m`` hangs off a random earlier
robot at a distance in ``spacing * rho_max``); its edges are the spanning tree
of G*, and ``extra_links`` further pairs that hold at both ends close as many
independent cycles.  The goal formation is the start formation turned by an
angle drawn from ``rotation`` plus a per-robot jitter.  Coordinates are
rounded to ``decimals`` digits, so scenario files are short and exact.

The ``k`` policy is ``"auto"`` (per robot, the smallest ``k`` of
:data:`K_GRID` at which :func:`navfn.validity` holds, else the largest) or a
fixed number.

Families shipped (:data:`FAMILIES`): ``tiny`` (2-3 robots, fast enough for
tests), ``paper-small`` (5 robots, 5 links, 4 obstacles, like Fig. 7),
``paper-large`` (12 robots, 15 links, 6 obstacles, like Fig. 8) and
``gauntlet`` (6 robots, 7 links, 8-10 obstacles in a dense field, a goal
formation turned by 90-180 degrees and a short radio range: flows split
around obstacles, the hard case for the conjecture).
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

import navfn
from topo import Disk, SphereWorld, SwarmlinkError, comm_graph

from .control import Control
from .scenario import Scenario

__all__ = [
    "K_GRID",
    "Family",
    "FAMILIES",
    "get_family",
    "sample_scenario",
    "choose_k",
    "scenario_hash",
    "SamplingError",
]

K_GRID: tuple[float, ...] = (4.0, 6.0, 8.0, 12.0, 16.0, 24.0, 32.0)
"""The ``k`` values the ``"auto"`` policy tries, smallest first."""


class SamplingError(SwarmlinkError, RuntimeError):
    """Rejection sampling found no valid scenario within ``max_attempts``."""


@dataclass(frozen=True)
class Family:
    """A named, parametrised generator of random scenarios.

    Parameters
    ----------
    name : str
    n_robots, n_obstacles, extra_links : (int, int)
        Inclusive ranges drawn uniformly per scenario.  ``extra_links`` is the
        number of desired links beyond the spanning tree, i.e. the number of
        independent cycles of G* (clipped to what the formation allows).
    obstacle_radius : (float, float)
        Range of obstacle radii.
    workspace_radius, rho_max : float
    field_radius : float
        Obstacle centres are uniform in this disk around the workspace centre.
    cluster_distance : float
        Distance of the start and goal cluster centres from the workspace
        centre (on opposite sides of a random axis).
    spacing : (float, float)
        Tree-edge lengths as fractions of ``rho_max``.
    min_separation : float
        Smallest distance between two robots of a formation.
    rotation : (float, float)
        Angle (radians, either sense) by which the goal formation is turned.
    jitter : float
        Standard deviation of the per-robot goal offset.
    min_clearance, obstacle_gap : float
        Smallest clearance of starts and goals; smallest gap between
        obstacles and between an obstacle and the workspace boundary.
    k_policy : "auto" or float
    control : dict
        Overrides of :class:`Control` keys (e.g. ``dt``, ``max_time``).
    decimals : int
        Coordinates and radii are rounded to this many digits.
    max_attempts : int
        Rejection-sampling budget per scenario.

    Examples
    --------
    >>> f = get_family("tiny")
    >>> s = f.sample(seed=1, index=0)
    >>> 2 <= s.n_robots <= 3 and s == f.sample(seed=1, index=0)
    True
    >>> f.with_k(8).sample(1, 0).robot_k.tolist() == [8.0] * s.n_robots
    True
    """

    name: str
    n_robots: tuple[int, int]
    n_obstacles: tuple[int, int]
    obstacle_radius: tuple[float, float]
    workspace_radius: float
    rho_max: float
    extra_links: tuple[int, int]
    field_radius: float
    cluster_distance: float
    spacing: tuple[float, float] = (0.45, 0.8)
    min_separation: float = 0.5
    rotation: tuple[float, float] = (0.0, 0.35)
    jitter: float = 0.1
    min_clearance: float = 0.2
    obstacle_gap: float = 0.3
    k_policy: str | float = "auto"
    control: dict[str, float] = field(default_factory=dict)
    decimals: int = 3
    max_attempts: int = 20000

    def __post_init__(self) -> None:
        if self.k_policy != "auto":
            k = float(self.k_policy)
            if not (math.isfinite(k) and k > 0):
                raise ValueError(f"k_policy must be 'auto' or a positive k, got {k}")
            object.__setattr__(self, "k_policy", k)
        Control(**self.control)  # checks the overrides

    # ------------------------------------------------------------------ API
    def params(self) -> dict[str, Any]:
        """All parameters as JSON-ready plain data (lists for ranges)."""
        d = asdict(self)
        return {k: list(v) if isinstance(v, tuple) else v for k, v in d.items()}

    def with_k(self, k: str | float) -> Family:
        """The same family with another ``k`` policy (``"auto"`` or a number)."""
        return replace(self, k_policy=k)

    def sample(self, seed: int, index: int) -> Scenario:
        """Scenario ``index`` of a study seeded ``seed`` (see :func:`sample_scenario`)."""
        return sample_scenario(self, seed, index)


def _r(x, decimals: int):
    return np.round(np.asarray(x, dtype=float), decimals) + 0.0  # no -0.0


def _obstacles(f: Family, rng: np.random.Generator, m: int) -> list[Disk] | None:
    R, gap, dec = f.workspace_radius, f.obstacle_gap, f.decimals
    disks: list[tuple[np.ndarray, float]] = []
    for _ in range(m):
        for _try in range(200):
            r = float(_r(rng.uniform(*f.obstacle_radius), dec))
            rad = f.field_radius * math.sqrt(rng.uniform())
            ang = rng.uniform(0, 2 * math.pi)
            c = _r([rad * math.cos(ang), rad * math.sin(ang)], dec)
            if math.hypot(*c) + r > R - gap:
                continue
            if all(math.hypot(*(c - c2)) - r - r2 >= gap for c2, r2 in disks):
                disks.append((c, r))
                break
        else:
            return None
    return [Disk(c, r) for c, r in disks]


def _formation(f: Family, rng: np.random.Generator, n: int):
    rho = f.rho_max
    off = np.zeros((n, 2))
    tree = []
    for m in range(1, n):
        for _try in range(100):
            p = int(rng.integers(0, m))
            a = rng.uniform(0, 2 * math.pi)
            length = rho * rng.uniform(*f.spacing)
            q = off[p] + length * np.array([math.cos(a), math.sin(a)])
            if np.min(np.hypot(*(off[:m] - q).T)) >= f.min_separation:
                off[m] = q
                tree.append((p, m))
                break
        else:
            return None
    return off - off.mean(axis=0), tree


def _rot(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s], [s, c]])


def _attempt(f: Family, rng: np.random.Generator):
    n = int(rng.integers(f.n_robots[0], f.n_robots[1] + 1))
    m = int(rng.integers(f.n_obstacles[0], f.n_obstacles[1] + 1))
    extra = int(rng.integers(f.extra_links[0], f.extra_links[1] + 1))
    obstacles = _obstacles(f, rng, m)
    if obstacles is None:
        return None
    form = _formation(f, rng, n)
    if form is None:
        return None
    off, tree = form
    axis = rng.uniform(0, 2 * math.pi)
    u = np.array([math.cos(axis), math.sin(axis)])
    rs = _rot(rng.uniform(0, 2 * math.pi))
    turn = rng.uniform(*f.rotation) * (1 if rng.uniform() < 0.5 else -1)
    starts = -f.cluster_distance * u + off @ rs.T
    goals = f.cluster_distance * u + off @ (_rot(turn) @ rs).T
    goals = goals + f.jitter * rng.standard_normal((n, 2))
    starts, goals = _r(starts, f.decimals), _r(goals, f.decimals)
    world = SphereWorld(Disk([0.0, 0.0], f.workspace_radius), obstacles)
    for pos in (starts, goals):
        if np.min(world.clearance(pos)) < f.min_clearance:
            return None
        d = np.hypot(*(pos[:, None] - pos[None]).transpose(2, 0, 1))
        if n > 1 and np.min(d[np.triu_indices(n, 1)]) < f.min_separation:
            return None
    g0 = comm_graph(world, starts, f.rho_max)
    g1 = comm_graph(world, goals, f.rho_max)
    if not all(g0.has_edge(*e) and g1.has_edge(*e) for e in tree):
        return None
    tree_set = {tuple(sorted(e)) for e in tree}
    both = sorted(
        (min(a, b), max(a, b))
        for a, b in g0.edges
        if g1.has_edge(a, b) and (min(a, b), max(a, b)) not in tree_set
    )
    extra = min(extra, n * (n - 1) // 2 - (n - 1))
    if len(both) < extra:
        return None
    pick = sorted(rng.choice(len(both), size=extra, replace=False).tolist())
    links = sorted(tree_set | {both[i] for i in pick})
    # every link of G* holds with margin mode's margins at both ends, so that
    # margin mode can reach the goal at all (analysis.margin_band_links)
    ctl = Control(**f.control)
    for g in (g0, g1):
        for e in links:
            attr = g.edges[e]
            if attr["distance"] > f.rho_max - ctl.range_margin:
                return None
            if attr["clearance"] < ctl.los_margin:
                return None
    return world, starts, goals, links


def choose_k(world: SphereWorld, goals, policy: str | float = "auto") -> list[float]:
    """The ``k`` of each robot's navigation function under ``policy``.

    Parameters
    ----------
    world : topo.SphereWorld
    goals : array_like, shape (n, 2)
    policy : "auto" or float
        ``"auto"``: per goal, the smallest ``k`` of :data:`K_GRID` at which
        :func:`navfn.validity` holds, else ``K_GRID[-1]`` (the trial is then
        ``open``); a number: that ``k`` for every robot.

    Returns
    -------
    list of float

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    >>> choose_k(w, [[-5, 0], [6, 2]])
    [4.0, 4.0]
    >>> choose_k(w, [[-5, 0]], 12)
    [12.0]
    """
    goals = np.asarray(goals, dtype=float).reshape(-1, 2)
    if policy != "auto":
        return [float(policy)] * len(goals)
    ks = []
    for g in goals:
        for k in K_GRID:
            if navfn.validity(navfn.NavigationFunction(world, g, k)).valid:
                break
        ks.append(float(k))
    return ks


def sample_scenario(family: Family | str, seed: int, index: int) -> Scenario:
    """Scenario ``index`` of a study with seed ``seed``, by rejection sampling.

    The generator is ``numpy.random.default_rng(SeedSequence([seed, index]))``
    and nothing else, so the result depends only on the family, ``seed`` and
    ``index``.

    Parameters
    ----------
    family : Family or str
    seed, index : int
        Non-negative.

    Returns
    -------
    Scenario
        Each robot carries its own ``k`` (the family's policy).

    Raises
    ------
    SamplingError
        If no valid scenario is found within ``family.max_attempts``.

    Examples
    --------
    >>> s = sample_scenario("paper-small", 7, 3)
    >>> (s.n_robots, len(s.links), s.world.n_obstacles)
    (5, 5, 4)
    >>> s.to_json() == sample_scenario("paper-small", 7, 3).to_json()
    True
    """
    f = get_family(family) if isinstance(family, str) else family
    seed, index = int(seed), int(index)
    if seed < 0 or index < 0:
        raise ValueError(f"seed and index must be >= 0, got {seed}, {index}")
    rng = np.random.default_rng(np.random.SeedSequence([seed, index]))
    for _ in range(f.max_attempts):
        got = _attempt(f, rng)
        if got is not None:
            world, starts, goals, links = got
            ks = choose_k(world, goals, f.k_policy)
            control = Control(**f.control)
            return Scenario(world, starts, goals, links, f.rho_max, control, ks)
    raise SamplingError(
        f"family {f.name!r}: no valid scenario in {f.max_attempts} attempts "
        f"(seed {seed}, index {index})"
    )


def scenario_hash(scenario: Scenario) -> str:
    """SHA-256 (hex) of the scenario's JSON text: equal iff the files are.

    Examples
    --------
    >>> s = sample_scenario("tiny", 0, 0)
    >>> len(scenario_hash(s)), scenario_hash(s) == scenario_hash(sample_scenario("tiny", 0, 0))
    (64, True)
    """
    return hashlib.sha256(scenario.to_json().encode()).hexdigest()


FAMILIES: dict[str, Family] = {
    f.name: f
    for f in (
        Family(
            name="tiny",
            n_robots=(2, 3),
            n_obstacles=(1, 4),
            obstacle_radius=(0.4, 0.9),
            workspace_radius=6.0,
            rho_max=3.0,
            extra_links=(0, 1),
            field_radius=2.5,
            cluster_distance=3.5,
            control={"dt": 0.02, "max_time": 40.0},
        ),
        Family(
            name="paper-small",
            n_robots=(5, 5),
            n_obstacles=(4, 4),
            obstacle_radius=(0.8, 1.4),
            workspace_radius=10.0,
            rho_max=3.0,
            extra_links=(1, 1),
            field_radius=5.5,
            cluster_distance=6.0,
            control={"max_time": 100.0},
        ),
        Family(
            name="paper-large",
            n_robots=(12, 12),
            n_obstacles=(6, 6),
            obstacle_radius=(1.0, 1.8),
            workspace_radius=14.0,
            rho_max=2.5,
            extra_links=(4, 4),
            field_radius=7.5,
            cluster_distance=8.5,
            control={"max_time": 150.0},
        ),
        Family(
            name="gauntlet",
            n_robots=(6, 6),
            n_obstacles=(8, 10),
            obstacle_radius=(0.6, 1.2),
            workspace_radius=10.0,
            rho_max=2.5,
            extra_links=(2, 2),
            field_radius=5.0,
            cluster_distance=6.5,
            rotation=(math.pi / 2, math.pi),
            obstacle_gap=0.25,
            control={"max_time": 120.0},
        ),
    )
}
"""The shipped families by name."""


def get_family(name: str) -> Family:
    """The family called ``name``; ``ValueError`` naming it when unknown.

    Examples
    --------
    >>> get_family("paper-large").n_robots
    (12, 12)
    >>> get_family("huge")
    Traceback (most recent call last):
    ...
    ValueError: unknown family 'huge' (known: tiny, paper-small, paper-large, gauntlet)
    """
    try:
        return FAMILIES[name]
    except KeyError:
        raise ValueError(
            f"unknown family {name!r} (known: {', '.join(FAMILIES)})"
        ) from None
