"""Exact binomial bounds against scipy; the shrinker on planted failures."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.stats import binomtest

from analysis._study.shrink import _numbers, _simpler
from analysis.families import sample_scenario
from analysis.study import clopper_pearson, rate_summary, shrink, zero_failure_upper


@settings(max_examples=60)
@given(n=st.integers(1, 5000), data=st.data())
def test_clopper_pearson_matches_scipy_binomtest(n, data):
    k = data.draw(st.integers(0, n))
    ref = binomtest(k, n).proportion_ci(confidence_level=0.99, method="exact")
    lo, hi = clopper_pearson(k, n)
    # binomtest root-finds to ~2e-8 relative (k=1, n=85: 1.0e-9 off the
    # closed form, which clopper_pearson matches); the tight check is
    # test_study_oracle's mpmath tail equations
    assert lo == pytest.approx(ref.low, rel=1e-7, abs=1e-15)
    assert hi == pytest.approx(ref.high, rel=1e-7, abs=1e-15)
    assert 0 <= lo <= k / n <= hi <= 1


@pytest.mark.parametrize("n", [1, 10, 100, 1000, 10**5])
def test_zero_failure_bound(n):
    u = zero_failure_upper(n)
    assert u == pytest.approx(1 - 0.01 ** (1 / n))
    # one-sided 99% exact bound: P(0 failures | p = u) = 0.01
    assert (1 - u) ** n == pytest.approx(0.01)
    # it is the upper end of the two-sided 98% interval, below the 99% one
    assert u < clopper_pearson(0, n)[1]
    if n >= 100:
        assert u == pytest.approx(math.log(100) / n, rel=0.03)


def test_rate_summary():
    r = rate_summary(3, 50)
    assert r["rate"] == 0.06 and r["upper_one_sided"] is None
    assert r["ci"] == list(clopper_pearson(3, 50))
    assert rate_summary(0, 0)["ci"] is None
    with pytest.raises(ValueError):
        clopper_pearson(3, 2)


def near_big_obstacle(s) -> bool:
    """Planted failure: a link whose start segment passes within 1.5 of an
    obstacle of radius >= 0.8 (needs >= 2 robots, >= 1 link, >= 1 obstacle)."""
    w = s.world
    for i, j in s.links:
        a, b = s.starts[i], s.starts[j]
        for c, r in zip(w.centers, w.radii, strict=True):
            if r < 0.8:
                continue
            t = np.clip(np.dot(c - a, b - a) / np.dot(b - a, b - a), 0, 1)
            if np.hypot(*(a + t * (b - a) - c)) - r < 1.5:
                return True
    return False


def assert_one_minimal(s, pred) -> None:
    from analysis._study.shrink import remove_link, remove_obstacle, remove_robot

    assert pred(s)
    for fn, count in (
        (remove_robot, s.n_robots),
        (remove_link, len(s.links)),
        (remove_obstacle, s.world.n_obstacles),
    ):
        for k in range(count):
            t = fn(s, k)
            assert t is None or not pred(t)
    for _name, x, rebuild in _numbers(s):
        for y in _simpler(x):
            t = rebuild(y)
            assert t is None or not pred(t)


def test_shrinker_reaches_the_known_minimum():
    s = next(
        t
        for i in range(50)
        if near_big_obstacle(t := sample_scenario("paper-large", 2, i))
    )
    assert s.n_robots == 12
    r = shrink(s, near_big_obstacle)
    m = r.scenario
    assert (m.n_robots, len(m.links), m.world.n_obstacles) == (2, 1, 1)
    assert_one_minimal(m, near_big_obstacle)
    # the coordinates got simpler: most are integers now
    nums = [x for _n, x, _r in _numbers(m)]
    assert sum(float(x).is_integer() for x in nums) >= len(nums) // 2
    assert r.steps and r.calls < 2000


@settings(max_examples=8)
@given(index=st.integers(0, 10**6))
def test_shrink_keeps_the_predicate_and_never_grows(index):
    s = sample_scenario("tiny", 0, index)

    def pred(t):
        return t.world.n_obstacles >= 1 and len(t.links) >= 1

    r = shrink(s, pred)
    m = r.scenario
    assert pred(m)
    assert (m.n_robots, len(m.links), m.world.n_obstacles) == (2, 1, 1)
    assert_one_minimal(m, pred)


def test_shrink_refuses_a_scenario_without_the_failure():
    with pytest.raises(ValueError, match="does not satisfy"):
        shrink(sample_scenario("tiny", 0, 0), lambda t: False)
