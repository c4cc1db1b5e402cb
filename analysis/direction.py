"""Feasible motion directions in the plane: Algorithm 1 and its batched form.

A *feasible direction* for vectors ``v_1 .. v_P`` (negative gradients of the
potentials a robot must not increase, or margin-mode constraint vectors) is a
``u`` with ``u . v_i >= 0`` for every ``i`` (paper, Sect. V-A).  In the plane
one exists exactly when the vectors lie in a closed half-plane through the
origin, i.e. when they do not positively span the plane.

Two methods are offered:

``"paper"``
    Algorithm 1 of the paper (Sect. V-B) with three fixes: the inputs are
    normalised first (the literal algorithm's answer depends on gradient
    magnitudes, which underflow at large navigation-function ``k``); a cone
    of zero width (one vector, or parallel vectors) returns the common
    direction instead of the literal ``u = 0``; and the extreme vectors
    ``v_a``, ``v_b`` of the cone are found from the largest angular gap
    (sort, ``O(P log P)``) instead of ``P (P - 1) / 2`` cross products.
``"goal_closest"``
    ``vectors[0]`` is the goal; the rest are constraints.  Returns the unit
    direction of the cone ``K = {u : u . v_i >= 0, i >= 1}`` closest to the
    goal: the goal itself when it is admissible, else the normalised
    projection of the goal onto ``K`` (what a CBF-style QP returns), in closed
    form.

Tolerances (module constants):

* :data:`ANGLE_TOL` = 1e-12 rad.  The vectors are declared feasible when the
  largest angular gap between consecutive unit vectors is ``>= pi -
  ANGLE_TOL``.  So a returned ``u`` satisfies ``u . v_i / |v_i| >= -2e-12``
  (``sin(ANGLE_TOL)`` plus rounding) for every input vector, and ``>= 0``
  up to rounding (~1e-16) when the vectors lie in a closed half-plane; a
  set that does is never declared infeasible.
* :data:`PARALLEL_TOL` = 1e-9 rad.  A cone narrower than this counts as
  zero width: its vectors are parallel and ``u`` is their common direction
  (the normalised sum of the two extreme unit vectors).
* A vector is ignored when it is exactly zero (both components ``== 0``);
  any non-zero finite vector, however small, is normalised without
  underflow (scaled by its largest component first).

Every direction returned is a unit vector, or ``(0, 0)`` when there is
nothing to follow (no non-zero vector, or a zero goal for
``"goal_closest"``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = [
    "ANGLE_TOL",
    "PARALLEL_TOL",
    "METHODS",
    "Composition",
    "feasible_direction",
    "feasible_directions",
    "compose_direction",
    "compose_directions",
]

#: Slack (radians) of the feasibility test: largest gap >= pi - ANGLE_TOL.
ANGLE_TOL = 1e-12
#: Cones narrower than this (radians) are zero-width: u is the common direction.
PARALLEL_TOL = 1e-9
#: The methods :func:`feasible_direction` accepts.
METHODS = ("paper", "goal_closest")

_TWO_PI = 2.0 * np.pi
_TINY = 2.0**-900  # constraints this small may lose g . c's sign to underflow


class Composition(NamedTuple):
    """Result of :func:`compose_direction`.

    Attributes
    ----------
    u : ndarray, shape (2,)
        Unit motion direction, or zeros when the robot stops (or has nothing
        to follow).
    dropped : tuple of str
        What was given up, in order: ``()``, ``("goal",)`` or
        ``("goal", "constraints")`` (the robot stops).
    method : str
        The method used.

    Examples
    --------
    >>> c = Composition(np.array([1.0, 0.0]), ("goal",), "paper")
    >>> c.dropped, "goal" in c.dropped, c.u.tolist()
    (('goal',), True, [1.0, 0.0])
    """

    u: np.ndarray
    dropped: tuple[str, ...]
    method: str


# ----------------------------------------------------------------- checking
def _check_method(method) -> str:
    if not isinstance(method, str) or method not in METHODS:
        raise ValueError(f"method: must be one of {', '.join(METHODS)}, got {method!r}")
    return method


def _check_alpha(alpha) -> float:
    if np.ndim(alpha) != 0:
        raise TypeError("alpha must be a scalar, got an array")
    a = float(alpha)
    if not 0.0 <= a <= 1.0:
        raise ValueError(f"alpha: must be in [0, 1], got {a}")
    return a


def _check_stack(V, mask, name: str = "V") -> tuple[np.ndarray, np.ndarray]:
    V = np.asarray(V, dtype=float)
    if V.ndim != 3 or V.shape[2] != 2:
        raise ValueError(f"{name}: expected shape (n, P, 2), got {V.shape}")
    if mask is None:
        mask = np.ones(V.shape[:2], dtype=bool)
    mask = np.asarray(mask, dtype=bool)
    if mask.shape != V.shape[:2]:
        raise ValueError(
            f"mask: expected shape {V.shape[:2]} to match {name}, got {mask.shape}"
        )
    if not np.isfinite(V).all() and not np.all(np.isfinite(V[mask])):
        raise ValueError(f"{name}: vectors must be finite")
    return V, mask


# ------------------------------------------------------------------ kernels
def _unit(V: np.ndarray, valid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors (zeros where invalid or zero) and the updated mask.

    ``V / hypot(V)``; where ``hypot`` overflows or is subnormal the vector is
    first scaled by its largest component (no overflow, no underflow).
    """
    with np.errstate(over="ignore"):
        r = np.hypot(V[..., 0], V[..., 1])
    valid = valid & (r > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        W = V / np.where(valid, r, 1.0)[..., None]
    odd = valid & ((r == np.inf) | (r < 1e-300))
    if np.any(odd):
        X = V[odd]
        X = X / np.max(np.abs(X), axis=-1, keepdims=True)  # largest component +-1
        W[odd] = X / np.hypot(X[:, 0], X[:, 1])[:, None]
    W[~valid] = 0.0
    return W, valid


def _nonzero(V: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """``mask`` without the exactly zero vectors."""
    return mask & ((V[..., 0] != 0) | (V[..., 1] != 0))


class _Cone(NamedTuple):
    count: np.ndarray  # (n,) number of non-zero vectors
    feasible: np.ndarray  # (n,) bool: they lie in a closed half-plane
    va: np.ndarray  # (n, 2) clockwise extreme unit vector (start of the cone)
    vb: np.ndarray  # (n, 2) counter-clockwise extreme unit vector
    width: np.ndarray  # (n,) angular width of the cone (<= pi when feasible)
    line: np.ndarray  # (n,) two gaps >= pi: every vector on one line (both ways)


#: Batches of at most this many vectors take :func:`_cone_core_small`.
_SMALL = 64
_FEASIBLE_GAP = np.pi - ANGLE_TOL


def _cone_core_small(ang: np.ndarray, valid: np.ndarray, line: bool = False):
    """:func:`_cone_core` row by row in Python floats, for small batches.

    The same operations on the same float64 values (sorting, one
    subtraction per gap, the first largest gap, the first valid column at
    an angle), so the same results; a Python loop costs less than the
    numpy calls on a few dozen numbers.
    """
    n, P = valid.shape
    two_pi, lim = _TWO_PI, _FEASIBLE_GAP
    count, feasible, ia, ib, width, two = [], [], [], [], [], []
    cols = range(P)
    for a, v in zip(ang.tolist(), valid.tolist(), strict=True):
        xs = sorted([a[j] for j in cols if v[j]])
        c = len(xs)
        if c:
            ext = xs + [xs[0] + two_pi] * (P - c + 1)
        else:
            ext = [0.0] + [two_pi] * P
        gaps = [ext[i + 1] - ext[i] for i in cols]
        g = max(gaps)
        k = gaps.index(g)  # the first largest gap (as numpy.argmax)
        tb, ta = ext[k], ext[k + 1 if k + 1 < c else 0]
        ja = jb = 0
        for j in cols:
            if v[j] and a[j] == ta:
                ja = j
                break
        for j in cols:
            if v[j] and a[j] == tb:
                jb = j
                break
        count.append(c)
        feasible.append(c == 0 or g >= lim)
        ia.append(ja)
        ib.append(jb)
        width.append(two_pi - g if c else 0.0)
        if line:
            gaps[k] = -np.inf
            two.append(c >= 2 and max(gaps) >= lim)
    return (
        np.array(count, np.intp).reshape(n),
        np.array(feasible, bool).reshape(n),
        np.array(ia, np.intp).reshape(n),
        np.array(ib, np.intp).reshape(n),
        np.array(width, float).reshape(n),
        np.array(two, bool).reshape(n) if line else None,
    )


def _cone_core(ang: np.ndarray, valid: np.ndarray, line: bool = False):
    """The angular part of :func:`_cone` on precomputed angles ``ang`` (n, P).

    Returns ``count, feasible, ia, ib, width, two``: ``ia`` / ``ib`` are the
    columns of ``v_a`` / ``v_b`` (the first valid column at that angle).
    Each row depends on that row alone (and not on trailing invalid
    columns), so callers may batch rows and pad with invalid columns.
    """
    n, P = valid.shape
    if n * P <= _SMALL:
        return _cone_core_small(ang, valid, line)
    rows = np.arange(n)
    count = np.count_nonzero(valid, axis=1)
    full = bool(valid.all())
    ext = np.empty((n, P + 1))
    if full:
        ext[:, :P] = np.sort(ang, axis=1)
    else:
        ext[:, :P] = np.sort(np.where(valid, ang, np.inf), axis=1)
        ext[count == 0, 0] = 0.0
    ext[:, P] = ext[:, 0] + _TWO_PI  # the sentinel: min + 2 pi
    if not full:  # absent vectors (sorted last, inf) take the sentinel angle
        np.minimum(ext[:, :P], ext[:, P:], out=ext[:, :P])
    gaps = ext[:, 1:] - ext[:, :-1]
    k = np.argmax(gaps, axis=1)
    g = gaps[rows, k]
    theta_b = ext[rows, k]
    theta_a = ext[rows, np.where(k + 1 < count, k + 1, 0)]
    eq_a, eq_b = ang == theta_a[:, None], ang == theta_b[:, None]
    if not full:
        eq_a &= valid
        eq_b &= valid
    ia, ib = np.argmax(eq_a, axis=1), np.argmax(eq_b, axis=1)
    feasible = (count == 0) | (g >= np.pi - ANGLE_TOL)
    width = np.where(count >= 1, _TWO_PI - g, 0.0)
    two = None
    if line:
        gaps[rows, k] = -np.inf
        two = (count >= 2) & (np.max(gaps, axis=1) >= np.pi - ANGLE_TOL)
    return count, feasible, ia, ib, width, two


def _cone(U: np.ndarray, valid: np.ndarray, line: bool = False) -> _Cone:
    """Extreme unit vectors of the cone of the vectors ``U`` (n, P, 2), batched.

    ``U`` need not be normalised (``arctan2`` is scale-free); ``valid`` must
    exclude zero vectors (:func:`_nonzero`).

    Sort the angles along axis 1; the largest circular gap between
    consecutive angles is the complement of the cone.  ``v_a`` follows the
    gap (every other vector is counter-clockwise of it: ``v_a x v_j >= 0``)
    and ``v_b`` precedes it (``v_b x v_l <= 0``), as in Algorithm 1.
    Absent vectors take the sentinel angle ``min + 2 pi`` (valid angles are
    ``<= pi <=`` the sentinel), so one sort and one difference give every
    gap, the wrap-around one included.  With
    ``line``, also flag rows with a second gap ``>= pi - ANGLE_TOL``.
    """
    n, P = valid.shape
    if P == 0:
        z = np.zeros((n, 2))
        count = np.zeros(n, np.intp)
        return _Cone(count, np.ones(n, bool), z, z.copy(), np.zeros(n), z[:, 0] > 0)
    rows = np.arange(n)
    ang = np.arctan2(U[..., 1], U[..., 0])
    count, feasible, ia, ib, width, two = _cone_core(ang, valid, line)
    va = _unit(U[rows, ia], np.ones(n, bool))[0]
    vb = _unit(U[rows, ib], np.ones(n, bool))[0]
    if two is None:
        two = np.zeros(n, bool)
    return _Cone(count, feasible, va, vb, width, two)


def _cone_pre(
    ang: np.ndarray, W: np.ndarray, valid: np.ndarray, line: bool = False
) -> _Cone:
    """:func:`_cone` from precomputed angles (n, P) and unit vectors (n, P, 2).

    ``W`` must be ``_unit(U, _nonzero(U, True))``: then every field equals
    that of ``_cone(U, valid, line)`` (the unit vector of a picked column is
    the same floating-point value either way).
    """
    n, P = valid.shape
    if P == 0:
        return _cone(np.zeros((n, 0, 2)), valid, line)
    rows = np.arange(n)
    count, feasible, ia, ib, width, two = _cone_core(ang, valid, line)
    if two is None:
        two = np.zeros(n, bool)
    return _Cone(count, feasible, W[rows, ia], W[rows, ib], width, two)


def _rot_plus(v: np.ndarray) -> np.ndarray:
    """Rot(k, +90 deg) v."""
    return np.stack([-v[..., 1], v[..., 0]], axis=-1)


def _rot_minus(v: np.ndarray) -> np.ndarray:
    """Rot(k, -90 deg) v."""
    return np.stack([v[..., 1], -v[..., 0]], axis=-1)


def _normalise_rows(u: np.ndarray) -> np.ndarray:
    m = np.maximum(np.abs(u[:, 0]), np.abs(u[:, 1]))
    with np.errstate(divide="ignore", invalid="ignore"):
        w = u / np.where(m > 0, m, 1.0)[:, None]
        w /= np.where(m > 0, np.hypot(w[:, 0], w[:, 1]), 1.0)[:, None]
    return w


def _paper(U: np.ndarray, valid: np.ndarray, alpha: float) -> np.ndarray:
    """Algorithm 1, batched (vectors need not be unit); NaN rows when infeasible."""
    return _paper_of(_cone(U, valid), alpha)


def _paper_of(c: _Cone, alpha: float) -> np.ndarray:
    """Algorithm 1's direction from the cone ``c`` (NaN rows when infeasible)."""
    # alpha Rot(+90) v_a + (1 - alpha) Rot(-90) v_b, that is
    # u_x = (1 - alpha) vb_y - alpha va_y, u_y = alpha va_x - (1 - alpha) vb_x,
    # as (1 - alpha) (vb_y, -vb_x) + alpha (-va_y, va_x): x + (-y) is x - y and
    # (-a) v is -(a v) in floating point, so the values are the same
    b = 1.0 - alpha
    u = c.vb[:, ::-1] * np.array([b, -b]) + c.va[:, ::-1] * np.array([-alpha, alpha])
    narrow = c.width <= PARALLEL_TOL
    if narrow.any():
        u[narrow] = c.va[narrow] + c.vb[narrow]  # zero width: the common direction
    u = _normalise_rows(u)
    u[c.count == 0] = 0.0
    u[~c.feasible] = np.nan
    return u


def _goal_closest(U: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Unit direction of ``K = {u : u . U_i >= 0, i >= 1}`` closest to U_0."""
    g = _unit(U[:, 0], valid[:, 0])[0]
    Uc, vc = U[:, 1:], valid[:, 1:]
    return _goal_closest_of(g, valid[:, 0], Uc, vc, _cone(Uc, vc, line=True))


def _goal_closest_of(g, vg, Uc, vc, c: _Cone) -> np.ndarray:
    """:func:`_goal_closest` from a unit goal and the constraints' cone.

    ``g`` is the unit goal (zeros where ``~vg``), ``c`` the cone of the
    constraints ``Uc`` (with ``line=True``).
    """
    # the sign of g . c needs no normalisation of c, and cannot be lost to
    # overflow (|g| = 1: each product is finite, an overflowing sum keeps it)
    with np.errstate(over="ignore"):
        dots = Uc[..., 0] * g[:, None, 0] + Uc[..., 1] * g[:, None, 1]
    # but it can be lost to underflow: a subnormal c's products round to 0
    # (5e-324 * 0.4 == 0); redo those scaled by 2**1000 (exact, so every
    # other zero stays the same zero)
    zero = dots == 0
    if zero.any():
        tiny = np.maximum(np.abs(Uc[..., 0]), np.abs(Uc[..., 1])) < _TINY
        r, k = np.nonzero(zero & vc & tiny)
        S = Uc[r, k] * 2.0**1000
        dots[r, k] = S[:, 0] * g[r, 0] + S[:, 1] * g[r, 1]
    admissible = np.all((dots >= 0) | ~vc, axis=1)
    # K is the arc from Rot(-90) v_b (clockwise end) to Rot(+90) v_a; when
    # the constraints lie on one line (both ways) K is that line's normal,
    # both rays: Rot(+90) v_a and its opposite
    ea, eb = _rot_plus(c.va), _rot_minus(c.vb)
    eb = np.where(c.line[:, None], -ea, eb)
    da, db = np.sum(ea * g, axis=1), np.sum(eb * g, axis=1)
    edge = np.where((da >= db)[:, None], ea, eb)
    u = np.where(admissible[:, None], g, edge)
    u[~vg] = 0.0  # zero goal: the QP answer u = 0
    u[~c.feasible] = np.nan  # K = {0}
    return u


def _directions(U, valid, alpha: float, method: str) -> np.ndarray:
    if method == "paper":
        return _paper(U, valid, alpha) + 0.0  # + 0.0: no negative zeros
    if U.shape[1] == 0:
        raise ValueError("vectors: goal_closest needs the goal as vectors[0]")
    return _goal_closest(U, valid) + 0.0


# --------------------------------------------------------------- public API
def feasible_directions(V, mask=None, alpha: float = 0.5, method: str = "paper"):
    """Algorithm 1 for many robots at once (no Python loop over robots).

    Parameters
    ----------
    V : array_like, shape (n, P, 2)
        Row ``r`` holds robot ``r``'s vectors (``u . v >= 0`` wanted).  For
        ``method="goal_closest"`` column 0 is the goal.
    mask : array_like of bool, shape (n, P), optional
        Which vectors are present (default: all).  Masked-out and exactly
        zero vectors are ignored; for ``"goal_closest"`` a masked-out goal
        counts as a zero goal.
    alpha : float
        Algorithm 1's blend weight in [0, 1] (``"paper"`` only).
    method : {"paper", "goal_closest"}

    Returns
    -------
    ndarray, shape (n, 2)
        Unit directions; zero rows when there is nothing to follow; NaN rows
        where no feasible direction exists.

    Raises
    ------
    ValueError
        Unknown method, alpha outside [0, 1], bad shapes, non-finite vectors.
    TypeError
        Array-valued alpha.

    Notes
    -----
    ``O(n P log P)``: one ``numpy.argsort`` along axis 1 and the largest
    circular gap between sorted angles.  Row ``r`` equals
    ``feasible_direction(V[r][mask[r]], alpha, method)`` (NaN for None).

    Examples
    --------
    >>> V = np.array([[[1.0, 0], [0, 1]], [[1.0, 0], [-1, 0]], [[1.0, 0], [0, 0]]])
    >>> np.round(feasible_directions(V), 4).tolist()
    [[0.7071, 0.7071], [0.0, -1.0], [1.0, 0.0]]
    >>> feasible_directions([[[1.0, 0], [-1, 1], [-1, -1]]]).tolist()
    [[nan, nan]]
    >>> feasible_directions(np.zeros((0, 3, 2))).shape
    (0, 2)
    """
    method = _check_method(method)
    alpha = _check_alpha(alpha)
    V, mask = _check_stack(V, mask)
    return _directions(V, _nonzero(V, mask), alpha, method)


def feasible_direction(vectors, alpha: float = 0.5, method: str = "paper"):
    """Algorithm 1: a unit ``u`` with ``u . v_i >= 0`` for every ``v_i``, or None.

    Parameters
    ----------
    vectors : array_like, shape (P, 2)
        The negative gradients / constraint vectors; for
        ``method="goal_closest"`` ``vectors[0]`` is the goal and the rest are
        constraints.  Exactly zero vectors are ignored.
    alpha : float
        Weight between ``Rot(+90) v_a`` and ``Rot(-90) v_b`` (``"paper"``);
        0.5 gives the bisector of the cone of the vectors.
    method : {"paper", "goal_closest"}

    Returns
    -------
    ndarray, shape (2,), or None
        ``"paper"``: the normalised ``alpha Rot(+90) v_a + (1 - alpha)
        Rot(-90) v_b`` of the unit vectors, the common direction for a
        zero-width cone, ``(0, 0)`` without non-zero vectors, and None
        exactly when no closed half-plane holds them all (they positively
        span the plane; see :data:`ANGLE_TOL`).

        ``"goal_closest"``: the goal's own unit direction when it satisfies
        every constraint; otherwise the edge of ``K = {u : u . v_i >= 0, i
        >= 1}`` nearer to the goal, which is the normalised Euclidean
        projection of the goal onto ``K`` (the QP ``min |u - g|^2`` s.t. ``u
        . v_i >= 0``) whenever that projection is non-zero.  When it is zero
        (every admissible direction is >= 90 degrees from the goal) the QP
        would stop; the nearer edge is still returned, with ``u . g < 0``
        (:func:`compose_direction` reports such a goal as dropped).  A zero
        goal gives ``(0, 0)`` (the QP answer); None exactly when ``K = {0}``
        (the constraints positively span the plane).

    Raises
    ------
    ValueError, TypeError
        As :func:`feasible_directions`.

    Notes
    -----
    ``O(P log P)`` (a sort of the angles).  For ``alpha != 0.5`` the
    literal blend tends to a vector perpendicular to the cone as its width
    tends to 0, so the zero-width rule (:data:`PARALLEL_TOL`) makes the
    answer jump there; at ``alpha = 0.5`` it is continuous.

    Examples
    --------
    >>> feasible_direction([[1.0, 0.0], [0.0, 1.0]]).round(4).tolist()
    [0.7071, 0.7071]
    >>> feasible_direction([[2.0, 0.0], [1e-300, 0.0]]).tolist()  # parallel
    [1.0, 0.0]
    >>> feasible_direction([[1.0, 0.0], [-1.0, 0.0]]).tolist()  # antiparallel
    [0.0, -1.0]
    >>> feasible_direction([[1.0, 0.0], [-1.0, 1.0], [-1.0, -1.0]]) is None
    True
    >>> feasible_direction([[0.0, 1.0], [1.0, 0.0]], method="goal_closest").tolist()
    [0.0, 1.0]
    >>> feasible_direction([[-1.0, 1.0], [1.0, 0.0]], method="goal_closest").tolist()
    [0.0, 1.0]
    """
    v = np.asarray(vectors, dtype=float)
    if v.size == 0:
        v = v.reshape(0, 2)
    if v.ndim != 2 or v.shape[1] != 2:
        raise ValueError(f"vectors: expected shape (P, 2), got {v.shape}")
    u = feasible_directions(v[None], None, alpha, method)[0]
    return None if np.isnan(u[0]) else u


def compose_directions(
    goals,
    C,
    mask=None,
    *,
    alpha: float = 0.5,
    method: str = "paper",
    obstacle_normals=None,
    obstacle_mask=None,
):
    """Prioritised composition for a whole swarm (one call per tick).

    For each robot: try the goal together with its link constraints; if no
    direction satisfies them all, drop the goal and keep the constraints,
    adding the robot's obstacle-clearance half-planes (``obstacle_normals``:
    outward normals of the obstacles within the margin; the goal's
    navigation function was the only barrier against obstacles); if that is
    still infeasible, stop (``u = 0``), which is safe because the other robot
    of each link keeps its own constraint.

    Parameters
    ----------
    goals : array_like, shape (n, 2)
        Goal directions (negative navigation-function gradients).
    C : array_like, shape (n, P, 2)
        Link constraint vectors (``u . c >= 0`` wanted).
    mask : array_like of bool, shape (n, P), optional
        Which constraints are active (default: all).
    alpha : float
    method : {"paper", "goal_closest"}
    obstacle_normals : array_like, shape (n, Q, 2), optional
    obstacle_mask : array_like of bool, shape (n, Q), optional

    Returns
    -------
    U : ndarray, shape (n, 2)
        Unit directions; zero rows where the robot stops or has nothing to
        follow.
    dropped_goal : ndarray of bool, shape (n,)
        The goal was dropped.
    stopped : ndarray of bool, shape (n,)
        Even the constraints (with the obstacle half-planes) were infeasible:
        ``U`` is zero.

    Notes
    -----
    Both methods drop the goal in exactly the same rows: those where the
    goal and the constraints do not lie in a closed half-plane.  With the
    goal kept, ``"goal_closest"`` returns the admissible direction closest
    to the goal; with it dropped, the direction of the constraint (and
    obstacle) cone closest to the goal.

    Examples
    --------
    >>> goals = np.array([[1.0, 0], [1, 0], [1, 0]])
    >>> C = np.array([[[0.0, 1], [0, 0]], [[-1.0, 1], [-1, -1]], [[0.0, 1], [0, -1]]])
    >>> U, dg, st = compose_directions(goals, C, np.array([[1, 0], [1, 1], [1, 1]], bool))
    >>> np.round(U, 4).tolist(), dg.tolist(), st.tolist()
    ([[0.7071, 0.7071], [-1.0, 0.0], [1.0, 0.0]], [False, True, False], [False, False, False])
    >>> N = np.array([[[0.0, 0]], [[1.0, 0]], [[0.0, 0]]])
    >>> U, dg, st = compose_directions(goals, C, np.array([[1, 0], [1, 1], [1, 1]], bool),
    ...                                obstacle_normals=N)
    >>> U[1].tolist(), dg.tolist(), st.tolist()
    ([0.0, 0.0], [False, True, False], [False, True, False])
    """
    method = _check_method(method)
    alpha = _check_alpha(alpha)
    g = np.asarray(goals, dtype=float)
    if g.ndim != 2 or g.shape[1] != 2:
        raise ValueError(f"goals: expected shape (n, 2), got {g.shape}")
    if not np.all(np.isfinite(g)):
        raise ValueError("goals: vectors must be finite")
    n = len(g)
    C = np.asarray(C, dtype=float)
    if C.size == 0 and C.ndim < 3:
        C = C.reshape(n, 0, 2)
    C, mask = _check_stack(C, mask, "C")
    if len(C) != n:
        raise ValueError(f"C: expected {n} rows to match goals, got {len(C)}")
    if obstacle_normals is None:
        N = np.zeros((n, 0, 2))
        nmask = np.zeros((n, 0), bool)
    else:
        N, nmask = _check_stack(obstacle_normals, obstacle_mask, "obstacle_normals")
        if len(N) != n:
            raise ValueError(
                f"obstacle_normals: expected {n} rows to match goals, got {len(N)}"
            )
    # masked-out entries may be non-finite (ignored): zero them for the kernel
    if not np.isfinite(C).all():
        C = np.where(mask[..., None], C, 0.0)
    if not np.isfinite(N).all():
        N = np.where(nmask[..., None], N, 0.0)
    return _compose(g, C, mask, N, nmask, alpha, method)


def _compose(g, C, mask, N, nmask, alpha: float, method: str):
    """:func:`compose_directions` on trusted arrays (the simulator's entry).

    ``g`` (n, 2), ``C`` (n, P, 2), ``mask`` (n, P), ``N`` (n, Q, 2), ``nmask``
    (n, Q): float and bool arrays of those shapes, finite, checked by the
    caller.  The angles and unit vectors of all the vectors are computed
    once; the cone of the goal with the constraints decides feasibility and
    gives Algorithm 1's direction for the robots that keep the goal; one
    more cone (the constraints and obstacle half-planes) serves the robots
    whose goal is dropped, and for ``goal_closest`` every robot (with the
    obstacle half-planes masked out where the goal is kept).  Each row of
    each cone is the same floating-point computation as in the separate
    calls of the literal form (:func:`_cone` is row-wise, and trailing
    masked-out columns change nothing), so the results are identical.
    """
    n, P = mask.shape
    Q = nmask.shape[1]
    U = np.empty((n, 1 + P + Q, 2))
    U[:, 0] = g
    U[:, 1 : 1 + P] = C
    U[:, 1 + P :] = N
    nz = (U[..., 0] != 0) | (U[..., 1] != 0)
    valid = nz.copy()
    valid[:, 1 : 1 + P] &= mask
    valid[:, 1 + P :] &= nmask
    ang = np.arctan2(U[..., 1], U[..., 0])
    W = _unit(U, nz)[0]
    c1 = _cone_pre(ang[:, : 1 + P], W[:, : 1 + P], valid[:, : 1 + P])
    goal_ok = c1.feasible
    drop = ~goal_ok
    if method == "paper":
        out = _paper_of(c1, alpha) + 0.0
        stopped = np.zeros(n, bool)
        if drop.any():
            d = np.flatnonzero(drop)
            c2 = _cone_pre(ang[d, 1:], W[d, 1:], valid[d, 1:])
            u2 = _paper_of(c2, alpha)
            bad = np.isnan(u2[:, 0])
            u2[bad] = 0.0
            out[d] = u2 + 0.0
            stopped[d] = bad
        return out, drop, stopped
    v2 = valid[:, 1:]
    if Q:
        v2 = v2.copy()
        v2[goal_ok, P:] = False  # the goal is kept: no obstacle half-planes
    c2 = _cone_pre(ang[:, 1:], W[:, 1:], v2, line=True)
    u = _goal_closest_of(W[:, 0], valid[:, 0], U[:, 1:], v2, c2)
    stopped = drop & np.isnan(u[:, 0])
    u[stopped] = 0.0
    return u + 0.0, drop, stopped


def compose_direction(
    goal,
    constraints,
    *,
    alpha: float = 0.5,
    method: str = "paper",
    obstacle_normals=None,
) -> Composition:
    """Prioritised feasible direction for one robot (see :func:`compose_directions`).

    Parameters
    ----------
    goal : array_like, shape (2,)
        Goal direction (negative navigation-function gradient).
    constraints : array_like, shape (P, 2)
        Active link constraint vectors (``u . c >= 0`` wanted).
    alpha : float
    method : {"paper", "goal_closest"}
    obstacle_normals : array_like, shape (Q, 2), optional
        Outward normals of the obstacles within the margin; used only once
        the goal is dropped.

    Returns
    -------
    Composition
        ``u`` (2,) unit or zeros (stop), ``dropped`` among ``("goal",
        "constraints")``, ``method``.

    Examples
    --------
    >>> compose_direction([1.0, 0.0], [[0.0, 1.0]]).u.round(4).tolist()
    [0.7071, 0.7071]
    >>> c = compose_direction([1.0, 0.0], [[-1.0, 1.0], [-1.0, -1.0]])
    >>> c.u.tolist(), c.dropped
    ([-1.0, 0.0], ('goal',))
    >>> c = compose_direction([1.0, 0.0], [[-1.0, 1.0], [-1.0, -1.0]],
    ...                       obstacle_normals=[[1.0, 0.0]])
    >>> c.u.tolist(), c.dropped
    ([0.0, 0.0], ('goal', 'constraints'))
    """
    c = np.asarray(constraints, dtype=float)
    if c.size == 0:
        c = c.reshape(0, 2)
    if c.ndim != 2 or c.shape[1] != 2:
        raise ValueError(f"constraints: expected shape (P, 2), got {c.shape}")
    N = None
    if obstacle_normals is not None:
        N = np.asarray(obstacle_normals, dtype=float)
        if N.size == 0:
            N = N.reshape(0, 2)
        if N.ndim != 2 or N.shape[1] != 2:
            raise ValueError(f"obstacle_normals: expected shape (Q, 2), got {N.shape}")
        N = N[None]
    g = np.asarray(goal, dtype=float)
    if g.shape != (2,):
        raise ValueError(f"goal: expected shape (2,), got {g.shape}")
    U, dg, st = compose_directions(
        g[None], c[None], alpha=alpha, method=method, obstacle_normals=N
    )
    dropped = ("goal", "constraints") if st[0] else ("goal",) if dg[0] else ()
    return Composition(U[0], dropped, method)
