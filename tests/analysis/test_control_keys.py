"""The simulator's control keys: defaults, validation, write-only-non-default."""

from __future__ import annotations

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from analysis import Control, Scenario, loads_scenario
from topo import Disk, ScenarioError, SphereWorld

NEW = {
    "mode": "margin",
    "method": "paper",
    "coupling": "cooperative",
    "goal_tolerance": 0.05,
    "stall_window": 20.0,
}
OLD = ("k", "alpha", "range_margin", "los_margin", "dt", "max_speed", "max_time")


def scenario(control: Control) -> Scenario:
    w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    return Scenario(w, [[-6, 0], [-6, 2]], [[6, 1], [6, 3]], [(0, 1)], 3.0, control)


def test_defaults():
    c = Control()
    assert {k: getattr(c, k) for k in NEW} == NEW


def test_default_keys_are_not_written():
    d = scenario(Control()).to_dict()
    assert tuple(d["control"]) == OLD
    assert d["schema"] == "swarmlink.scenario/1"


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("mode", "paper"),
        ("method", "goal_closest"),
        ("coupling", "one_sided"),
        ("goal_tolerance", 0.2),
        ("stall_window", 5.0),
    ],
)
def test_non_default_key_round_trip(key, value):
    s = scenario(Control(**{key: value}))
    d = s.to_dict()
    assert d["control"][key] == value
    assert set(d["control"]) == {*OLD, key}
    t = loads_scenario(json.dumps(d))
    assert t == s and getattr(t.control, key) == value


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("mode", "fast", "control.mode: must be one of margin, paper, got 'fast'"),
        ("mode", 1, "control.mode: expected a string, got integer"),
        (
            "method",
            "lp",
            "control.method: must be one of paper, goal_closest, got 'lp'",
        ),
        (
            "coupling",
            None,
            "control.coupling: expected a string, got null",
        ),
        ("goal_tolerance", 0, "control.goal_tolerance: must be positive, got 0.0"),
        (
            "goal_tolerance",
            "x",
            "control.goal_tolerance: expected a number, got string",
        ),
        ("stall_window", -1, "control.stall_window: must be positive, got -1.0"),
    ],
)
def test_rejections(key, value, message):
    d = scenario(Control()).to_dict()
    d["control"][key] = value
    with pytest.raises(ScenarioError) as exc:
        loads_scenario(json.dumps(d))
    assert str(exc.value) == message


def test_direct_construction_is_checked():
    with pytest.raises(ScenarioError, match="control.coupling"):
        Control(coupling="both")


@settings(max_examples=30)
@given(
    st.sampled_from(["margin", "paper"]),
    st.sampled_from(["paper", "goal_closest"]),
    st.sampled_from(["cooperative", "one_sided"]),
    st.floats(1e-6, 10),
    st.floats(1e-3, 1e3),
)
def test_round_trip_property(mode, method, coupling, tol, window):
    c = Control(
        mode=mode,
        method=method,
        coupling=coupling,
        goal_tolerance=tol,
        stall_window=window,
    )
    s = scenario(c)
    d = s.to_dict()
    assert Scenario.from_dict(d) == s
    for k, default in NEW.items():
        assert (k in d["control"]) == (getattr(c, k) != default)
