"""Simulation results: :class:`Event` and :class:`SimulationResult`.

A result saves to JSON (schema ``swarmlink.run/1``) or ``.npz`` and loads
back equal (floats exactly; non-finite numbers are written as the strings
``"inf"``, ``"-inf"``, ``"nan"`` in JSON).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["RUN_SCHEMA", "EVENT_KINDS", "OUTCOMES", "Event", "SimulationResult"]

RUN_SCHEMA = "swarmlink.run/1"
"""The ``schema`` string of a saved run."""

#: Event kinds and what they mean (one table).
EVENT_KINDS: dict[str, str] = {
    "goal_reached": "a robot came within goal_tolerance of its goal and stopped",
    "link_lost": "a link of G* failed (exact time within the step; paper mode)",
    "link_restored": "a lost link held again (at a tick; paper mode)",
    "infeasible_direction": "no admissible direction: the goal (and maybe the "
    "constraints) was dropped; detail: links (active incident links), own_links "
    "(those whose own constraints with the goal are infeasible), joint",
    "collision": "a proposed step would have left free space and was shortened",
    "stalled": "the summed distance to the goals stopped falling",
    "blocked": "no robot that is not at its goal could move",
    "timeout": "max_time was reached",
}

#: Outcome of a run -> message (one table).
OUTCOMES: dict[str, str] = {
    "success": "every robot reached its goal and no link of G* was lost",
    "link_lost": "a link of G* failed at some instant",
    "blocked": "in one tick no robot that is not at its goal could move",
    "stalled": "robots move but the summed distance to the goals stopped falling",
    "timeout": "max_time was reached first",
}


def _enc(x: Any) -> Any:
    """JSON-ready copy: numpy to Python, non-finite floats to strings."""
    if isinstance(x, np.ndarray):
        return _enc(x.tolist())
    if isinstance(x, np.generic):
        return _enc(x.item())
    if isinstance(x, float):
        return x if math.isfinite(x) else str(x)
    if isinstance(x, dict):
        return {str(k): _enc(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_enc(v) for v in x]
    return x


def _canon(x: Any) -> str:
    """Canonical text of a JSON-like value (NaN equal to NaN)."""
    if isinstance(x, list) and x and isinstance(x[0], Event):
        x = [e.to_dict() for e in x]
    return json.dumps(_enc(x), sort_keys=True)


_NONFINITE = {"inf": math.inf, "-inf": -math.inf, "nan": math.nan}


def _dec_floats(x: Any) -> Any:
    if isinstance(x, str) and x in _NONFINITE:
        return _NONFINITE[x]
    if isinstance(x, list):
        return [_dec_floats(v) for v in x]
    return x


def _num(x) -> str:
    """A margin for people: 4 significant digits (other values as they are)."""
    return f"{x:.4g}" if isinstance(x, int | float) else str(x)


@dataclass(frozen=True)
class Event:
    """Something that happened during a run.

    Attributes
    ----------
    time : float
        Simulated time (for ``link_lost``: the exact failure time inside the
        step).
    kind : str
        One of :data:`EVENT_KINDS`.
    robots : tuple of int
    link : tuple of (int, int) or None
    detail : dict
        JSON-ready details (reason, depth, what was dropped, ...).

    Examples
    --------
    >>> e = Event(1.5, "goal_reached", (2,), None, {"distance": 0.04})
    >>> Event.from_dict(e.to_dict()) == e
    True
    """

    time: float
    kind: str
    robots: tuple[int, ...] = ()
    link: tuple[int, int] | None = None
    detail: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "time": _enc(float(self.time)),
            "kind": self.kind,
            "robots": [int(r) for r in self.robots],
            "link": None if self.link is None else [int(x) for x in self.link],
            "detail": _enc(self.detail),
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Event:
        """Inverse of :meth:`to_dict`."""
        link = d.get("link")
        return cls(
            float(_dec_floats(d["time"])),
            d["kind"],
            tuple(int(r) for r in d["robots"]),
            None if link is None else (int(link[0]), int(link[1])),
            _dec_detail(d.get("detail", {})),
        )


def _dec_detail(d: Any) -> Any:
    if isinstance(d, dict):
        return {k: _dec_detail(v) for k, v in d.items()}
    if isinstance(d, list):
        return [_dec_detail(v) for v in d]
    return _dec_floats(d)


_ARRAYS = (
    "times",
    "positions",
    "reached",
    "min_range_margin",
    "min_los_margin",
    "active_counts",
    "infeasible_counts",
    "own_infeasible_counts",
    "infeasible_per_robot",
)
_DTYPES = {
    "reached": bool,
    "active_counts": np.int64,
    "infeasible_counts": np.int64,
    "own_infeasible_counts": np.int64,
    "infeasible_per_robot": np.int64,
}
#: Per-link arrays added after ``swarmlink.run/1`` was first written: a file
#: without one loads with zeros (such a run never attributed an infeasible
#: direction to a single link's own constraints).
_ADDED = ("own_infeasible_counts",)


@dataclass(eq=False)
class SimulationResult:
    """The record of one simulated run (fixed, documented fields).

    Attributes
    ----------
    times : ndarray (T,)
        Tick times, ``times[0] = 0``.
    positions : ndarray (T, n, 2)
        Robot positions at the ticks; between ticks every robot moves on a
        straight line (the certified step).
    events : list of Event
    outcome : str
        One of :data:`OUTCOMES`.
    reached : ndarray of bool (n,)
        Within ``goal_tolerance`` of the goal at the end.
    links : list of (int, int)
        G*, in scenario order (the per-link arrays follow it).
    min_range_margin : ndarray (L,)
        ``rho_max`` minus the largest link length over the run (exact: the
        length is convex along a linear step, so its maximum is at a tick).
        Negative when the range was violated.
    min_los_margin : ndarray (L,)
        Smallest signed clearance of the link segment from the obstacles at
        the ticks (minus the penetration depth when line of sight was lost;
        ``inf`` without obstacles).
    active_counts : ndarray of int (L,)
        Ticks in which the link's range or line-of-sight constraint was
        active for at least one of its robots.
    infeasible_counts : ndarray of int (L,)
        Joint: ticks in which a robot of the link, with this link's
        constraint active, had no admissible direction for its whole
        constraint set (goal dropped or stopped; the robot's other links
        included).
    own_infeasible_counts : ndarray of int (L,)
        Per link (the conjecture's reading): ticks in which a robot of the
        link had no admissible direction and its goal together with this
        link's own constraints for it (range and every LOS pair) was already
        infeasible (:meth:`analysis.Controller.own_infeasible`).  At most
        ``infeasible_counts`` in cooperative coupling; 0 in files written
        before the field existed.
    infeasible_per_robot : ndarray of int (n,)
        Ticks in which each robot had no admissible direction.
    shortened_steps : int
        Ticks in which at least one robot's step was shortened by bisection.
    same_side : list of (bool or None)
        :func:`topo.same_side_links` per link (None where it cannot be read).
    same_side_reasons : list of (str or None)
        Why ``same_side`` is None for a link.
    min_robot_distance : float
        Smallest distance between two robots at the ticks (robots are points).
    options : dict
        The options used (mode, method, coupling, dt, max_time, ...).
    link_lost_summary : dict or None
        When links were lost: ``deepest_violation`` (largest range excess or
        penetration depth, with its link and kind), ``time_in_violation``
        (total over links), ``per_link`` and ``all_restored``.

    Examples
    --------
    >>> r = SimulationResult.empty(2, [(0, 1)])
    >>> r.outcome, r.positions.shape
    ('timeout', (1, 2, 2))
    >>> SimulationResult.from_dict(r.to_dict()) == r
    True
    """

    times: np.ndarray
    positions: np.ndarray
    events: list[Event]
    outcome: str
    reached: np.ndarray
    links: list[tuple[int, int]]
    min_range_margin: np.ndarray
    min_los_margin: np.ndarray
    active_counts: np.ndarray
    infeasible_counts: np.ndarray
    own_infeasible_counts: np.ndarray
    infeasible_per_robot: np.ndarray
    shortened_steps: int
    same_side: list[bool | None]
    same_side_reasons: list[str | None]
    min_robot_distance: float
    options: dict[str, Any]
    link_lost_summary: dict[str, Any] | None = None

    @classmethod
    def empty(cls, n: int, links) -> SimulationResult:
        """A result with one tick at the origin (for tests and examples)."""
        L = len(links)
        return cls(
            np.zeros(1),
            np.zeros((1, n, 2)),
            [],
            "timeout",
            np.zeros(n, bool),
            [tuple(e) for e in links],
            np.zeros(L),
            np.full(L, np.inf),
            np.zeros(L, np.int64),
            np.zeros(L, np.int64),
            np.zeros(L, np.int64),
            np.zeros(n, np.int64),
            0,
            [None] * L,
            ["empty result"] * L,
            math.inf,
            {},
        )

    # ----------------------------------------------------------- summaries
    def _links_where(self, flags: np.ndarray) -> list[list[int]]:
        return [
            [int(a), int(b)] for (a, b), f in zip(self.links, flags, strict=True) if f
        ]

    @property
    def success(self) -> bool:
        """``outcome == "success"``."""
        return self.outcome == "success"

    @property
    def message(self) -> str:
        """The outcome's message from :data:`OUTCOMES`."""
        return OUTCOMES[self.outcome]

    def event_counts(self) -> dict[str, int]:
        """Number of events of each kind that occurred, in table order."""
        out: dict[str, int] = {}
        for k in EVENT_KINDS:
            c = sum(e.kind == k for e in self.events)
            if c:
                out[k] = c
        return out

    def summary(self) -> dict[str, Any]:
        """Short JSON-ready summary (what the CLI prints).

        Examples
        --------
        >>> sorted(SimulationResult.empty(1, []).summary())[:3]
        ['all_links_kept', 'events', 'infeasible_ticks']
        """
        L = len(self.links)
        own = np.asarray(self.own_infeasible_counts) > 0
        joint = (np.asarray(self.infeasible_counts) > 0) & ~own
        return _enc(
            {
                "outcome": self.outcome,
                "message": self.message,
                "time": float(self.times[-1]),
                "steps": len(self.times) - 1,
                "n_robots": int(self.positions.shape[1]),
                "n_links": L,
                "reached": int(np.sum(self.reached)),
                "all_links_kept": bool(
                    self.link_lost_summary is None
                    and not any(e.kind == "link_lost" for e in self.events)
                ),
                "events": self.event_counts(),
                "min_range_margin": float(
                    np.min(self.min_range_margin, initial=np.inf)
                ),
                "min_los_margin": float(np.min(self.min_los_margin, initial=np.inf)),
                "min_robot_distance": float(self.min_robot_distance),
                "shortened_steps": int(self.shortened_steps),
                "infeasible_ticks": int(np.sum(self.infeasible_per_robot)),
                "own_infeasible_links": self._links_where(own),
                "joint_infeasible_links": self._links_where(joint),
                "same_side": self.same_side,
                "link_lost_summary": self.link_lost_summary,
                "options": self.options,
            }
        )

    def format(self, name: str = "run") -> str:
        """Short human-readable summary (what ``swarmlink simulate`` prints).

        Examples
        --------
        >>> print(SimulationResult.empty(1, []).format("x"))  # doctest: +ELLIPSIS
        x: timeout after 0 s (0 steps): max_time was reached first
        ...
        """
        s = self.summary()
        ev = ", ".join(f"{k} {v}" for k, v in s["events"].items()) or "none"
        lines = [
            f"{name}: {s['outcome']} after {s['time']:g} s ({s['steps']} steps): "
            f"{s['message']}",
            f"robots at their goals: {s['reached']} of {s['n_robots']}; "
            f"links of G* kept throughout: "
            f"{'yes' if s['all_links_kept'] else 'NO'} ({s['n_links']} links)",
            f"events: {ev}",
            f"min range margin {_num(s['min_range_margin'])}, min LOS margin "
            f"{_num(s['min_los_margin'])}, min robot distance "
            f"{_num(s['min_robot_distance'])}",
            f"steps shortened: {s['shortened_steps']}; ticks without an "
            f"admissible direction (robot-ticks): {s['infeasible_ticks']}",
            f"links with an infeasible direction: own constraints with the "
            f"goal {s['own_infeasible_links'] or 'none'}; joint only "
            f"{s['joint_infeasible_links'] or 'none'}",
            f"options: mode {s['options'].get('mode')}, method "
            f"{s['options'].get('method')}, coupling {s['options'].get('coupling')}",
        ]
        ll = self.link_lost_summary
        if ll:
            dv = ll["deepest_violation"]
            lines.append(
                f"links lost: {ll['links_lost']}; deepest violation {dv['depth']:.4g} "
                f"({dv['kind']}, link {dv['link']}); time in violation "
                f"{ll['time_in_violation']:.4g} s; every link came back: "
                f"{'yes' if ll['all_restored'] else 'no'}"
            )
        return "\n".join(lines)

    # ------------------------------------------------------------------ IO
    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict in schema ``swarmlink.run/1``."""
        d: dict[str, Any] = {"schema": RUN_SCHEMA}
        for f in fields(self):
            x = getattr(self, f.name)
            if f.name == "events":
                d["events"] = [e.to_dict() for e in x]
            elif f.name == "links":
                d["links"] = [[int(a), int(b)] for a, b in x]
            else:
                d[f.name] = _enc(x)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> SimulationResult:
        """Inverse of :meth:`to_dict` (checks the schema)."""
        if d.get("schema") != RUN_SCHEMA:
            raise ValueError(
                f"schema: expected {RUN_SCHEMA!r}, got {d.get('schema')!r}"
            )
        kw: dict[str, Any] = {}
        for f in fields(cls):
            if f.name in _ADDED and f.name not in d:
                d = {**d, f.name: [0] * len(d["links"])}
            x = d[f.name]
            if f.name in _ARRAYS:
                arr = np.array(_dec_floats(x), dtype=_DTYPES.get(f.name, float))
                if f.name == "positions":
                    arr = arr.reshape(len(d["times"]), -1, 2)
                kw[f.name] = arr
            elif f.name == "events":
                kw[f.name] = [Event.from_dict(e) for e in x]
            elif f.name == "links":
                kw[f.name] = [(int(a), int(b)) for a, b in x]
            elif f.name == "min_robot_distance":
                kw[f.name] = float(_dec_floats(x))
            else:
                kw[f.name] = _dec_detail(x)
        return cls(**kw)

    def save(self, path: str | os.PathLike) -> None:
        """Write to ``path``: ``.npz`` (arrays + JSON metadata) or JSON."""
        p = Path(path)
        if p.suffix.lower() == ".npz":
            meta = {k: v for k, v in self.to_dict().items() if k not in _ARRAYS}
            arrays = {k: np.asarray(getattr(self, k)) for k in _ARRAYS}
            with open(p, "wb") as fh:
                np.savez_compressed(fh, meta=np.array(json.dumps(meta)), **arrays)
        else:
            p.write_text(json.dumps(self.to_dict(), allow_nan=False) + "\n")

    @classmethod
    def load(cls, path: str | os.PathLike) -> SimulationResult:
        """Read a result written by :meth:`save`."""
        p = Path(path)
        if p.suffix.lower() == ".npz":
            with np.load(p, allow_pickle=False) as z:
                d = json.loads(str(z["meta"]))
                d.update({k: z[k] for k in _ARRAYS if k in z.files})
            return cls.from_dict(d)
        return cls.from_dict(json.loads(p.read_text()))

    # ---------------------------------------------------------------- misc
    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SimulationResult):
            return NotImplemented
        for f in fields(self):
            a, b = getattr(self, f.name), getattr(other, f.name)
            if f.name in _ARRAYS:
                a, b = np.asarray(a), np.asarray(b)
                if a.shape != b.shape or a.dtype != b.dtype:
                    return False
                if not np.array_equal(a, b, equal_nan=a.dtype.kind == "f"):
                    return False
            elif _canon(a) != _canon(b):
                return False
        return True

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return (
            f"SimulationResult(outcome={self.outcome!r}, time={float(self.times[-1])!r}, "
            f"n_robots={self.positions.shape[1]}, n_links={len(self.links)}, "
            f"events={len(self.events)})"
        )
