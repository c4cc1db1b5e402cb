"""Scenario files (schema ``swarmlink.scenario/1``): load, validate, save.

A scenario is a world (disk workspace with disk or polygon obstacles), a start
and a goal per robot, the desired links G* as index pairs, the radio range
``rho_max`` and the control parameters.  JSON and TOML are read (same keys),
JSON is written, and ``Scenario.from_dict(s.to_dict()) == s`` holds exactly.

Every rejection raises :class:`topo.ScenarioError` whose message is one line
``FIELD.PATH: reason``, e.g. ``robots[2].start: inside obstacle 0``.  Loading
only uses :mod:`json` / :mod:`tomllib`; it never executes code.  Whether G*'s
links hold at start and goal is *not* checked here (that is feasibility, not
bad input).
"""

from __future__ import annotations

import json
import os
import stat
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from topo import ScenarioError, SphereWorld, World

from . import _validate as v
from ._parse import (
    _normalise_links,
    _point_problem,
    _robot_array,
    _world_from_dict,
)
from .control import Control

__all__ = [
    "SCHEMA",
    "Control",
    "Scenario",
    "load_scenario",
    "loads_scenario",
    "save_scenario",
]

SCHEMA = "swarmlink.scenario/1"
"""The ``schema`` string every scenario file must carry."""


@dataclass(frozen=True, eq=False)
class Scenario:
    """A validated scenario: world, robots, desired links, range and control.

    Construction (directly or through :meth:`from_dict` / :func:`load_scenario`)
    validates everything and raises :class:`topo.ScenarioError` on bad input.

    Parameters
    ----------
    world : topo.World
        Stored as a :class:`topo.SphereWorld` when every obstacle is a disk.
    starts, goals : array_like, shape (n, 2)
        Start and goal of each robot, ``n >= 1``; each strictly in free space
        (``world.clearance > 0``).  Stored as read-only float arrays.
    links : sequence of (int, int)
        Desired links G*.  Each pair is normalised to ``(min, max)``, list
        order is kept; self-loops, unknown robots and duplicates (also
        ``(1, 0)`` after ``(0, 1)``) are rejected.
    rho_max : float
        Radio range, ``> 0``.
    control : Control, optional
        Defaults to ``Control()``.
    own_k : sequence of (float or None), optional
        Each robot's own ``k`` (None: use ``control.k``); kept so that a round
        trip writes ``k`` only for robots that gave one.

    Examples
    --------
    >>> from topo import Disk, SphereWorld
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    >>> s = Scenario(w, [[-6, 0], [-6, 2]], [[6, 1], [6, 3]], [(1, 0)], 3.0,
    ...              own_k=[None, 6])
    >>> s.links, s.robot_k.tolist()
    ([(0, 1)], [4.0, 6.0])
    >>> Scenario.from_dict(s.to_dict()) == s
    True
    >>> Scenario(w, [[3, 0.5]], [[6, 1]], [], 3.0)
    Traceback (most recent call last):
    ...
    topo.errors.ScenarioError: robots[0].start: inside obstacle 0
    """

    world: World
    starts: np.ndarray
    goals: np.ndarray
    links: list[tuple[int, int]]
    rho_max: float
    control: Control = Control()
    own_k: tuple[float | None, ...] | None = None

    def __post_init__(self) -> None:
        world = self.world
        if not isinstance(world, World):
            raise ScenarioError(
                "world", f"expected a topo.World, got {type(world).__name__}"
            )
        if not isinstance(world, SphereWorld) and world.is_sphere_world:
            world = SphereWorld(world.boundary, world.obstacles)
        object.__setattr__(self, "world", world)

        starts = _robot_array(self.starts, "starts")
        goals = _robot_array(self.goals, "goals")
        if len(starts) < 1:
            raise ScenarioError("robots", "needs at least 1 robot, got 0")
        if goals.shape != starts.shape:
            raise ScenarioError(
                "robots", f"{len(starts)} starts but {len(goals)} goals"
            )
        n = len(starts)
        for name, arr in (("start", starts), ("goal", goals)):
            bad = np.flatnonzero(~np.isfinite(arr).all(axis=1))
            if len(bad):
                raise ScenarioError(f"robots[{bad[0]}].{name}", "must be finite")
        object.__setattr__(self, "starts", starts)
        object.__setattr__(self, "goals", goals)

        own = (None,) * n if self.own_k is None else tuple(self.own_k)
        if len(own) != n:
            raise ScenarioError(
                "robots", f"own_k has {len(own)} entries for {n} robots"
            )
        own = tuple(
            None if k is None else v.get_number(k, f"robots[{i}].k", positive=True)
            for i, k in enumerate(own)
        )
        object.__setattr__(self, "own_k", own)

        rho = v.get_number(self.rho_max, "rho_max", positive=True)
        object.__setattr__(self, "rho_max", rho)
        if not isinstance(self.control, Control):
            raise ScenarioError("control", "expected a Control")
        if not self.control.range_margin < rho:
            raise ScenarioError(
                "control.range_margin", f"must be less than rho_max ({rho!r})"
            )
        object.__setattr__(self, "links", _normalise_links(self.links, n))

        for name, arr in (("start", starts), ("goal", goals)):
            clear = np.asarray(world.clearance(arr))
            bad = np.flatnonzero(~(clear > 0))
            if len(bad):
                i = int(bad[0])
                raise ScenarioError(
                    f"robots[{i}].{name}", _point_problem(world, arr[i])
                )

    # ------------------------------------------------------------ properties
    @property
    def n_robots(self) -> int:
        """Number of robots ``n``."""
        return len(self.starts)

    @property
    def robot_k(self) -> np.ndarray:
        """Resolved ``k`` per robot, shape (n,): own ``k`` else ``control.k``."""
        k = np.array(
            [self.control.k if x is None else x for x in self.own_k], dtype=float
        )
        k.setflags(write=False)
        return k

    @property
    def link_array(self) -> np.ndarray:
        """Desired links as an int array of shape (m, 2), rows ``i < j``."""
        return np.array(self.links, dtype=int).reshape(-1, 2)

    # ----------------------------------------------------------- conversion
    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict in schema ``swarmlink.scenario/1`` (see :meth:`Control.to_dict`)."""
        robots = []
        for s, g, k in zip(self.starts, self.goals, self.own_k, strict=True):
            r: dict[str, Any] = {"start": s.tolist(), "goal": g.tolist()}
            if k is not None:
                r["k"] = k
            robots.append(r)
        return {
            "schema": SCHEMA,
            "world": self.world.to_dict(),
            "robots": robots,
            "links": [list(e) for e in self.links],
            "rho_max": self.rho_max,
            "control": self.control.to_dict(),
        }

    @classmethod
    def from_dict(cls, d: Any) -> Scenario:
        """Validate a parsed document and build the scenario.

        Raises
        ------
        topo.ScenarioError
            On any schema or geometry problem, naming the field.
        """
        return cls._from_document(d, check_depth=True)

    @classmethod
    def _from_document(cls, d: Any, *, check_depth: bool) -> Scenario:
        # JSON text is depth-checked before parsing (vectorized pre-scan), so
        # the walk over the parsed tree is only needed for other sources.
        if check_depth:
            v.check_depth(d)
        d = v.get_mapping(d, "")
        v.check_keys(
            d, "", ("schema", "world", "robots", "links", "rho_max"), ("control",)
        )
        schema = v.get_string(d["schema"], "schema")
        if schema != SCHEMA:
            raise ScenarioError("schema", f"expected {SCHEMA!r}, got {schema!r}")
        world = _world_from_dict(d["world"])
        robots = v.get_list(d["robots"], "robots", min_len=1, what="robot")
        starts, goals, own_k = [], [], []
        for i, r in enumerate(robots):
            path = f"robots[{i}]"
            r = v.get_mapping(r, path)
            v.check_keys(r, path, ("start", "goal"), ("k",))
            starts.append(v.get_point(r["start"], f"{path}.start"))
            goals.append(v.get_point(r["goal"], f"{path}.goal"))
            own_k.append(v.get_number(r["k"], f"{path}.k") if "k" in r else None)
        links = v.get_list(d["links"], "links")
        for i, e in enumerate(links):  # index types are checked in __post_init__
            if type(e) is not list or len(e) != 2:
                e = v.get_list(e, f"links[{i}]")
                raise ScenarioError(
                    f"links[{i}]", f"expected [i, j], got {len(e)} item(s)"
                )
        rho = v.get_number(d["rho_max"], "rho_max")
        control = Control.from_dict(d.get("control", {}))
        return cls(world, starts, goals, links, rho, control, own_k)

    def to_json(self) -> str:
        """Pretty-printed JSON text (floats written exactly), ending in a newline.

        Examples
        --------
        >>> from topo import Disk, SphereWorld
        >>> s = Scenario(SphereWorld(Disk([0, 0], 5)), [[0, 0]], [[1, 0]], [], 2.0)
        >>> print(s.to_json())  # doctest: +ELLIPSIS
        {
          "schema": "swarmlink.scenario/1",
          "world": {"boundary": {"center": [0.0, 0.0], "radius": 5.0}, "obstacles": []},
          "robots": [{"start": [0.0, 0.0], "goal": [1.0, 0.0]}],
          "links": [],
          "rho_max": 2.0,
          "control": {
            "k": 4.0,
        ...
        }
        """
        return _pretty(self.to_dict(), 0) + "\n"

    # ---------------------------------------------------------------- misc
    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, Scenario)
            and self.world == other.world
            and bool(np.array_equal(self.starts, other.starts))
            and bool(np.array_equal(self.goals, other.goals))
            and self.links == other.links
            and self.rho_max == other.rho_max
            and self.control == other.control
            and self.own_k == other.own_k
        )

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return (
            f"Scenario(n_robots={self.n_robots}, n_links={len(self.links)}, "
            f"n_obstacles={self.world.n_obstacles}, rho_max={self.rho_max!r})"
        )


def _pretty(obj: Any, level: int, width: int = 88) -> str:
    """JSON with small containers on one line and large ones expanded."""
    flat = json.dumps(obj, allow_nan=False, separators=(", ", ": "))
    small = len(flat) + 2 * level <= width and not (
        level == 0 and isinstance(obj, dict)
    )
    if small or not isinstance(obj, dict | list) or not obj:
        return flat
    pad = "  " * (level + 1)
    if isinstance(obj, dict):
        body = [
            f"{pad}{json.dumps(k)}: {_pretty(x, level + 1)}" for k, x in obj.items()
        ]
        return "{\n" + ",\n".join(body) + "\n" + "  " * level + "}"
    body = [f"{pad}{_pretty(x, level + 1)}" for x in obj]
    return "[\n" + ",\n".join(body) + "\n" + "  " * level + "]"


def _format_of(path: Path) -> str:
    return "toml" if path.suffix.lower() == ".toml" else "json"


def loads_scenario(text: str, format: str = "json") -> Scenario:
    """Parse and validate scenario text (``format`` is ``"json"`` or ``"toml"``).

    Examples
    --------
    >>> text = '''
    ... schema = "swarmlink.scenario/1"
    ... links = []
    ... rho_max = 2.0
    ... world = {boundary = {center = [0, 0], radius = 5}, obstacles = []}
    ... robots = [{start = [0, 0], goal = [1, 0], k = 6}]
    ... '''
    >>> loads_scenario(text, "toml").robot_k.tolist()
    [6.0]
    >>> loads_scenario('{"schema": "swarmlink.scenario/1"}')
    Traceback (most recent call last):
    ...
    topo.errors.ScenarioError: world: missing
    """
    doc = v.parse_text(text, format)
    return Scenario._from_document(doc, check_depth=format != "json")


def load_scenario(path: str | os.PathLike) -> Scenario:
    """Read a scenario file: ``.toml`` as TOML, anything else as JSON.

    The file must be a regular file of at most 32 MiB (checked before
    reading).  Problems with the file itself (missing, unreadable, too
    large, not UTF-8, not parseable, nested too deep) are reported with
    field ``file``.

    Raises
    ------
    topo.ScenarioError
        ``FIELD.PATH: reason``, one line.
    """
    p = Path(path)
    return loads_scenario(v.read_limited(p), _format_of(p))


def save_scenario(scenario: Scenario, path: str | os.PathLike) -> None:
    """Write ``scenario`` as JSON to ``path``, atomically.

    The text goes to a temporary file in the same directory, is flushed to
    disk, then renamed over ``path`` (:func:`os.replace`), so readers see the
    old file or the complete new one, never a partial one.  An existing
    file's permission bits are kept; a new file gets ``0o644``.

    Raises
    ------
    ValueError
        If ``path`` ends in ``.toml`` (only JSON is written).
    """
    p = Path(path)
    if _format_of(p) == "toml":
        raise ValueError(f"{str(p)!r}: only JSON is written; use a .json path")
    text = scenario.to_json()
    try:
        mode = stat.S_IMODE(os.stat(p).st_mode)
    except FileNotFoundError:
        mode = 0o644
    fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=f".{p.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, mode)
        os.replace(tmp, p)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
