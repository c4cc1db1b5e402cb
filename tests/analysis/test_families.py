"""Scenario families: determinism, validity of every draw, the k policy, CLI."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

import navfn
from analysis import load_scenario
from analysis.cli import main
from analysis.families import (
    FAMILIES,
    K_GRID,
    Family,
    choose_k,
    get_family,
    sample_scenario,
    scenario_hash,
)
from topo import comm_graph


def assert_valid_draw(s, f: Family) -> None:
    w = s.world
    assert f.n_robots[0] <= s.n_robots <= f.n_robots[1]
    assert f.n_obstacles[0] <= w.n_obstacles <= f.n_obstacles[1]
    for pos in (s.starts, s.goals):
        assert np.all(w.clearance(pos) >= f.min_clearance)
        G = comm_graph(w, pos, s.rho_max)
        for e in s.links:
            assert G.has_edge(*e), (e, pos)
    c, r = w.centers, w.radii
    for i in range(len(r)):
        assert np.hypot(*c[i]) + r[i] <= f.workspace_radius - f.obstacle_gap + 1e-12
        for j in range(i):
            assert np.hypot(*(c[i] - c[j])) - r[i] - r[j] >= f.obstacle_gap - 1e-12
    # G* is connected: a spanning tree plus extra links
    assert len(s.links) >= s.n_robots - 1
    import networkx as nx

    g = nx.Graph(s.links)
    g.add_nodes_from(range(s.n_robots))
    assert nx.is_connected(g)


@settings(max_examples=12)
@given(seed=st.integers(0, 2**32), index=st.integers(0, 10**6))
def test_tiny_draws_are_valid_and_reproducible(seed, index):
    f = get_family("tiny")
    s = sample_scenario(f, seed, index)
    assert_valid_draw(s, f)
    assert s.to_json() == sample_scenario("tiny", seed, index).to_json()


@pytest.mark.parametrize("name", ["paper-small", "paper-large", "gauntlet"])
def test_shipped_families_draw_valid_scenarios(name):
    f = FAMILIES[name]
    for i in range(2):
        assert_valid_draw(sample_scenario(f, 11, i), f)


def test_paper_families_match_the_figures():
    s = sample_scenario("paper-small", 3, 0)
    assert (s.n_robots, len(s.links), s.world.n_obstacles) == (5, 5, 4)
    s = sample_scenario("paper-large", 3, 0)
    assert (s.n_robots, len(s.links)) == (12, 15)


def test_scenario_depends_only_on_seed_and_index():
    a = [scenario_hash(sample_scenario("tiny", 5, i)) for i in range(6)]
    b = [scenario_hash(sample_scenario("tiny", 5, i)) for i in reversed(range(6))]
    assert a == b[::-1]
    assert len(set(a)) == 6
    assert scenario_hash(sample_scenario("tiny", 6, 0)) != a[0]


def test_auto_k_is_the_smallest_valid_grid_value():
    s = sample_scenario("gauntlet", 0, 2)
    ks = choose_k(s.world, s.goals)
    assert ks == s.robot_k.tolist()
    for g, k in zip(s.goals, ks, strict=True):
        i = K_GRID.index(k)
        ok = navfn.validity(navfn.NavigationFunction(s.world, g, k)).valid
        assert ok or k == K_GRID[-1]
        for smaller in K_GRID[:i]:
            assert not navfn.validity(
                navfn.NavigationFunction(s.world, g, smaller)
            ).valid


def test_fixed_k_policy():
    s = get_family("tiny").with_k(6).sample(0, 1)
    assert s.robot_k.tolist() == [6.0] * s.n_robots
    with pytest.raises(ValueError, match="k_policy"):
        get_family("tiny").with_k(-1)


def test_unknown_family():
    with pytest.raises(ValueError, match="unknown family 'nope'"):
        get_family("nope")


def test_cli_sample_writes_byte_identical_files(tmp_path):
    paths = [tmp_path / "a.json", tmp_path / "b.json"]
    for p in paths:
        r = CliRunner().invoke(
            main,
            [
                "study",
                "sample",
                "--family",
                "tiny",
                "--seed",
                "4",
                "--index",
                "9",
                "-o",
                str(p),
            ],
        )
        assert r.exit_code == 0, r.output
    assert paths[0].read_bytes() == paths[1].read_bytes()
    assert load_scenario(paths[0]) == sample_scenario("tiny", 4, 9)
    r = CliRunner().invoke(
        main,
        [
            "study",
            "sample",
            "--family",
            "zzz",
            "--seed",
            "4",
            "--index",
            "9",
            "-o",
            str(paths[0]),
        ],
    )
    assert r.exit_code == 2
    assert r.stderr.count("\n") == 1 and "unknown family 'zzz'" in r.stderr
