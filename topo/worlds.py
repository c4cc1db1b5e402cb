"""Worlds: a disk workspace with disjoint disk or polygon obstacles.

A *sphere world* (Rimon & Koditschek) is a disk workspace with disjoint disk
obstacles; :class:`World` also accepts simple polygons as obstacles.

Free space is **open**: a point on an obstacle boundary or on the workspace
boundary is not free (:meth:`World.contains` is strict).  The point-in-disk
predicates are **exact for the given floating-point coordinates**: the sign of
``|p - c|^2 - r^2`` is evaluated in floats and, where it is within a rigorous
rounding-error bound of 0, re-evaluated exactly with :class:`fractions.Fraction`
(see :func:`topo.circle_sign`).  Polygons use shapely's exact predicates.
Segments are judged with the closed obstacles' *interiors* only, see
:func:`topo.line_of_sight`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import shapely

from .errors import InvalidWorldError
from .predicates import _sign_from_diffs, _signed, circle_sign

__all__ = ["Disk", "Polygon", "World", "SphereWorld"]


def as_points(points, name: str = "points") -> tuple[np.ndarray, bool]:
    """Return ``(array of shape (N, 2), was_single_point)`` for (2,) or (N, 2)."""
    arr = np.asarray(points, dtype=float)
    if arr.ndim == 1:
        if arr.shape != (2,):
            raise ValueError(f"{name}: expected shape (2,) or (N, 2), got {arr.shape}")
        return arr.reshape(1, 2), True
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"{name}: expected shape (2,) or (N, 2), got {arr.shape}")
    return arr, False


def _finite_point(value, what: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (2,):
        raise InvalidWorldError(what, f"expected a 2-vector, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidWorldError(what, "not finite")
    return arr


@dataclass(frozen=True, eq=False)
class Disk:
    """A closed disk ``{q : |q - center| <= radius}``.

    Parameters
    ----------
    center : array_like, shape (2,)
    radius : float
        Must be positive and finite.

    Examples
    --------
    >>> d = Disk([1, 2], 0.5)
    >>> d.radius
    0.5
    """

    center: np.ndarray
    radius: float

    def __post_init__(self) -> None:
        c = _finite_point(self.center, "center")
        r = float(self.radius)
        if not np.isfinite(r):
            raise InvalidWorldError("radius", "not finite")
        if r <= 0:
            raise InvalidWorldError("radius", f"must be positive, got {r}")
        c.setflags(write=False)
        object.__setattr__(self, "center", c)
        object.__setattr__(self, "radius", r)

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, Disk)
            and bool(np.array_equal(self.center, other.center))
            and self.radius == other.radius
        )

    def __hash__(self) -> int:
        return hash((tuple(self.center), self.radius))

    def __repr__(self) -> str:
        return f"Disk(center={self.center.tolist()}, radius={self.radius})"

    @property
    def geometry(self) -> shapely.Geometry:
        """Shapely approximation (buffered point); for plotting only."""
        return shapely.Point(self.center).buffer(self.radius, quad_segs=64)

    def representative_point(self) -> np.ndarray:
        """A point inside the obstacle (its centre)."""
        return self.center.copy()

    def to_dict(self) -> dict:
        """JSON-ready form ``{"center": [x, y], "radius": r}``."""
        return {"center": self.center.tolist(), "radius": self.radius}


@dataclass(frozen=True, eq=False)
class Polygon:
    """A simple polygon obstacle, held through shapely.

    Parameters
    ----------
    vertices : array_like, shape (n, 2)
        At least three vertices, not repeating the first at the end.  The
        polygon must be simple (no self-intersection) with positive area.
        Vertices are stored counter-clockwise.

    Examples
    --------
    >>> p = Polygon([[0, 0], [1, 0], [0, 1]])
    >>> p.vertices.shape
    (3, 2)
    """

    vertices: np.ndarray
    geometry: shapely.Polygon = field(init=False, repr=False)

    def __post_init__(self) -> None:
        v = np.asarray(self.vertices, dtype=float)
        if v.ndim != 2 or v.shape[1] != 2:
            raise InvalidWorldError("polygon", f"expected shape (n, 2), got {v.shape}")
        if len(v) >= 2 and np.array_equal(v[0], v[-1]):
            v = v[:-1]
        if len(v) < 3:
            raise InvalidWorldError("polygon", "needs at least 3 vertices")
        if not np.all(np.isfinite(v)):
            raise InvalidWorldError("polygon", "not finite")
        geom = shapely.Polygon(v)
        if not geom.is_valid or geom.area <= 0:
            raise InvalidWorldError(
                "polygon", "not a simple polygon with positive area"
            )
        if not geom.exterior.is_ccw:
            v = v[::-1].copy()
            geom = shapely.Polygon(v)
        shapely.prepare(geom)
        v.setflags(write=False)
        object.__setattr__(self, "vertices", v)
        object.__setattr__(self, "geometry", geom)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Polygon) and bool(
            np.array_equal(self.vertices, other.vertices)
        )

    def __hash__(self) -> int:
        return hash(self.vertices.tobytes())

    def __repr__(self) -> str:
        return f"Polygon(vertices={self.vertices.tolist()})"

    def representative_point(self) -> np.ndarray:
        """A point strictly inside the polygon (shapely's point on surface)."""
        p = self.geometry.representative_point()
        return np.array([p.x, p.y])

    def to_dict(self) -> dict:
        """JSON-ready form ``{"polygon": [[x, y], ...]}``."""
        return {"polygon": self.vertices.tolist()}


Obstacle = Disk | Polygon


class World:
    """A disk workspace with disjoint obstacles (disks or simple polygons).

    Parameters
    ----------
    boundary : Disk
        The workspace; free space lies strictly inside it.
    obstacles : sequence of Disk or Polygon
        Each obstacle lies strictly inside the workspace, and every pair is a
        positive distance apart (so free space is connected and each obstacle
        is one hole).  Obstacle ``i`` owns free-group generator ``i + 1``.

    Raises
    ------
    InvalidWorldError
        With ``field`` naming the obstacle, e.g. ``obstacles[1]``.

    Examples
    --------
    >>> w = World(Disk([0, 0], 10), [Disk([3, 0], 1), Polygon([[-2, -2], [-1, -2], [-1, -1]])])
    >>> w.contains([[0, 0], [3, 0]]).tolist()
    [True, False]
    >>> round(float(w.clearance([0, 0])), 4)  # nearest: the polygon vertex (-1, -1)
    1.4142
    """

    def __init__(self, boundary: Disk, obstacles: Sequence[Obstacle] = ()) -> None:
        if not isinstance(boundary, Disk):
            raise InvalidWorldError("boundary", "must be a Disk")
        self.boundary = boundary
        self.obstacles: tuple[Obstacle, ...] = tuple(obstacles)
        for i, ob in enumerate(self.obstacles):
            if not isinstance(ob, Disk | Polygon):
                raise InvalidWorldError(f"obstacles[{i}]", "must be a Disk or Polygon")
        disk_idx = [i for i, o in enumerate(self.obstacles) if isinstance(o, Disk)]
        poly_idx = [i for i, o in enumerate(self.obstacles) if isinstance(o, Polygon)]
        self.disk_index = np.array(disk_idx, dtype=int)
        self.polygon_index = np.array(poly_idx, dtype=int)
        self.disk_centers = np.array(
            [self.obstacles[i].center for i in disk_idx], dtype=float
        ).reshape(-1, 2)
        self.disk_radii = np.array(
            [self.obstacles[i].radius for i in disk_idx], dtype=float
        )
        self.polygons: tuple[Polygon, ...] = tuple(self.obstacles[i] for i in poly_idx)
        self._validate()

    # ------------------------------------------------------------------ checks
    def _validate(self) -> None:
        c0, r0 = self.boundary.center, self.boundary.radius
        for i, ob in enumerate(self.obstacles):
            if isinstance(ob, Disk):
                reach = np.hypot(*(ob.center - c0)) + ob.radius
            else:
                reach = np.max(np.hypot(*(ob.vertices - c0).T))
            if reach >= r0:
                raise InvalidWorldError(
                    f"obstacles[{i}]", "outside or crossing the workspace boundary"
                )
        n = len(self.obstacles)
        for i in range(n):
            for j in range(i + 1, n):
                if obstacle_gap(self.obstacles[i], self.obstacles[j]) <= 0:
                    raise InvalidWorldError(
                        f"obstacles[{j}]", f"overlaps or touches obstacle {i}"
                    )

    # --------------------------------------------------------------- queries
    @property
    def n_obstacles(self) -> int:
        """Number of obstacles ``m`` (= rank of the free group)."""
        return len(self.obstacles)

    @property
    def is_sphere_world(self) -> bool:
        """True when every obstacle is a disk."""
        return len(self.polygons) == 0

    def obstacle_distances(self, points) -> np.ndarray:
        """Signed distance of each point to each obstacle, in obstacle order.

        Parameters
        ----------
        points : array_like, shape (2,) or (N, 2)

        Returns
        -------
        ndarray, shape (M,) or (N, M)
            Negative inside obstacle ``j``, exactly 0.0 on its boundary,
            positive outside.  The magnitude is ``|hypot(p - c) - r|`` for a
            disk and shapely's distance to a polygon's exterior; the sign is
            the exact predicate of :meth:`contains` (see
            :func:`topo.circle_sign`), and a magnitude that rounds to 0 off
            the boundary is the smallest positive float.

        Examples
        --------
        >>> w = World(Disk([0, 0], 10), [Disk([3, 0], 1), Disk([-3, 0], 2)])
        >>> w.obstacle_distances([[0, 0], [3, 0.5]]).tolist()
        [[2.0, 1.0], [-0.5, 4.020797289396148]]
        >>> w.obstacle_distances([4, 0]).tolist()  # on obstacle 0's boundary
        [0.0, 5.0]
        """
        pts, single = as_points(points)
        out = self._obstacle_distances(pts)
        return out[0] if single else out

    def _obstacle_distances(self, pts: np.ndarray) -> np.ndarray:
        out = np.empty((len(pts), self.n_obstacles))
        if len(self.disk_radii):
            c, r = self.disk_centers, self.disk_radii
            dx = pts[:, None, 0] - c[None, :, 0]
            dy = pts[:, None, 1] - c[None, :, 1]
            sg = _sign_from_diffs(pts, c, r, dx, dy)  # the same differences
            dd = np.hypot(dx, dy)
            dd -= r[None, :]
            out[:, self.disk_index] = _signed(dd, sg)
        if self.polygons:
            geoms = shapely.points(pts)
            x, y = pts[:, 0], pts[:, 1]
            for i, poly in zip(self.polygon_index, self.polygons, strict=True):
                dist = shapely.distance(geoms, poly.geometry.exterior)
                sg = np.where(
                    shapely.contains_xy(poly.geometry, x, y),
                    -1,
                    np.where(shapely.intersects_xy(poly.geometry, x, y), 0, 1),
                )
                out[:, i] = _signed(dist, sg)
        return out

    def clearance(self, points) -> np.ndarray | float:
        """Signed distance to the nearest boundary (workspace or obstacle).

        Positive in free space, zero on a boundary, negative inside an obstacle
        or outside the workspace.  Vectorized over (N, 2); a (2,) input gives a
        scalar.

        The workspace term is ``R0 - hypot(p - c0)`` with the exact sign of
        :func:`topo.circle_sign`; the obstacle terms are those of
        :meth:`obstacle_distances`.  So ``clearance(p) > 0`` iff
        ``contains(p)``, and the value is exactly 0.0 iff ``p`` lies exactly
        on a boundary.

        Examples
        --------
        >>> w = World(Disk([0, 0], 10), [Disk([3, 0], 1)])
        >>> w.clearance([[0, 0], [3, 0], [10, 0]]).tolist()
        [2.0, -1.0, 0.0]
        """
        pts, single = as_points(points)
        c0, r0 = self.boundary.center, self.boundary.radius
        ws = -circle_sign(pts, c0, [r0])[:, 0]
        d = _signed(r0 - np.hypot(*(pts - c0).T), ws)
        if self.n_obstacles:
            d = np.minimum(d, self._obstacle_distances(pts).min(axis=1))
        return float(d[0]) if single else d

    def contains(self, points) -> np.ndarray | bool:
        """Whether each point lies strictly in free space (vectorized).

        Exact for the given floating-point coordinates: disks and the
        workspace through :func:`topo.circle_sign`, polygons through shapely's
        exact ``intersects_xy``.
        """
        pts, single = as_points(points)
        ok = circle_sign(pts, self.boundary.center, [self.boundary.radius])[:, 0] < 0
        if len(self.disk_radii):
            sg = circle_sign(pts, self.disk_centers, self.disk_radii)
            ok &= np.all(sg > 0, axis=1)
        for poly in self.polygons:
            ok &= ~shapely.intersects_xy(poly.geometry, pts[:, 0], pts[:, 1])
        return bool(ok[0]) if single else ok

    def to_dict(self) -> dict:
        """JSON-ready form used by scenario files."""
        return {
            "boundary": self.boundary.to_dict(),
            "obstacles": [o.to_dict() for o in self.obstacles],
        }

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(boundary={self.boundary!r}, "
            f"obstacles={list(self.obstacles)!r})"
        )

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, World)
            and self.boundary == other.boundary
            and self.obstacles == other.obstacles
        )

    __hash__ = None  # type: ignore[assignment]


class SphereWorld(World):
    """A world whose obstacles are all disks (Rimon–Koditschek sphere world).

    Navigation functions, the simulator and the studies need one.  Besides
    :class:`World`'s attributes it exposes ``centers`` (M, 2) and ``radii`` (M,)
    in obstacle order.

    Examples
    --------
    >>> w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    >>> w.centers.tolist(), w.radii.tolist()
    ([[3.0, 0.0]], [1.0])
    """

    def __init__(self, boundary: Disk, obstacles: Sequence[Disk] = ()) -> None:
        obstacles = tuple(obstacles)  # an iterator must not be consumed twice
        for i, ob in enumerate(obstacles):
            if not isinstance(ob, Disk):
                raise InvalidWorldError(
                    f"obstacles[{i}]", "a SphereWorld takes disks only"
                )
        super().__init__(boundary, obstacles)

    @property
    def centers(self) -> np.ndarray:
        """Obstacle centres, shape (M, 2)."""
        return self.disk_centers

    @property
    def radii(self) -> np.ndarray:
        """Obstacle radii, shape (M,)."""
        return self.disk_radii

    @classmethod
    def from_world(cls, world: World) -> SphereWorld:
        """Convert a disk-only :class:`World`; raises if it has polygons."""
        return cls(world.boundary, world.obstacles)  # type: ignore[arg-type]


def obstacle_gap(a: Obstacle, b: Obstacle) -> float:
    """Distance between two obstacles (0 when they touch or overlap)."""
    if isinstance(a, Disk) and isinstance(b, Disk):
        return max(0.0, float(np.hypot(*(a.center - b.center)) - a.radius - b.radius))
    ga = a.geometry if isinstance(a, Polygon) else None
    gb = b.geometry if isinstance(b, Polygon) else None
    if ga is not None and gb is not None:
        return float(shapely.distance(ga, gb))
    poly, disk = (a, b) if ga is not None else (b, a)
    d = float(shapely.distance(poly.geometry, shapely.Point(disk.center)))
    if shapely.intersects_xy(poly.geometry, *disk.center):
        return 0.0
    return max(0.0, d - disk.radius)
