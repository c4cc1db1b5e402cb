"""CLI ``swarmlink cycles``: homotopy of G*'s cycles, against topo.check_cycles."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from analysis import Scenario, load_scenario, save_scenario
from analysis.cli import cycles_summary, main
from topo import Disk, SphereWorld, Word, check_cycles, crossing_word

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
WORLD = SphereWorld(Disk([0, 0], 10), [Disk([0, 0], 1), Disk([5, 5], 1)])
# A triangle around obstacle 0 at the start, clear of every obstacle at the goal.
RING = [[-3, -3], [3, -3], [0, 3]]
SIDE = [[-7, 2], [-4, 2], [-5.5, 5]]
TRIANGLE = [(0, 1), (1, 2), (0, 2)]
CYCLE_KEYS = [
    "component",
    "conjugate",
    "edge",
    "index",
    "robots",
    "trivial_goal",
    "trivial_start",
    "word_goal",
    "word_goal_text",
    "word_start",
    "word_start_text",
]
COMPONENT_KEYS = [
    "conjugator",
    "cycles",
    "index",
    "necessary",
    "robots",
    "root",
    "witness",
    "witness_kind",
]


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def _save(tmp_path, scenario) -> Path:
    path = tmp_path / "s.json"
    save_scenario(scenario, path)
    return path


def test_fig2_triangle_is_reported_infeasible_with_the_cycle_as_witness(tmp_path):
    s = Scenario(WORLD, RING, SIDE, TRIANGLE, 7.0)
    r = run("cycles", _save(tmp_path, s), "--json")
    assert r.exit_code == 0, r.output
    out = json.loads(r.stdout)
    assert out["checked"] and not out["necessary"] and not out["all_cycles_trivial"]
    assert out["witness"] == {"component": 0, "cycles": [0], "kind": "single"}
    # the start word is the crossing word of the triangle loop itself (a conjugate
    # of x1 or its inverse, depending on orientation), the goal word is trivial
    loop = [RING[v] for v in out["cycles"][0]["robots"]]
    w = crossing_word(WORLD, loop)
    assert Word(out["cycles"][0]["word_start"]).is_conjugate(w) is not None
    assert abs(w.exponent_sum(1)) == 1 and out["cycles"][0]["word_goal"] == []
    text = run("cycles", _save(tmp_path, s))
    assert text.exit_code == 0
    assert "NOT conjugate" in text.stdout and "FAILS" in text.stdout
    assert "witness: component 0, cycles [0] (single)" in text.stdout


@pytest.mark.parametrize("name", ["fig7.json", "fig8.json"])
def test_examples_pass_with_the_documented_json_keys(name):
    s = load_scenario(EXAMPLES / name)
    r = run("cycles", EXAMPLES / name, "--json")
    assert r.exit_code == 0
    out = json.loads(r.stdout)
    # the documented keys of `swarmlink cycles --json` (they must not change)
    assert sorted(out) == [
        "all_cycles_trivial",
        "checked",
        "components",
        "cycles",
        "message",
        "n_cycles",
        "n_links",
        "n_robots",
        "necessary",
        "witness",
    ]
    assert all(sorted(c) == CYCLE_KEYS for c in out["cycles"])
    assert all(sorted(c) == COMPONENT_KEYS for c in out["components"])
    rep = check_cycles(s.world, s.links, s.starts, s.goals)
    assert out["n_cycles"] == len(rep.cycles) and out["checked"] is True
    assert out["necessary"] and out["all_cycles_trivial"]
    assert out["n_cycles"] == len(s.links) - s.n_robots + 1  # G* connected


def test_tree_graph_passes_trivially(tmp_path):
    s = Scenario(WORLD, RING, SIDE, [(0, 1), (1, 2)], 7.0)
    out = cycles_summary(s)
    assert out["checked"] and out["n_cycles"] == 0 and out["necessary"]
    assert "passes trivially" in out["message"]


def test_link_without_line_of_sight_is_a_finding_not_an_error(tmp_path):
    # robots 0 and 1 see each other through obstacle 0 at the start
    s = Scenario(WORLD, [[-3, 0], [3, 0], [0, 3]], SIDE, TRIANGLE, 7.0)
    r = run("cycles", _save(tmp_path, s))
    assert r.exit_code == 0
    assert "cycles not checked" in r.stdout and "\n" == r.stdout[-1]
    out = cycles_summary(s)
    assert out["checked"] is False and "start" in out["reason"]


def test_bad_input_exits_2_with_one_line(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    r = run("cycles", bad)
    assert r.exit_code == 2
    assert r.stdout == "" and r.stderr.count("\n") == 1
    assert r.stderr.startswith("Error: file: ")
