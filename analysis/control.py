"""Scenario control parameters: the :class:`Control` dataclass.

Part of the scenario schema ``swarmlink.scenario/1`` (see
:mod:`analysis.scenario`); every key is optional in a file and each is checked
on construction, raising :class:`topo.ScenarioError` with field
``control.<key>``.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any, ClassVar

from topo import ScenarioError

from . import _validate as v

__all__ = ["Control"]

_CONTROL_RULES: dict[str, dict[str, bool]] = {
    "k": {"positive": True},
    "alpha": {"unit": True},
    "range_margin": {"nonnegative": True},
    "los_margin": {"nonnegative": True},
    "dt": {"positive": True},
    "max_speed": {"positive": True},
    "max_time": {"positive": True},
    "goal_tolerance": {"positive": True},
    "stall_window": {"positive": True},
}

_CHOICES: dict[str, tuple[str, ...]] = {
    "mode": ("margin", "paper"),
    "method": ("paper", "goal_closest"),
    "coupling": ("cooperative", "one_sided"),
}

#: Keys of the first schema version: always written by :meth:`Control.to_dict`.
#: Later keys are written only when they differ from their default, so files
#: that do not use them still load in versions that do not know them.
_ALWAYS_WRITTEN = (
    "k",
    "alpha",
    "range_margin",
    "los_margin",
    "dt",
    "max_speed",
    "max_time",
)


def check_choice(value: Any, path: str, choices: tuple[str, ...]) -> str:
    """``value`` as one of the strings ``choices``, else a ScenarioError.

    Examples
    --------
    >>> check_choice("paper", "control.mode", ("margin", "paper"))
    'paper'
    >>> check_choice("fast", "control.mode", ("margin", "paper"))
    Traceback (most recent call last):
    ...
    topo.errors.ScenarioError: control.mode: must be one of margin, paper, got 'fast'
    """
    s = v.get_string(value, path)
    if s not in choices:
        raise ScenarioError(path, f"must be one of {', '.join(choices)}, got {s!r}")
    return s


@dataclass(frozen=True)
class Control:
    """Control parameters of a scenario (every key optional in the file).

    Parameters
    ----------
    k : float, default 4.0
        Navigation-function exponent (Rimon-Koditschek ``k``), ``> 0``.  A
        robot's own ``k`` overrides it (see :attr:`Scenario.robot_k`).
    alpha : float, default 0.5
        Algorithm 1's weight between the two extreme feasible directions,
        in ``[0, 1]`` (the paper uses 0.5).
    range_margin : float, default 0.1
        Distance below ``rho_max`` at which the range constraint becomes
        active, ``>= 0`` and ``< rho_max``.
    los_margin : float, default 0.05
        Clearance of a link segment from obstacles at which the line-of-sight
        constraint becomes active, ``>= 0``.
    dt : float, default 0.01
        Integration step, ``> 0`` and ``<= max_time``.
    max_speed : float, default 1.0
        Speed bound of every robot, ``> 0``.
    max_time : float, default 200.0
        Simulated time limit, ``> 0``.
    mode : {"margin", "paper"}, default "margin"
        ``"margin"``: link constraints enter the active set within
        ``range_margin`` / ``los_margin`` of failing and every step is
        certified (links are never lost).  ``"paper"``: the paper's
        potentials, which only act after a violation (links can be lost).
    method : {"paper", "goal_closest"}, default "paper"
        Feasible-direction rule: Algorithm 1, or the admissible direction
        closest to the goal direction.
    coupling : {"cooperative", "one_sided"}, default "cooperative"
        Both robots of a link work on it (eqs. V.3/V.4), or only the
        lower-index one, using the other's velocity of the same tick (V.5).
    goal_tolerance : float, default 0.05
        A robot within this distance of its goal has reached it and stops.
    stall_window : float, default 20.0
        Simulated seconds over which the summed distance to the goals must
        fall by at least ``goal_tolerance``, else the run has stalled.

    Raises
    ------
    topo.ScenarioError
        With field ``control.<key>``.

    Examples
    --------
    >>> Control().alpha
    0.5
    >>> Control(alpha=2)
    Traceback (most recent call last):
    ...
    topo.errors.ScenarioError: control.alpha: must be in [0, 1], got 2.0
    """

    k: float = 4.0
    alpha: float = 0.5
    range_margin: float = 0.1
    los_margin: float = 0.05
    dt: float = 0.01
    max_speed: float = 1.0
    max_time: float = 200.0
    mode: str = "margin"
    method: str = "paper"
    coupling: str = "cooperative"
    goal_tolerance: float = 0.05
    stall_window: float = 20.0

    CHOICES: ClassVar[dict[str, tuple[str, ...]]] = _CHOICES

    def __post_init__(self) -> None:
        for name, rule in _CONTROL_RULES.items():
            value = v.get_number(getattr(self, name), f"control.{name}", **rule)
            object.__setattr__(self, name, value)
        for name, choices in _CHOICES.items():
            check_choice(getattr(self, name), f"control.{name}", choices)
        if self.dt > self.max_time:
            raise ScenarioError(
                "control.dt", f"must not exceed max_time ({self.max_time!r})"
            )

    def to_dict(self) -> dict[str, float | str]:
        """JSON-ready keys: the first seven always, later ones when not default.

        Examples
        --------
        >>> list(Control().to_dict())[-1]
        'max_time'
        >>> Control(mode="paper").to_dict()["mode"]
        'paper'
        """
        out: dict[str, float | str] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in _ALWAYS_WRITTEN or value != f.default:
                out[f.name] = value
        return out

    @classmethod
    def from_dict(cls, d: Any, path: str = "control") -> Control:
        """Build from a (partial) mapping; missing keys take their defaults."""
        d = v.get_mapping(d, path)
        v.check_keys(
            d, path, (), (*_ALWAYS_WRITTEN, *_CHOICES, "goal_tolerance", "stall_window")
        )
        kw: dict[str, Any] = {}
        for k in d:
            p = v.child(path, k)
            kw[k] = (
                check_choice(d[k], p, _CHOICES[k])
                if k in _CHOICES
                else v.get_number(d[k], p)
            )
        return cls(**kw)
