"""Pseudo-arclength continuation of psi's critical points in ``k`` (private).

The critical points of ``psi_k = k log gamma - log beta`` solve

    F(q, k) = k g(q) - b(q) = 0,   g = grad log gamma = 2 (q - q_f) / gamma,
                                     b = grad log beta,

which is *linear* in ``k``.  Over all ``k`` they form curves ("branches") in
``(q, u)`` space, ``u = log k``.  The Jacobian of ``F`` in ``(q, u)`` is the
2 x 3 matrix ``[H | k g]`` (``H`` = psi's Hessian), so the branch tangent is
the cross product of its two rows; its ``u`` component is ``det H`` (up to a
positive factor).  Hence ``k`` turns back along a branch (a *fold*) exactly
where ``det H`` changes sign, and an oriented trace that watches the sign of
``det H`` finds every fold and every symmetric (pitchfork) crossing of the
branches it follows.

Tracing is batched over all branches: each step is a predictor along the
tangent plus a Newton corrector on ``[F = 0, t . (x - x_pred) = 0]``, solved
as stacked 3 x 3 systems.  Coordinates are scaled, ``y = (q - c0) / R0``, so
that one unit of ``y`` and of ``u`` weigh alike.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _kernels as _k
from .function import NavigationFunction

__all__: list[str] = []

H0 = 1e-2  # first step (scaled arclength)
H_MAX = 4e-2  # largest step: 4 % of R0 in q, or 4 % in k
H_MIN = 1e-10
MAX_TURN = 0.12  # largest tangent turn per step (radians)
MAX_DRIFT = 0.2  # largest corrector distance as a fraction of the step
MAX_STEPS = 20000
NEWTON_IT = 8


class Split:
    """``F(q, k)``, ``H(q, k)`` and ``dF/du`` at points with a ``k`` per row.

    ``F = grad psi_k = k g - grad log beta`` with ``g = grad log gamma``
    (psi is linear in ``k``) and ``dF/du = k g``, from the psi kernel with
    one ``k`` per row.
    """

    def __init__(self, world, goal) -> None:
        nf = NavigationFunction(world, goal, 1.0)  # validates world and goal
        self.world = world
        self.geo = _k.geometry(world)
        self.goal = nf.goal
        self.c0 = self.geo.c0
        self.L = self.geo.R0
        self.gc = self.goal - self.c0

    def eval(self, q: np.ndarray, k: np.ndarray, hess: bool = True):
        """``(F, H, Fu, ok)`` for points ``q`` (B, 2) at ``k`` (B,)."""
        p = _k.evaluate(
            self.geo, q - self.c0, self.gc, k, 2 if hess else 1, value=False
        )
        F, H, gam, g = p["gpsi"], p["hpsi"], p["gam"], p["gl"]
        F[~p["ok"]] = np.nan  # outside open free space, as psi_gradient
        ok = p["ok"] & (gam > 0) & np.all(np.isfinite(F), axis=1)
        if hess:
            H[~p["ok"]] = np.nan
            ok &= np.all(np.isfinite(H), axis=(1, 2))
        return F, H, k[:, None] * g, ok

    def tangent(self, H: np.ndarray, Fu: np.ndarray) -> np.ndarray:
        """Unit branch tangent in scaled ``(y, u)`` coordinates, (B, 3)."""
        r1 = np.concatenate([H[:, 0, :] * self.L, Fu[:, :1]], axis=1)
        r2 = np.concatenate([H[:, 1, :] * self.L, Fu[:, 1:]], axis=1)
        t = np.cross(r1, r2)
        return t / np.linalg.norm(t, axis=1)[:, None]

    def correct(self, x0: np.ndarray, normal: np.ndarray, anchor: np.ndarray):
        """Newton on ``[F = 0, normal . (x - anchor) = 0]`` from ``x0`` (B, 3).

        ``x = (y0, y1, u)``.  Returns ``(x, converged, iterations)``.
        """
        x = x0.copy()
        n = len(x)
        conv = np.zeros(n, dtype=bool)
        its = np.full(n, NEWTON_IT + 1)
        alive = np.ones(n, dtype=bool)
        for it in range(NEWTON_IT):
            idx = np.flatnonzero(alive & ~conv)
            if not len(idx):
                break
            q = self.c0 + self.L * x[idx, :2]
            F, H, Fu, ok = self.eval(q, np.exp(x[idx, 2]))
            alive[idx[~ok]] = False
            if not ok.any():
                break
            idx, F, H, Fu = idx[ok], F[ok], H[ok], Fu[ok]
            J = np.zeros((len(idx), 3, 3))
            J[:, :2, :2] = H * self.L
            J[:, :2, 2] = Fu
            J[:, 2, :] = normal[idx]
            rhs = np.concatenate(
                [F, np.sum(normal[idx] * (x[idx] - anchor[idx]), axis=1)[:, None]],
                axis=1,
            )
            try:
                dx = np.linalg.solve(J, -rhs[:, :, None])[:, :, 0]
            except np.linalg.LinAlgError:
                alive[idx] = False
                break
            x[idx] += dx
            step = np.linalg.norm(dx, axis=1)
            done = step < 1e-12 * (1.0 + np.abs(x[idx, 2]))
            conv[idx[done]] = True
            its[idx[done]] = it + 1
        return x, conv & alive, its


@dataclass
class Branch:
    """One traced branch: rows ``(q0, q1, k, det H)`` (P, 4) in trace order."""

    rows: np.ndarray
    closed: bool = False
    failed: bool = False

    def array(self) -> np.ndarray:
        return self.rows


def trace(split: Split, q: np.ndarray, k: np.ndarray, u_lo: float, u_hi: float):
    """Trace branches from critical points ``q`` (S, 2) at ``k`` (S,), both ways.

    Returns ``(branches, brackets)``; each bracket is ``(xa, xb)`` in scaled
    coordinates, two consecutive accepted points with opposite ``det H``.
    """
    s = len(q)
    if not s:
        return [], []
    L, c0 = split.L, split.c0
    x = np.repeat(np.column_stack([(q - c0) / L, np.log(k)]), 2, axis=0)
    F, H, Fu, ok = split.eval(c0 + L * x[:, :2], np.exp(x[:, 2]))
    t = split.tangent(H, Fu)
    t[1::2] *= -1.0  # the two directions
    det = np.linalg.det(H)
    nb = len(x)
    h = np.full(nb, H0)
    active = ok.copy()
    start = x.copy()
    first = np.column_stack([c0 + L * x[:, :2], np.exp(x[:, 2]), det])
    last = det.copy()
    closed = np.zeros(nb, dtype=bool)
    failed = np.zeros(nb, dtype=bool)
    hist_id: list[np.ndarray] = [np.zeros(0, dtype=int)]
    hist: list[np.ndarray] = [np.zeros((0, 4))]
    brackets = []
    steps = np.zeros(nb, dtype=int)
    span = np.zeros(nb)
    while active.any():
        idx = np.flatnonzero(active)
        pred = x[idx] + h[idx, None] * t[idx]
        xn, conv, its = split.correct(pred, t[idx], pred)
        good = conv.copy()
        q_new = c0 + L * xn[:, :2]
        good &= np.asarray(split.world.contains(q_new), dtype=bool)
        drift = np.linalg.norm(xn - pred, axis=1)
        good &= drift <= MAX_DRIFT * h[idx]
        tn = np.zeros_like(pred)
        detn = np.zeros(len(idx))
        if good.any():
            gi = np.flatnonzero(good)
            _, Hn, Fun, okn = split.eval(q_new[gi], np.exp(xn[gi, 2]))
            tg = split.tangent(Hn, Fun)
            flip = np.sum(tg * t[idx[gi]], axis=1) < 0
            tg[flip] *= -1.0
            tn[gi] = tg
            detn[gi] = np.linalg.det(Hn)
            cosang = np.clip(np.sum(tg * t[idx[gi]], axis=1), -1.0, 1.0)
            good[gi] &= okn & (np.arccos(cosang) <= MAX_TURN)
        rej, acc, ga = idx[~good], idx[good], np.flatnonzero(good)
        h[rej] *= 0.5
        dead = rej[h[rej] < H_MIN]
        failed[dead] = True
        active[dead] = False
        if len(acc):
            xnew, dnew = xn[ga], detn[ga]
            for i in np.flatnonzero(np.sign(dnew) != np.sign(last[acc])):
                brackets.append((x[acc[i]].copy(), xnew[i].copy()))
            x[acc], t[acc], last[acc] = xnew, tn[ga], dnew
            steps[acc] += 1
            span[acc] += h[acc]
            hist_id.append(acc)
            hist.append(np.column_stack([q_new[ga], np.exp(xnew[:, 2]), dnew]))
            grow = (its[ga] <= 3) & (drift[ga] < 0.05 * h[acc])
            h[acc[grow]] = np.minimum(1.5 * h[acc[grow]], H_MAX)
            out = (x[acc, 2] < u_lo - 1e-9) | (x[acc, 2] > u_hi + 1e-9)
            back = (span[acc] > 4 * H_MAX) & (
                np.linalg.norm(x[acc] - start[acc], axis=1) < h[acc]
            )
            closed[acc[back & ~out]] = True
            long = steps[acc] >= MAX_STEPS
            failed[acc[long & ~out & ~back]] = True
            active[acc[out | back | long]] = False
    ids = np.concatenate(hist_id)
    rows = np.vstack(hist)
    order = np.argsort(ids, kind="stable")
    ids, rows = ids[order], rows[order]
    cuts = np.searchsorted(ids, np.arange(nb + 1))
    branches = [
        Branch(
            rows=np.vstack([first[j], rows[cuts[j] : cuts[j + 1]]]),
            closed=bool(closed[j]),
            failed=bool(failed[j]),
        )
        for j in range(nb)
    ]
    return branches, brackets


def refine(split: Split, xa: np.ndarray, xb: np.ndarray, tol: float = 1e-14):
    """Locate ``det H = 0`` on the branch between ``xa`` and ``xb`` (Illinois).

    Points on the branch are parametrised by ``s`` in [0, 1] through the
    hyperplanes ``(xb - xa) . (x - xa - s (xb - xa)) = 0``.  Returns
    ``(q, k, H)`` at the zero.
    """
    chord = (xb - xa)[None, :]

    def at(s: float, guess: np.ndarray):
        anchor = (xa + s * (xb - xa))[None, :]
        x, conv, _ = split.correct(guess[None, :], chord, anchor)
        if not conv[0]:
            x, conv, _ = split.correct(anchor, chord, anchor)
        q = split.c0 + split.L * x[0, :2]
        k = float(np.exp(x[0, 2]))
        _, H, _, _ = split.eval(q[None, :], np.array([k]))
        return x[0], q, k, H[0], float(np.linalg.det(H[0]))

    _, _, _, _, fa = at(0.0, xa)
    _, _, _, _, fb = at(1.0, xb)
    sa, sb = 0.0, 1.0
    guess = xa
    side = 0
    best = None
    for _ in range(200):
        s = sb - fb * (sb - sa) / (fb - fa) if fb != fa else 0.5 * (sa + sb)
        if not (min(sa, sb) < s < max(sa, sb)):
            s = 0.5 * (sa + sb)
        x, q, k, H, f = at(s, guess)
        guess = x
        best = (q, k, H)
        if f == 0.0 or abs(sb - sa) < tol:
            break
        if np.sign(f) == np.sign(fb):
            sb, fb = s, f
            if side == 1:
                fa *= 0.5
            side = 1
        else:
            sa, fa = s, f
            if side == -1:
                fb *= 0.5
            side = -1
    return best


def slice_points(branches, k: float) -> np.ndarray:
    """Linear interpolation of every branch at ``k``, (P, 2)."""
    out = []
    u = np.log(k)
    for br in branches:
        a = br.array()
        if len(a) < 2:
            continue
        uu = np.log(a[:, 2])
        lo, hi = uu[:-1] - u, uu[1:] - u
        for i in np.flatnonzero(lo * hi <= 0):
            w = 0.0 if hi[i] == lo[i] else lo[i] / (lo[i] - hi[i])
            out.append(a[i, :2] + w * (a[i + 1, :2] - a[i, :2]))
    return np.array(out, dtype=float).reshape(-1, 2)


def polish_at_k(split: Split, q: np.ndarray, k: float, iters: int = 30):
    """Newton on ``F(., k) = 0`` from points ``q`` (P, 2); NaN where it fails."""
    q = np.array(q, dtype=float).reshape(-1, 2)
    y, _ = _k.newton(
        split.geo, q - split.c0, split.gc, float(k), iters, tol=1e-13, nan_failed=True
    )
    q = y + split.c0
    q[~np.asarray(split.world.contains(np.nan_to_num(q, nan=1e300)))] = np.nan
    return q
