"""Study statistics and the shrinker against independent oracles.

* The Clopper-Pearson bounds at any confidence: ``scipy.stats.binomtest``
  and their defining equations on the binomial tails (``scipy.stats.binom``,
  and mpmath's regularised incomplete beta for the zero-failure bound).
* The shrinker on planted predicates: the result satisfies the predicate,
  is never larger, and is 1-minimal, checked by a brute force written here
  (every single removal through the public ``remove_*`` functions and every
  rounding of every number rebuilt by hand), within the call budget.
"""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.stats import binomtest

from analysis import Scenario
from analysis._study.shrink import remove_link, remove_obstacle, remove_robot
from analysis.families import sample_scenario
from analysis.study import clopper_pearson, rate_summary, shrink, zero_failure_upper
from topo import Disk, InvalidWorldError, ScenarioError, SphereWorld

confidences = st.one_of(
    st.sampled_from([0.5, 0.9, 0.95, 0.99, 0.999]), st.floats(0.5, 0.9999)
)


# --------------------------------------------------------------- intervals
@settings(max_examples=80, deadline=None)
@given(st.integers(1, 3000), st.data(), confidences)
def test_clopper_pearson_at_any_confidence(n, data, conf):
    k = data.draw(st.sampled_from([0, n, 1, n - 1]) | st.integers(0, n))
    lo, hi = clopper_pearson(k, n, conf)
    a = 1 - conf
    # the defining tail equations, in 25 digits (mpmath's regularised
    # incomplete beta): P(X >= k | lo) = a/2 and P(X <= k | hi) = a/2
    with mpmath.workdps(25):
        if k > 0:
            t_lo = mpmath.betainc(k, n - k + 1, 0, mpmath.mpf(lo), regularized=True)
            assert float(t_lo) == pytest.approx(a / 2, rel=1e-9)
        if k < n:
            t_hi = mpmath.betainc(k + 1, n - k, mpmath.mpf(hi), 1, regularized=True)
            assert float(t_hi) == pytest.approx(a / 2, rel=1e-9)
    assert lo == 0.0 if k == 0 else lo > 0.0
    assert hi == 1.0 if k == n else hi < 1.0
    # scipy's binomtest finds the same interval by root finding (to its own
    # tolerance, ~1e-9 relative: it is the less accurate of the two)
    ref = binomtest(k, n).proportion_ci(confidence_level=conf, method="exact")
    assert lo == pytest.approx(ref.low, rel=1e-7, abs=1e-14)
    assert hi == pytest.approx(ref.high, rel=1e-7, abs=1e-14)
    assert 0.0 <= lo <= k / n <= hi <= 1.0
    # a wider confidence never gives a narrower interval
    lo2, hi2 = clopper_pearson(k, n, min(conf + (1 - conf) / 2, 0.99999))
    assert lo2 <= lo and hi2 >= hi


def test_clopper_pearson_is_more_accurate_than_binomtest():
    # 1 failure in 85 at 99%: lo = 1 - 0.995^(1/85) in closed form
    lo, _ = clopper_pearson(1, 85, 0.99)
    with mpmath.workdps(40):
        exact = 1 - mpmath.mpf("0.995") ** (mpmath.mpf(1) / 85)
    assert lo == pytest.approx(float(exact), rel=1e-14)


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 10**6), confidences)
def test_zero_failure_upper_solves_its_tail_equation(n, conf):
    u = zero_failure_upper(n, conf)
    assert 0.0 < u < 1.0
    # P(0 failures in n | p = u) = 1 - conf, in 50 digits
    with mpmath.workdps(50):
        tail = (1 - mpmath.mpf(u)) ** n
        # the one-sided Clopper-Pearson bound: the Beta(1, n) conf-quantile
        inc = mpmath.betainc(1, n, 0, mpmath.mpf(u), regularized=True)
    assert float(tail) == pytest.approx(1 - conf, rel=1e-8)
    assert float(inc) == pytest.approx(conf, rel=1e-8)
    if n >= 2:  # and the upper end of the two-sided interval at 2 conf - 1
        assert u == pytest.approx(clopper_pearson(0, n, 2 * conf - 1)[1], rel=1e-7)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 500), st.data(), confidences)
def test_rate_summary_is_consistent(n, data, conf):
    r = rate_summary(k := data.draw(st.integers(0, n)), n, conf)
    if n == 0:
        assert r == {
            "n": 0,
            "failures": 0,
            "rate": None,
            "ci": None,
            "upper_one_sided": None,
        }
        return
    assert (r["n"], r["failures"], r["confidence"]) == (n, k, conf)
    assert r["rate"] == k / n
    assert r["ci"] == list(clopper_pearson(k, n, conf))
    assert r["ln100_over_n"] == pytest.approx(math.log(1 / (1 - conf)) / n)
    if k == 0:
        assert r["upper_one_sided"] == zero_failure_upper(n, conf)
        assert r["upper_one_sided"] <= r["ci"][1]
    else:
        assert r["upper_one_sided"] is None


# ---------------------------------------------------------------- shrinker
def rebuilt(s: Scenario, **kw):
    """``s`` with some fields replaced, or None when that is not a scenario."""
    args = dict(
        world=s.world,
        starts=s.starts,
        goals=s.goals,
        links=s.links,
        rho_max=s.rho_max,
        control=s.control,
        own_k=s.own_k,
    )
    args.update(kw)
    try:
        return Scenario(**args)
    except (ScenarioError, InvalidWorldError, ValueError):
        return None


def roundings(s: Scenario):
    """Every scenario one rounding (0-3 decimals) of one number away from s."""
    w = s.world
    for o, d in enumerate(w.obstacles):
        for part in ("x", "y", "r"):
            x = {"x": d.center[0], "y": d.center[1], "r": d.radius}[part]
            for y in {round(float(x), k) + 0.0 for k in range(4)} - {float(x)}:
                c = np.array(d.center, float)
                r = float(d.radius)
                if part == "r":
                    r = y
                else:
                    c["xy".index(part)] = y
                obs = list(w.obstacles)
                try:
                    obs[o] = Disk(c, r)
                    world = SphereWorld(w.boundary, obs)
                except (ScenarioError, InvalidWorldError, ValueError):
                    continue
                yield rebuilt(s, world=world)
    for name in ("starts", "goals"):
        arr = getattr(s, name)
        for i in range(s.n_robots):
            for ax in (0, 1):
                x = float(arr[i, ax])
                for y in {round(x, k) + 0.0 for k in range(4)} - {x}:
                    a = np.array(arr)
                    a[i, ax] = y
                    yield rebuilt(s, **{name: a})
    x = float(s.rho_max)
    for y in {round(x, k) + 0.0 for k in range(4)} - {x}:
        yield rebuilt(s, rho_max=y)


def assert_one_minimal(m: Scenario, pred) -> None:
    for fn, count in (
        (remove_robot, m.n_robots),
        (remove_link, len(m.links)),
        (remove_obstacle, m.world.n_obstacles),
    ):
        for k in range(count):
            t = fn(m, k)
            assert t is None or not pred(t), (fn.__name__, k)
    for t in roundings(m):
        assert t is None or not pred(t)


def jittered(s: Scenario, seed: int) -> Scenario | None:
    """s with every number moved by up to 5e-3 (five decimals): room to round."""
    rng = np.random.default_rng(seed)

    def j(shape):
        return np.round(rng.uniform(-5e-3, 5e-3, shape), 5)

    w = s.world
    try:
        obs = [
            Disk(np.asarray(d.center) + j(2), float(d.radius) + float(j(())))
            for d in w.obstacles
        ]
        world = SphereWorld(w.boundary, obs)
    except (ScenarioError, InvalidWorldError, ValueError):
        return None
    return rebuilt(
        s,
        world=world,
        starts=s.starts + j(s.starts.shape),
        goals=s.goals + j(s.goals.shape),
        rho_max=s.rho_max + float(j(())),
    )


@st.composite
def planted(draw, s: Scenario):
    """A predicate s satisfies: marked robots and obstacles kept, thresholds met.

    Marked elements are found again by position (within 0.3), so they may be
    renumbered; the thresholds on rho_max and on the leftmost start sit a
    drawn distance (down to 4e-4) inside s's values, so whether a rounding to
    0, 1, 2 or 3 decimals keeps the predicate depends on the decimals.
    """
    robots = draw(st.lists(st.integers(0, s.n_robots - 1), unique=True, max_size=2))
    obstacles = draw(
        st.lists(
            st.integers(0, max(s.world.n_obstacles - 1, 0)), unique=True, max_size=2
        )
        if s.world.n_obstacles
        else st.just([])
    )
    n_link = draw(st.integers(0, min(2, len(s.links))))
    gap = st.sampled_from([4e-4, 4e-3, 4e-2, 0.4, 100.0])
    rho_at_least = s.rho_max - draw(gap)
    x_below = float(s.starts[:, 0].min()) + draw(gap)
    P = s.starts[robots]
    C = s.world.centers[obstacles] if obstacles else np.zeros((0, 2))

    def pred(t: Scenario) -> bool:
        near_r = all(np.min(np.hypot(*(t.starts - p).T)) < 0.3 for p in P)
        near_o = all(
            t.world.n_obstacles and np.min(np.hypot(*(t.world.centers - c).T)) < 0.3
            for c in C
        )
        return bool(
            near_r
            and near_o
            and len(t.links) >= n_link
            and t.rho_max >= rho_at_least
            and np.any(t.starts[:, 0] < x_below)
        )

    return pred


@settings(max_examples=12, deadline=None)
@given(st.sampled_from(["tiny", "paper-small"]), st.integers(0, 10**6), st.data())
def test_shrink_gives_a_one_minimal_scenario(family, index, data):
    s = jittered(sample_scenario(family, 0, index), index)
    if s is None:
        return
    pred = data.draw(planted(s))
    assert pred(s)
    r = shrink(s, pred)
    m = r.scenario
    assert pred(m)
    assert m.n_robots <= s.n_robots and len(m.links) <= len(s.links)
    assert m.world.n_obstacles <= s.world.n_obstacles
    assert r.calls <= 2000 and len(r.steps) >= 1
    assert_one_minimal(m, pred)


@settings(max_examples=8, deadline=None)
@given(st.integers(0, 10**6), st.integers(1, 30))
def test_shrink_respects_the_call_budget(index, budget):
    s = sample_scenario("paper-small", 0, index)
    calls = []

    def pred(t):
        calls.append(1)
        return t.world.n_obstacles >= 1

    r = shrink(s, pred, max_calls=budget)
    assert r.calls <= budget and len(calls) == r.calls
    assert pred(r.scenario)  # the best so far still has the failure
    assert r.scenario.world.n_obstacles <= s.world.n_obstacles
