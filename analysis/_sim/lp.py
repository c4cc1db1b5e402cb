"""One-sided coupling (eq. V.5): velocities in decreasing robot index.

On each link ``(i, j)``, ``i < j``, robot ``i`` is the active one: it knows
robot ``j``'s velocity of the same tick and keeps the link's margin from
decreasing to first order, ``v_i . u_i + v_j . u_j >= 0`` for every active
constraint (margin-mode constraint vectors, or negative potential
gradients in paper mode), i.e. the half-plane ``v_i . u_i >= -v_j . u_j``.
Robot ``j`` does not work on the link.  Robot ``i`` then solves exactly

    maximise g_i . u   subject to   a_m . u >= b_m (all m),   |u| <= s_i,

a 2-D linear program with a disk speed bound (``g_i`` its navigation
direction, ``s_i`` its speed bound), by enumerating the candidate optima:
``s_i g_i``, the origin, the feet and circle points of every constraint
line, and every intersection of two lines.  This needs a Python loop over
the robots (each robot waits for the higher-index ones).
"""

from __future__ import annotations

import numpy as np

__all__ = ["solve_lp2", "one_sided"]

_TOL = 1e-12


def solve_lp2(
    g: np.ndarray, s: float, A: np.ndarray, b: np.ndarray
) -> np.ndarray | None:
    """Maximise ``g . u`` over ``{u : A u >= b, |u| <= s}``; None if empty.

    Ties (e.g. ``g = 0``) go to the shortest ``u``.

    Examples
    --------
    >>> solve_lp2(np.array([1.0, 0]), 1.0, np.zeros((0, 2)), np.zeros(0)).tolist()
    [1.0, 0.0]
    >>> u = solve_lp2(np.array([1.0, 0]), 1.0, np.array([[-1.0, 1]]), np.array([0.0]))
    >>> np.round(u, 6).tolist()  # u_y >= u_x: the best point of the arc
    [0.707107, 0.707107]
    >>> solve_lp2(np.array([1.0, 0]), 1.0, np.array([[1.0, 0]]), np.array([2.0])) is None
    True
    """
    A = np.asarray(A, float).reshape(-1, 2)
    b = np.asarray(b, float).reshape(-1)
    keep = np.any(A != 0, axis=1)
    if not np.all(keep):
        if np.any(b[~keep] > _TOL):
            return None
        A, b = A[keep], b[keep]
    cands = [np.zeros((1, 2))]
    gn = np.hypot(*g)
    if gn > 0 and s > 0:
        cands.append((s * g / gn)[None])
    if len(A):
        an = np.hypot(A[:, 0], A[:, 1])
        ah, c = A / an[:, None], b / an
        foot = c[:, None] * ah
        cands.append(foot)
        h = np.sqrt(np.maximum(s * s - c * c, 0.0))
        perp = np.stack([-ah[:, 1], ah[:, 0]], axis=1)
        cands += [foot + h[:, None] * perp, foot - h[:, None] * perp]
        if len(A) > 1:
            p, q = np.triu_indices(len(A), 1)
            det = A[p, 0] * A[q, 1] - A[p, 1] * A[q, 0]
            ok = np.abs(det) > 1e-14 * an[p] * an[q]
            p, q, det = p[ok], q[ok], det[ok]
            x = (b[p] * A[q, 1] - A[p, 1] * b[q]) / det
            y = (A[p, 0] * b[q] - b[p] * A[q, 0]) / det
            cands.append(np.stack([x, y], axis=1))
    U = np.concatenate(cands)
    norm = np.hypot(U[:, 0], U[:, 1])
    # pull candidates just outside the disk (rounding) back onto it
    over = norm > s
    U[over] *= (s / norm[over])[:, None]
    norm = np.minimum(norm, s)
    ok = norm <= s * (1 + 1e-12)
    if len(A):
        slack = A @ U.T - b[:, None]  # (K, C)
        tol = _TOL * (an[:, None] * s + np.abs(b)[:, None] + 1.0)
        ok &= np.all(slack >= -tol, axis=0)
    if not np.any(ok):
        return None
    U, norm = U[ok], norm[ok]
    val = U @ g
    best = val >= val.max() - 1e-12 * (gn * s + 1.0)
    k = np.flatnonzero(best)[np.argmin(norm[best])]
    return U[k] + 0.0


def one_sided(G, speed, links, link, vi, vj, N, nmask):
    """Velocities (n, 2) under eq. V.5, computed in decreasing robot index.

    Parameters
    ----------
    G : ndarray (n, 2)
        Unit goal directions.
    speed : ndarray (n,)
        Speed bounds.
    links : ndarray of int (L, 2)
        Rows ``i < j``.
    link : ndarray of int (K,)
        The link of each active constraint.
    vi, vj : ndarray (K, 2)
        Its vectors for the link's two robots.
    N : ndarray (n, Q, 2), nmask : ndarray of bool (n, Q)
        Obstacle normals near each robot (half-planes ``n . u >= 0``).

    Returns
    -------
    V : ndarray (n, 2)
    dropped_goal, stopped : ndarray of bool (n,)
        Both True where the program had no solution (the robot stops).

    Examples
    --------
    >>> G = np.array([[1.0, 0], [1.0, 0]])
    >>> links = np.array([[0, 1]])
    >>> vi = np.array([[1.0, 0]]); vj = -vi   # range: q_j - q_i = (1, 0)
    >>> V, d, s = one_sided(G, np.ones(2), links, np.array([0]), vi, vj,
    ...                     np.zeros((2, 0, 2)), np.zeros((2, 0), bool))
    >>> V.tolist()  # robot 1 moves first; robot 0 keeps up
    [[1.0, 0.0], [1.0, 0.0]]
    """
    n = len(G)
    V = np.zeros((n, 2))
    stopped = np.zeros(n, bool)
    links = np.asarray(links, int).reshape(-1, 2)
    owner = links[link, 0] if len(link) else np.zeros(0, int)
    order = np.argsort(owner, kind="stable")
    lo = np.searchsorted(owner[order], np.arange(n + 1))
    partner = links[link, 1] if len(link) else np.zeros(0, int)
    for i in range(n - 1, -1, -1):
        rows = order[lo[i] : lo[i + 1]]
        A = [vi[rows]]
        b = [-np.sum(vj[rows] * V[partner[rows]], axis=1)]
        q = nmask[i]
        if np.any(q):
            A.append(N[i, q])
            b.append(np.zeros(int(q.sum())))
        u = solve_lp2(G[i], float(speed[i]), np.concatenate(A), np.concatenate(b))
        if u is None:
            stopped[i] = True
        else:
            V[i] = u
    return V, stopped.copy(), stopped
