"""Margin bands: problems that start or end where margin mode cannot go.

Margin mode keeps a link's distance from growing once it is within
``range_margin`` of ``rho_max`` (and its clearance from shrinking within
``los_margin``), so a link of G* that must *end* deeper in that band cannot
be reached.  Such failures are margin mode's own, not counterexamples to the
conjecture; the families never draw them.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from analysis import (
    Control,
    Scenario,
    feasibility_report,
    margin_band_links,
    sample_scenario,
    simulate,
)
from topo import Disk, SphereWorld, comm_graph


def _pair(d_start: float, d_goal: float, rho: float = 2.5) -> Scenario:
    """Two robots, one link, no obstacle; the link is d_start / d_goal long."""
    w = SphereWorld(Disk([0, 0], 14.0))
    starts = [[-7.0, -3.0], [-7.0, -3.0 - d_start]]
    goals = [[7.0, 6.0], [7.0 - d_goal, 6.0]]
    return Scenario(w, starts, goals, [(0, 1)], rho, Control(max_time=60.0))


def test_in_band_pair_stalls_but_is_no_counterexample():
    s = _pair(2.47, 2.47)  # band starts at 2.4
    band = margin_band_links(s)
    assert {(b["at"], b["reason"]) for b in band} == {
        ("start", "range"),
        ("goal", "range"),
    }
    res = simulate(s)
    assert res.outcome != "success"  # margin mode cannot turn the pair round
    rep = feasibility_report(s, simulate=True)
    assert rep.verdict == "covered"
    assert rep.counterexample is False
    assert rep.simulation["margin_band_links"] == band
    assert "margin band" in rep.simulation["note"]


def test_out_of_band_pair_has_no_band_links_and_succeeds():
    s = _pair(2.2, 2.2)
    assert margin_band_links(s) == []
    assert simulate(s).outcome == "success"


def test_line_of_sight_band():
    w = SphereWorld(Disk([0, 0], 10.0), [Disk([0, 0], 1.0)])
    # the start link passes 0.02 above the obstacle (los_margin 0.05)
    s = Scenario(w, [[-1, 1.02], [1, 1.02]], [[-1, 5], [1, 5]], [(0, 1)], 3.0)
    (b,) = margin_band_links(s)
    assert b["link"] == [0, 1] and b["at"] == "start"
    assert b["reason"] == "line of sight"
    assert b["value"] == pytest.approx(0.02)


@settings(max_examples=12)
@given(
    family=st.sampled_from(["tiny", "paper-small"]),
    index=st.integers(0, 10_000),
)
def test_families_draw_no_band_links(family, index):
    s = sample_scenario(family, 11, index)
    assert margin_band_links(s) == []
    c = s.control
    for pos in (s.starts, s.goals):  # the oracle: comm_graph's own edge data
        g = comm_graph(s.world, np.asarray(pos), s.rho_max)
        for i, j in s.links:
            assert g.edges[i, j]["distance"] <= s.rho_max - c.range_margin
            assert g.edges[i, j]["clearance"] >= c.los_margin
