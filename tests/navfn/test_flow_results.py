"""trace_flows / trace_separatrices: results that say how each curve ended."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from navfn import (
    FlowResult,
    FlowStatus,
    NavigationFunction,
    NavigationFunctions,
    critical_points,
    flow_path,
    flow_paths,
    separatrices,
    separatrices_many,
    stable_manifold,
    trace_flows,
    trace_separatrices,
)
from navfn.flow import END_REASONS
from topo import Disk, PathError, SphereWorld

from ..strategies import free_points, sphere_worlds

W = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1), Disk([-2, 4], 1)])


def test_status_enum_is_exactly_the_end_reasons():
    assert sorted(s.value for s in FlowStatus) == sorted(END_REASONS.values())
    assert all(FlowStatus.from_code(c).value == r for c, r in END_REASONS.items())


def test_trace_flows_status_and_paths():
    nf = NavigationFunction(W, [-5, -3], k=4)
    sad = [c.position for c in critical_points(nf) if c.kind == "saddle"]
    starts = np.array([[6, 0.5], [0, -5], nf.goal, sad[0]])
    res = trace_flows(nf, starts)
    assert [r.status for r in res] == [
        FlowStatus.GOAL,
        FlowStatus.GOAL,
        FlowStatus.GOAL,
        FlowStatus.SADDLE,
    ]
    assert res[0].path[-1].tolist() == nf.goal.tolist()
    assert len(res[2].path) == 1 and res[3].end.tolist() == pytest.approx(sad[0])
    for r, p in zip(res, flow_paths(nf, starts), strict=True):
        assert np.array_equal(r.path, p)
    single = flow_path(nf, starts[1])  # alone in the batch: same to rounding
    assert np.allclose(single[-1], res[1].path[-1], atol=1e-9)
    d = json.loads(json.dumps(res[0].to_dict()))
    assert d["status"] == "goal" and d["message"] and len(d["path"]) == len(res[0].path)


def test_spurious_minimum_is_reported():
    # small k: a spurious minimum behind the obstacle (k_bound > 1 here)
    w = SphereWorld(Disk([0, 0], 10), [Disk([1, 0.5], 4), Disk([-6, -4], 1.2)])
    nf = NavigationFunction(w, [-4.8, 0.3], k=1.0)
    mins = [c for c in critical_points(nf) if c.kind == "minimum" and not c.is_goal]
    assert mins, "this world has a spurious minimum at k = 1"
    r = trace_flows(nf, [mins[0].position + [0.05, 0.02]])[0]
    assert r.status is FlowStatus.MINIMUM
    assert np.hypot(*(r.end - mins[0].position)) < 1e-8


def test_budget_and_failed_are_distinct_from_the_goal():
    nf = NavigationFunction(W, [-5, -3], k=4)
    from navfn._kernels import geometry
    from navfn._tracer import trace

    geo = geometry(nf.world)
    start, goal, k = np.array([[6.0, 0.5]]), nf.goal[None], np.array([nf.k])
    _, code = trace(geo, start, goal, k, False, 1e-8, t_max=1.0)
    assert FlowStatus.from_code(code[0]) is FlowStatus.BUDGET


@settings(max_examples=10)
@given(st.data(), sphere_worlds(max_obstacles=4), st.sampled_from([2.0, 8.0, 50.0]))
def test_batched_functions_match_lists(data, w, k):
    g = data.draw(free_points(w, 3, margin=0.05))
    s = data.draw(free_points(w, 3, margin=0.02))
    F = NavigationFunctions(w, g, k)
    a = trace_flows(F, s)
    b = trace_flows(list(F), s)
    for x, y in zip(a, b, strict=True):
        assert x.status is y.status and np.array_equal(x.path, y.path)
        if x.status is FlowStatus.GOAL:
            assert x.end.tolist() in g.tolist()


def test_separatrix_branches_end_on_boundaries():
    nfs = [NavigationFunction(W, g, 5) for g in ([-5, 0], [0, -5])]
    tr = trace_separatrices(nfs)
    paths = separatrices_many(nfs)
    assert [len(t) for t in tr] == [2, 2]
    for per_t, per_p in zip(tr, paths, strict=True):
        for (s, a, b), (s2, pa, pb) in zip(per_t, per_p, strict=True):
            assert np.array_equal(s.position, s2.position)
            assert a.status is FlowStatus.BOUNDARY and b.status is FlowStatus.BOUNDARY
            assert np.array_equal(a.path, pa) and np.array_equal(b.path, pb)
            assert abs(W.clearance(a.end)) < 1e-9 and abs(W.clearance(b.end)) < 1e-9
    F = NavigationFunctions.from_functions(nfs)
    pf = separatrices_many(F)
    assert all(
        np.array_equal(x[1], y[1])
        for p, q in zip(pf, paths, strict=True)
        for x, y in zip(p, q, strict=True)
    )
    s, a, b = separatrices(nfs[0])[0]
    a2, b2 = stable_manifold(nfs[0], s)
    assert np.array_equal(a, a2) and np.array_equal(b, b2)


def test_bad_starts():
    nf = NavigationFunction(W, [-5, -3], k=4)
    with pytest.raises(PathError, match=r"starts\[1\]"):
        trace_flows(nf, [[0, 0], [3, 0]])
    with pytest.raises(ValueError, match="functions"):
        trace_flows([nf], [[0, 0], [1, 1]])
    assert trace_flows(nf, np.zeros((0, 2))) == []
    assert isinstance(trace_flows(nf, [0.0, 0.0])[0], FlowResult)
