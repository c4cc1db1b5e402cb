"""The result of :func:`navfn._integrate.solve_batch`.

:class:`BatchResult` (a dict with attribute access, like scipy's
``OdeResult``), the status table :data:`STATUS_MESSAGES` and the grouping of
chronologically appended records by trajectory.
"""

from __future__ import annotations

import numpy as np

__all__ = ["BatchResult", "STATUS_MESSAGES"]

#: Status code -> message, one entry per outcome of a trajectory.
STATUS_MESSAGES: dict[int, str] = {
    -1: "Integration step failed (step size too small or non-finite field).",
    -2: "Maximum number of steps exceeded.",
    0: "The solver successfully reached the end of the integration interval.",
    1: "A termination event occurred.",
}


class BatchResult(dict):
    """Result of :func:`solve_batch`: a dict with attribute access.

    Fields (``n`` trajectories, state dimension ``d``):

    ``t`` : list of n arrays (n_i,)
        Recorded times of each trajectory (start, every accepted step and the
        ``refine - 1`` interpolated points inside it, final time).
    ``y`` : list of n arrays (n_i, d)
        The states at ``t``.
    ``t_events``, ``y_events`` : list of n lists (one per event) of arrays
        Like scipy's fields, per trajectory.
    ``t_final``, ``y_final`` : arrays (n,), (n, d)
        Where each trajectory stopped.
    ``status`` : int array (n,)
        A key of :data:`STATUS_MESSAGES` per trajectory.
    ``message`` : list of str
    ``success`` : bool array (n,), ``status >= 0``.
    ``n_steps``, ``n_rejected`` : int arrays (n,)
        Accepted and rejected steps per trajectory.
    ``nfev`` : int
        Number of calls of the field (each on many rows).
    """

    def __getattr__(self, name: str):
        try:
            return self[name]
        except KeyError as e:
            raise AttributeError(name) from e

    __setattr__ = dict.__setitem__  # type: ignore[assignment]
    __delattr__ = dict.__delitem__  # type: ignore[assignment]

    def __repr__(self) -> str:
        width = max(map(len, self.keys()), default=0) + 1
        return "\n".join(f"{k.rjust(width)}: {v!r}" for k, v in self.items())

    def __dir__(self):
        return list(self.keys())

    def trajectory(self, i: int) -> BatchResult:
        """The scipy-like result of trajectory ``i`` alone (``y`` is (d, n_i))."""
        return BatchResult(
            t=self.t[i],
            y=self.y[i].T,
            t_events=self.t_events[i],
            y_events=self.y_events[i],
            status=int(self.status[i]),
            message=self.message[i],
            success=bool(self.success[i]),
        )


def split_records(ids: list, vals: list, n: int, tail: tuple) -> list[np.ndarray]:
    """Group chronologically appended records by trajectory (stable sort)."""
    if not ids:
        return [np.zeros((0, *tail)) for _ in range(n)]
    idx = np.concatenate(ids)
    v = np.concatenate(vals)
    order = np.argsort(idx, kind="stable")
    counts = np.bincount(idx, minlength=n)
    return np.split(v[order], np.cumsum(counts)[:-1])


def split_events(ids: list, vals: list, n: int, tail: tuple) -> list[list]:
    per_event = [split_records(i, v, n, tail) for i, v in zip(ids, vals, strict=True)]
    return [[pe[i] for pe in per_event] for i in range(n)]
