"""The simulator's fast paths compute exactly what the literal forms compute.

Each per-tick shortcut (issue 9, benchmark) is checked bit for bit against
the straightforward computation it replaces: the cone's angular part in
Python floats, the composition with each cone computed once, the stacks of
constraint rows, the LOS pairs without the ``near_pairs`` prefilter and the
per-link infeasibility reusing the composition's verdict.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import analysis.direction as D
from analysis import load_scenario
from analysis._sim import controller as ctl_mod
from analysis._sim.controller import Controller
from analysis.potentials import _los_pairs_disks, los_constraint_pairs
from topo import Disk, SphereWorld

ROOT = Path(__file__).resolve().parents[2]

# angles with exact ties, both zeros, +-pi and near-pi gaps
_ANGLES = st.one_of(
    st.sampled_from(
        [0.0, -0.0, np.pi, -np.pi, np.pi / 2, -np.pi / 2, 1e-13, np.pi - 1e-13]
    ),
    st.integers(-4, 4).map(lambda k: k * np.pi / 4),
    st.floats(-np.pi, np.pi),
)


def _same(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


@settings(max_examples=200)
@given(
    st.integers(1, 6).flatmap(
        lambda n: st.integers(1, 6).flatmap(
            lambda p: st.tuples(
                st.lists(_ANGLES, min_size=n * p, max_size=n * p),
                st.lists(st.booleans(), min_size=n * p, max_size=n * p),
                st.just((n, p)),
            )
        )
    ),
    st.booleans(),
)
def test_cone_core_small_equals_the_numpy_form(data, line):
    angles, valid, shape = data
    ang = np.array(angles, float).reshape(shape)
    ok = np.array(valid, bool).reshape(shape)
    small = D._cone_core_small(ang, ok, line)
    saved, D._SMALL = D._SMALL, -1
    try:
        ref = D._cone_core(ang, ok, line)
    finally:
        D._SMALL = saved
    for x, y in zip(small, ref, strict=True):
        assert (x is None and y is None) or _same(x, y)


def _literal_compose(g, C, mask, N, nmask, alpha, method):
    """compose_directions as first written: one cone per stage."""
    n = len(g)
    Ug, vg = g[:, None, :], D._nonzero(g[:, None, :], np.ones((n, 1), bool))
    Uc, vc = C, D._nonzero(C, mask)
    U1, v1 = np.concatenate([Ug, Uc], axis=1), np.concatenate([vg, vc], axis=1)
    goal_ok = D._cone(U1, v1).feasible
    out = np.zeros((n, 2))
    ok = np.flatnonzero(goal_ok)
    if ok.size:
        out[ok] = D._directions(U1[ok], v1[ok], alpha, method)
    drop = np.flatnonzero(~goal_ok)
    stopped = np.zeros(n, bool)
    if drop.size:
        Un, vn = N[drop], D._nonzero(N[drop], nmask[drop])
        U2 = np.concatenate([Uc[drop], Un], axis=1)
        v2 = np.concatenate([vc[drop], vn], axis=1)
        if method == "paper":
            u2 = D._paper(U2, v2, alpha)
        else:
            u2 = D._goal_closest(
                np.concatenate([Ug[drop], U2], axis=1),
                np.concatenate([vg[drop], v2], axis=1),
            )
        bad = np.isnan(u2[:, 0])
        u2[bad] = 0.0
        out[drop] = u2 + 0.0
        stopped[drop] = bad
    return out, ~goal_ok, stopped


def _vectors(rng, shape):
    kind = rng.integers(0, 4)
    V = rng.normal(size=shape + (2,))
    if kind == 1:  # few directions, several lengths: parallel and tied angles
        a = rng.integers(0, 8, size=shape) * np.pi / 4
        r = rng.choice([1.0, 2.0, 1e-300, 1e300], size=shape)
        V = np.stack([np.cos(a), np.sin(a)], -1) * r[..., None]
    elif kind == 2:
        V[rng.random(shape) < 0.3] = 0.0
    elif kind == 3:
        V = np.round(V)
    return V


@pytest.mark.parametrize("seed", range(4))
def test_compose_equals_the_literal_form(seed):
    rng = np.random.default_rng(seed)
    for _ in range(400):
        n, P, Q = (int(x) for x in rng.integers([1, 0, 0], [24, 6, 4]))
        g = _vectors(rng, (n,))
        C, mask = _vectors(rng, (n, P)), rng.random((n, P)) < 0.7
        N, nmask = _vectors(rng, (n, Q)), rng.random((n, Q)) < 0.6
        method = ("paper", "goal_closest")[int(rng.integers(0, 2))]
        alpha = float(rng.choice([0.0, 0.5, 1.0, rng.random()]))
        ref = _literal_compose(g, C, mask, N, nmask, alpha, method)
        new = D.compose_directions(
            g,
            C,
            mask,
            alpha=alpha,
            method=method,
            obstacle_normals=N,
            obstacle_mask=nmask,
        )
        fast = D._compose(g, C, mask, N, nmask, alpha, method)
        for x, y, z in zip(ref, new, fast, strict=True):
            assert _same(x, y) and _same(x, z)


def test_compose_ignores_non_finite_masked_out_vectors():
    g = np.array([[1.0, 0.0], [0.0, 1.0]])
    C = np.array([[[0.0, 1.0], [np.inf, 0.0]], [[1.0, 0.0], [np.nan, 1.0]]])
    mask = np.array([[True, False], [True, False]])
    with np.errstate(all="raise"):
        U, dg, st_ = D.compose_directions(g, C, mask, method="goal_closest")
    ref = D.compose_directions(g, C[:, :1], mask[:, :1], method="goal_closest")
    assert _same(U, ref[0]) and not dg.any() and not st_.any()


def test_busy_stack_python_and_numpy_paths_agree(monkeypatch):
    s = load_scenario(ROOT / "examples" / "fig8.json")
    c = Controller(s)
    rng = np.random.default_rng(3)
    L = len(c.links)
    for _ in range(50):
        link = np.sort(rng.choice(L, size=int(rng.integers(1, 2 * L)), replace=True))
        vi, vj = rng.normal(size=(len(link), 2)), rng.normal(size=(len(link), 2))
        busy, C, M = c._busy_stack(link, vi, vj)
        monkeypatch.setattr(ctl_mod, "_SMALL_STACK", -1)
        busy2, C2, M2 = c._busy_stack(link, vi, vj)
        monkeypatch.undo()
        Cf, Mf = c._stack(link, vi, vj)
        ref = Mf.any(axis=1).nonzero()[0]
        assert _same(busy, ref) and _same(busy2, ref)
        assert _same(C, Cf[ref]) and _same(M, Mf[ref])
        assert _same(C2, Cf[ref]) and _same(M2, Mf[ref])


@settings(max_examples=60)
@given(
    st.lists(
        st.tuples(
            st.floats(-6, 6), st.floats(-6, 6), st.floats(-6, 6), st.floats(-6, 6)
        ),
        min_size=1,
        max_size=6,
    ),
    st.sampled_from([0.0, 0.05, 0.3, 1.0]),
)
def test_los_pairs_without_prefilter_equal_the_public_pairs(segs, margin):
    w = SphereWorld(
        Disk([0, 0], 10),
        [Disk([0, 0], 1), Disk([3, 1], 0.5), Disk([-3, -2], 1.2), Disk([1, -4], 0.8)],
    )
    ab = np.array(segs, float)
    a, b = ab[:, :2], ab[:, 2:]
    ref = los_constraint_pairs(w, a, b, margin)
    new = _los_pairs_disks(a, b, w.disk_centers, w.disk_radii, margin)
    for x, y in zip(ref, new, strict=True):
        assert _same(x, y)


@pytest.mark.parametrize("method", ["paper", "goal_closest"])
def test_own_infeasible_shortcut_equals_the_full_test(method):
    s = load_scenario(ROOT / "examples" / "fig7.json")
    from analysis._sim.loop import run

    r = run(s, method=method, max_steps=2400)
    c = Controller(s, method=method)
    rng = np.random.default_rng(0)
    checked = 0
    for P in r.positions[::8]:
        c.step(P, s.control.dt)
        for sel in (c.dropped_goal, rng.random(c.n) < 0.5, np.ones(c.n, bool)):
            fast = c.own_infeasible(sel)
            saved, c._goal_dropped = c._goal_dropped, None
            full = c.own_infeasible(sel)
            c._goal_dropped = saved
            assert _same(fast, full)
            checked += int(full.sum())
    assert checked > 0  # some infeasible (link, end) rows were compared


@settings(max_examples=80)
@given(
    st.lists(
        st.tuples(
            *[st.sampled_from([0.0, -0.0, 1.0, -2.5, 3.0]) | st.floats(-5, 5)] * 6
        ),
        min_size=1,
        max_size=8,
    )
)
def test_tracker_distances_equal_the_numpy_form(rows):
    from analysis._sim.geometry import segment_point_distance
    from analysis._sim.loop import _segment_point_distance_small

    x = np.array(rows, float)
    a, b, p = x[:, 0:2], x[:, 2:4], x[:, 4:6]
    assert _same(
        _segment_point_distance_small(a, b, p), segment_point_distance(a, b, p)
    )


@pytest.mark.parametrize("seed", range(3))
def test_step_filter_small_and_numpy_forms_agree(seed):
    from analysis._sim.certify import _filter_of

    rng = np.random.default_rng(seed)
    n, L = 8, 40
    links = rng.integers(0, n, size=(L, 2))
    d = rng.normal(size=(n, 2)) * rng.choice([0.0, 1e-3, 0.1], size=(n, 1))
    step = np.hypot(d[:, 0], d[:, 1])
    dist0 = rng.uniform(0, 3, L)
    clear0 = rng.choice([np.inf, 0.0, 1e-4, 0.05, 2.0], size=L) * rng.random(L)
    small = _filter_of(d, step, links, 3.0, dist0, clear0)
    # the same rows three times: more than 64 links, the numpy form
    big = _filter_of(
        d, step, np.tile(links, (3, 1)), 3.0, np.tile(dist0, 3), np.tile(clear0, 3)
    )
    assert small.dtype == bool and _same(np.tile(small, 3), big)
    assert small.any() and not small.all()
