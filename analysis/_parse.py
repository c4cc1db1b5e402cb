"""Parsers and checks for the parts of a scenario document.

World (boundary and disk / polygon obstacles), robot arrays, start/goal
free-space diagnostics and the desired-link list.  Each rejection raises
:class:`topo.ScenarioError` naming the field.  Used by
:mod:`analysis.scenario`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from topo import (
    Disk,
    InvalidWorldError,
    Polygon,
    ScenarioError,
    SphereWorld,
    World,
    circle_sign,
)

from . import _validate as v

__all__: list[str] = []


def _obstacle_from_dict(d: Any, path: str) -> Disk | Polygon:
    d = v.get_mapping(d, path)
    if "polygon" in d:
        v.check_keys(d, path, ("polygon",))
        verts = v.get_points(
            d["polygon"], v.child(path, "polygon"), min_len=3, what="vertices"
        )
        try:
            return Polygon(verts)
        except InvalidWorldError as exc:
            raise ScenarioError(v.child(path, "polygon"), exc.reason) from None
    return _disk_from_dict(d, path)


def _disk_from_dict(d: Any, path: str) -> Disk:
    d = v.get_mapping(d, path)
    v.check_keys(d, path, ("center", "radius"))
    center = v.get_point(d["center"], v.child(path, "center"))
    radius = v.get_number(d["radius"], v.child(path, "radius"), positive=True)
    return Disk(center, radius)


def _world_from_dict(d: Any, path: str = "world") -> World:
    d = v.get_mapping(d, path)
    v.check_keys(d, path, ("boundary", "obstacles"))
    boundary = _disk_from_dict(d["boundary"], v.child(path, "boundary"))
    opath = v.child(path, "obstacles")
    items = v.get_list(d["obstacles"], opath)
    obstacles = [_obstacle_from_dict(o, v.index(opath, i)) for i, o in enumerate(items)]
    return _make_world(boundary, obstacles, path)


def _make_world(boundary: Disk, obstacles: Sequence, path: str = "world") -> World:
    cls = SphereWorld if all(isinstance(o, Disk) for o in obstacles) else World
    try:
        return cls(boundary, obstacles)
    except InvalidWorldError as exc:
        raise ScenarioError(f"{path}.{exc.field}", exc.reason) from None


def _point_problem(world: World, p: np.ndarray) -> str:
    """Why ``p`` is not strictly in free space (``clearance(p) <= 0``)."""
    s = world.obstacle_distances(p)  # exact signs, as World.contains
    for i in np.flatnonzero(s < 0):
        return f"inside obstacle {i}"
    for i in np.flatnonzero(s == 0):
        return f"on the boundary of obstacle {i}"
    ws = int(circle_sign(p, world.boundary.center, [world.boundary.radius])[0, 0])
    if ws > 0:
        return "outside the workspace"
    if ws == 0:
        return "on the workspace boundary"
    return f"not in free space (clearance {float(world.clearance(p))!r})"


def _robot_array(value: Any, name: str) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ScenarioError(
            "robots", f"{name} must be an (n, 2) array of numbers"
        ) from None
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ScenarioError("robots", f"{name} must have shape (n, 2), got {arr.shape}")
    arr.setflags(write=False)
    return arr


def _normalise_links(links: Any, n: int) -> list[tuple[int, int]]:
    out: list[tuple[int, int]] = []
    seen: dict[tuple[int, int], int] = {}
    for li, e in enumerate(links):
        try:
            i, j = e
        except (TypeError, ValueError):
            raise ScenarioError(f"links[{li}]", "expected a pair [i, j]") from None
        if type(i) is not int or type(j) is not int:  # slow path: check types
            i = v.get_int(
                i.item() if isinstance(i, np.integer) else i, f"links[{li}][0]"
            )
            j = v.get_int(
                j.item() if isinstance(j, np.integer) else j, f"links[{li}][1]"
            )
        if not (0 <= i < n and 0 <= j < n):
            pos, x = (0, i) if not 0 <= i < n else (1, j)
            raise ScenarioError(
                f"links[{li}][{pos}]", f"unknown robot {x} (there are {n} robots)"
            )
        if i == j:
            raise ScenarioError(f"links[{li}]", f"self-loop on robot {i}")
        key = (i, j) if i < j else (j, i)
        first = seen.setdefault(key, li)
        if first != li:
            raise ScenarioError(
                f"links[{li}]", f"duplicate of links[{first}] {list(key)}"
            )
        out.append(key)
    return out
