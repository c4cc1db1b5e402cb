"""Shrinking a counterexample to a minimal one, and the search that finds them.

:func:`shrink` is a greedy delta-debugging shrinker over scenarios: it tries,
in this order, removing a robot (with its links), a link, an obstacle, and
then simplifying each number (coordinates, radii, ``rho_max``) to fewer
decimals; a step is kept only when the scenario is still valid and the
predicate still holds, and it starts over after every kept structural step.
It ends at a 1-minimal scenario: no single further removal or rounding keeps
the predicate.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from topo import Disk, InvalidWorldError, ScenarioError, SphereWorld

from ..scenario import Scenario

__all__ = [
    "ShrinkResult",
    "shrink",
    "confirmed_counterexample",
    "remove_robot",
    "remove_link",
    "remove_obstacle",
]

Predicate = Callable[[Scenario], bool]


@dataclass
class ShrinkResult:
    """The minimal scenario, the steps kept and the predicate calls made."""

    scenario: Scenario
    steps: list[str] = field(default_factory=list)
    calls: int = 0


def _build(s: Scenario, **kw: Any) -> Scenario | None:
    args = {
        "world": s.world,
        "starts": s.starts,
        "goals": s.goals,
        "links": s.links,
        "rho_max": s.rho_max,
        "control": s.control,
        "own_k": s.own_k,
    }
    args.update(kw)
    try:
        return Scenario(**args)
    except (ScenarioError, InvalidWorldError, ValueError):
        return None


def remove_robot(s: Scenario, r: int) -> Scenario | None:
    """``s`` without robot ``r`` and its links (others renumbered); None if invalid.

    Examples
    --------
    >>> from analysis.families import sample_scenario
    >>> s = sample_scenario("paper-small", 0, 0)
    >>> t = remove_robot(s, 0)
    >>> t.n_robots, all(0 <= i < 4 and 0 <= j < 4 for i, j in t.links)
    (4, True)
    """
    if s.n_robots <= 1:
        return None
    keep = [i for i in range(s.n_robots) if i != r]
    new = {old: k for k, old in enumerate(keep)}
    links = [(new[i], new[j]) for i, j in s.links if r not in (i, j)]
    own = tuple(s.own_k[i] for i in keep)
    return _build(s, starts=s.starts[keep], goals=s.goals[keep], links=links, own_k=own)


def remove_link(s: Scenario, k: int) -> Scenario | None:
    """``s`` without desired link number ``k``; None if invalid.

    Examples
    --------
    >>> from analysis.families import sample_scenario
    >>> s = sample_scenario("paper-small", 0, 0)
    >>> len(remove_link(s, 0).links), remove_link(s, 0).links == s.links[1:]
    (4, True)
    """
    return _build(s, links=[e for m, e in enumerate(s.links) if m != k])


def remove_obstacle(s: Scenario, o: int) -> Scenario | None:
    """``s`` without obstacle ``o``; None if invalid.

    Examples
    --------
    >>> from analysis.families import sample_scenario
    >>> s = sample_scenario("paper-small", 0, 0)
    >>> remove_obstacle(s, 3).world.n_obstacles
    3
    """
    obs = [ob for m, ob in enumerate(s.world.obstacles) if m != o]
    return _build(s, world=SphereWorld(s.world.boundary, obs))


def _guard(
    fn: Callable[[float], Scenario | None],
) -> Callable[[float], Scenario | None]:
    def wrapped(x: float) -> Scenario | None:
        try:
            return fn(x)
        except (ScenarioError, InvalidWorldError, ValueError):
            return None

    return wrapped


def _numbers(
    s: Scenario,
) -> Iterator[tuple[str, float, Callable[[float], Scenario | None]]]:
    """Every simplifiable number: (name, value, rebuild-with-new-value)."""
    w = s.world
    for o, ob in enumerate(w.obstacles):
        for axis in (0, 1):

            def with_c(x, o=o, axis=axis):
                obs = list(w.obstacles)
                c = obs[o].center.copy()
                c[axis] = x
                obs[o] = Disk(c, obs[o].radius)
                return _build(s, world=SphereWorld(w.boundary, obs))

            yield (
                f"obstacles[{o}].center[{axis}]",
                float(ob.center[axis]),
                _guard(with_c),
            )

        def with_r(x, o=o):
            obs = list(w.obstacles)
            obs[o] = Disk(obs[o].center, x)
            return _build(s, world=SphereWorld(w.boundary, obs))

        yield f"obstacles[{o}].radius", float(ob.radius), _guard(with_r)
    for name, arr in (("start", s.starts), ("goal", s.goals)):
        for i in range(s.n_robots):
            for axis in (0, 1):

                def with_p(x, name=name, arr=arr, i=i, axis=axis):
                    a = np.array(arr)
                    a[i, axis] = x
                    return _build(s, **{name + "s": a})

                yield f"robots[{i}].{name}[{axis}]", float(arr[i, axis]), _guard(with_p)
    yield "rho_max", float(s.rho_max), lambda x: _build(s, rho_max=x)


def _simpler(x: float) -> list[float]:
    """Values simpler than ``x``: fewer decimals, then smaller magnitude."""
    out = []
    for d in range(0, 4):
        y = round(x, d) + 0.0
        if y != x and y not in out and math.isfinite(y):
            out.append(y)
        if y == x:
            break
    return out


def shrink(
    scenario: Scenario, predicate: Predicate, *, max_calls: int = 2000
) -> ShrinkResult:
    """Greedily shrink ``scenario`` while ``predicate`` holds.

    Parameters
    ----------
    scenario : Scenario
        Must satisfy ``predicate`` (``ValueError`` otherwise).
    predicate : callable
        ``predicate(scenario) -> bool``, e.g. :func:`confirmed_counterexample`.
    max_calls : int
        Budget of predicate calls; the best scenario so far is returned when
        it runs out.

    Returns
    -------
    ShrinkResult

    Examples
    --------
    >>> from analysis.families import sample_scenario
    >>> s = sample_scenario("paper-small", 0, 1)
    >>> r = shrink(s, lambda t: t.world.n_obstacles >= 1 and t.n_robots >= 2)
    >>> r.scenario.n_robots, len(r.scenario.links), r.scenario.world.n_obstacles
    (2, 0, 1)
    """
    res = ShrinkResult(scenario)
    seen: dict[str, bool] = {}

    def test(t: Scenario | None) -> bool:
        if t is None or res.calls >= max_calls:
            return False
        key = t.to_json()
        if key not in seen:
            res.calls += 1
            seen[key] = bool(predicate(t))
        return seen[key]

    if not test(scenario):
        raise ValueError("the scenario does not satisfy the predicate")
    s = scenario
    while res.calls < max_calls:
        changed = False
        for what, count, fn in (
            ("robot", lambda s: s.n_robots, remove_robot),
            ("link", lambda s: len(s.links), remove_link),
            ("obstacle", lambda s: s.world.n_obstacles, remove_obstacle),
        ):
            for k in reversed(range(count(s))):
                t = fn(s, k)
                if test(t):
                    s, changed = t, True
                    res.steps.append(f"removed {what} {k}")
            if changed:
                break
        if changed:
            continue
        for name, x, rebuild in list(_numbers(s)):
            for y in _simpler(x):
                t = rebuild(y)
                if test(t):
                    s = t
                    res.steps.append(f"{name}: {x!r} -> {y!r}")
                    changed = True
                    break
            if changed:
                break  # numbers refer to the old scenario: start over
        if not changed:
            break
    res.scenario = s
    return res


def confirmed_counterexample(scenario: Scenario) -> bool:
    """Whether ``scenario`` is covered and a confirmed failure (dt/2 rerun too).

    The predicate :func:`analysis.study.search` shrinks with; it runs the
    default trial (:func:`analysis._study.trial.conjecture_trial`).

    Examples
    --------
    >>> from analysis.families import sample_scenario
    >>> confirmed_counterexample(sample_scenario("tiny", 0, 0))  # covered, succeeds
    False
    """
    from .trial import conjecture_trial

    try:
        row = conjecture_trial(scenario, {})
    except Exception:
        return False
    return row.get("verdict") == "covered" and bool(row.get("confirmed"))
