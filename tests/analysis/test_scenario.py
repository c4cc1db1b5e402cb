"""Scenario files: one test per rejection, round trips, atomic save, examples."""

from __future__ import annotations

import ast
import copy
import json
import math
import os
import stat
import tempfile
import tomllib
from fractions import Fraction
from pathlib import Path
from types import SimpleNamespace

import networkx as nx
import numpy as np
import pytest
import shapely
from hypothesis import assume, given
from hypothesis import strategies as st

import analysis._validate as v
from analysis import (
    SCHEMA,
    Control,
    Scenario,
    load_scenario,
    loads_scenario,
    save_scenario,
)
from topo import (
    Disk,
    Polygon,
    ScenarioError,
    SphereWorld,
    World,
    comm_graph,
    line_of_sight,
)

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

BASE = {
    "schema": "swarmlink.scenario/1",
    "world": {
        "boundary": {"center": [0, 0], "radius": 10},
        "obstacles": [
            {"center": [3, 0], "radius": 1},
            {"polygon": [[-2, -2], [-1, -2], [-1, -1]]},
        ],
    },
    "robots": [
        {"start": [-6, 0], "goal": [6, 1]},
        {"start": [-6, 2], "goal": [6, 3], "k": 6},
    ],
    "links": [[0, 1]],
    "rho_max": 3.0,
    "control": {
        "k": 4,
        "alpha": 0.5,
        "range_margin": 0.1,
        "los_margin": 0.05,
        "dt": 0.01,
        "max_speed": 1.0,
        "max_time": 200,
    },
}

ROOT_KEYS = "schema, world, robots, links, rho_max, control"
CONTROL_KEYS = (
    "k, alpha, range_margin, los_margin, dt, max_speed, max_time, "
    "mode, method, coupling, goal_tolerance, stall_window"
)


def _set(d, path, value):
    *head, last = path
    for p in head:
        d = d[p]
    if value is _DELETE:
        del d[last]
    else:
        d[last] = value


_DELETE = object()


def mutated(*edits):
    d = copy.deepcopy(BASE)
    for path, value in edits:
        _set(d, path, value)
    return d


def reject(d) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(d)
    exc = info.value
    msg = str(exc)
    assert "\n" not in msg
    assert msg == f"{exc.field}: {exc.reason}"
    return exc


def test_base_document_loads():
    assert BASE["schema"] == SCHEMA == "swarmlink.scenario/1"
    s = Scenario.from_dict(BASE)
    assert s.n_robots == 2 and s.links == [(0, 1)]
    assert type(s.world) is World  # one obstacle is a polygon
    assert s.robot_k.tolist() == [4.0, 6.0]
    assert s.own_k == (None, 6.0)


# Each case: (edits, expected message).  One group per rejection of issue 2.
R = [
    # missing field
    ([(("rho_max",), _DELETE)], "rho_max: missing"),
    ([(("schema",), _DELETE)], "schema: missing"),
    ([(("world", "boundary", "radius"), _DELETE)], "world.boundary.radius: missing"),
    ([(("world", "obstacles"), _DELETE)], "world.obstacles: missing"),
    ([(("robots", 1, "goal"), _DELETE)], "robots[1].goal: missing"),
    ([(("links",), _DELETE)], "links: missing"),
    # wrong type (bool is not a number)
    ([(("rho_max",), "3")], "rho_max: expected a number, got string"),
    ([(("rho_max",), True)], "rho_max: expected a number, got bool"),
    ([(("robots", 0, "start"), [1, False])], "robots[0].start[1]: expected a number, got bool"),
    ([(("robots", 0, "start"), [1, 2, 3])], "robots[0].start: expected [x, y], got 3 item(s)"),
    ([(("robots", 0, "goal"), "6,1")], "robots[0].goal: expected [x, y], got string"),
    ([(("robots",), {})], "robots: expected an array, got object"),
    ([(("robots", 0), [1, 2])], "robots[0]: expected an object, got array"),
    ([(("world",), [])], "world: expected an object, got array"),
    ([(("links", 0), [0, 1.0])], "links[0][1]: expected an integer, got number"),
    ([(("links", 0), [True, 1])], "links[0][0]: expected an integer, got bool"),
    ([(("links", 0), [0, 1, 1])], "links[0]: expected [i, j], got 3 item(s)"),
    ([(("links",), "0-1")], "links: expected an array, got string"),
    ([(("control", "k"), None)], "control.k: expected a number, got null"),
    ([(("control",), 4)], "control: expected an object, got integer"),
    ([(("robots", 1, "k"), "6")], "robots[1].k: expected a number, got string"),
    ([(("robots", 1, "k"), None)], "robots[1].k: expected a number, got null"),
    ([(("world", "obstacles", 1, "polygon", 2), [-1])], "world.obstacles[1].polygon[2]: expected [x, y], got 1 item(s)"),
    # NaN or infinite
    ([(("rho_max",), math.nan)], "rho_max: must be finite, got nan"),
    ([(("robots", 0, "start"), [math.inf, 0])], "robots[0].start[0]: must be finite, got inf"),
    ([(("world", "boundary", "radius"), -math.inf)], "world.boundary.radius: must be finite, got -inf"),
    ([(("control", "dt"), math.nan)], "control.dt: must be finite, got nan"),
    ([(("world", "obstacles", 1, "polygon", 0), [math.nan, 0])], "world.obstacles[1].polygon[0][0]: must be finite, got nan"),
    ([(("rho_max",), 10**400)], "rho_max: number too large"),
    # negative or zero radius
    ([(("world", "obstacles", 0, "radius"), -1)], "world.obstacles[0].radius: must be positive, got -1.0"),
    ([(("world", "obstacles", 0, "radius"), 0)], "world.obstacles[0].radius: must be positive, got 0.0"),
    ([(("world", "boundary", "radius"), -10)], "world.boundary.radius: must be positive, got -10.0"),
    # obstacle outside or crossing the workspace (tangent from inside too)
    ([(("world", "obstacles", 0, "center"), [20, 0])], "world.obstacles[0]: outside or crossing the workspace boundary"),
    ([(("world", "obstacles", 0, "center"), [9.5, 0])], "world.obstacles[0]: outside or crossing the workspace boundary"),
    ([(("world", "obstacles", 0, "center"), [9, 0])], "world.obstacles[0]: outside or crossing the workspace boundary"),
    ([(("world", "obstacles", 1, "polygon"), [[8, 0], [11, 0], [8, 1]])], "world.obstacles[1]: outside or crossing the workspace boundary"),
    # obstacles overlapping or touching
    ([(("world", "obstacles"), [{"center": [3, 0], "radius": 1}, {"center": [5, 0], "radius": 1}])], "world.obstacles[1]: overlaps or touches obstacle 0"),
    ([(("world", "obstacles"), [{"center": [3, 0], "radius": 1}, {"center": [3.5, 0], "radius": 1}])], "world.obstacles[1]: overlaps or touches obstacle 0"),
    ([(("world", "obstacles"), [{"center": [3, 0], "radius": 1}, {"polygon": [[4, 0], [5, 0], [5, 1]]}])], "world.obstacles[1]: overlaps or touches obstacle 0"),
    ([(("world", "obstacles"), [{"polygon": [[0, 0], [1, 0], [1, 1]]}, {"polygon": [[1, 1], [2, 1], [2, 2]]}])], "world.obstacles[1]: overlaps or touches obstacle 0"),
    # not a simple polygon
    ([(("world", "obstacles", 1, "polygon"), [[0, 0], [1, 1], [1, 0], [0, 1]])], "world.obstacles[1].polygon: not a simple polygon with positive area"),
    ([(("world", "obstacles", 1, "polygon"), [[0, 0], [1, 1]])], "world.obstacles[1].polygon: needs at least 3 vertices, got 2"),
    ([(("world", "obstacles", 1, "polygon"), [[0, 0], [1, 1], [2, 2]])], "world.obstacles[1].polygon: not a simple polygon with positive area"),
    # robot inside an obstacle or on a boundary, or outside the workspace
    ([(("robots", 0, "start"), [3, 0.5])], "robots[0].start: inside obstacle 0"),
    ([(("robots", 0, "start"), [4, 0])], "robots[0].start: on the boundary of obstacle 0"),
    ([(("robots", 1, "goal"), [-1.2, -1.8])], "robots[1].goal: inside obstacle 1"),
    ([(("robots", 1, "goal"), [-1, -1])], "robots[1].goal: on the boundary of obstacle 1"),
    ([(("robots", 1, "goal"), [-1.5, -2])], "robots[1].goal: on the boundary of obstacle 1"),
    ([(("robots", 0, "goal"), [10, 0])], "robots[0].goal: on the workspace boundary"),
    ([(("robots", 0, "goal"), [0, -11])], "robots[0].goal: outside the workspace"),
    # links: unknown robot, self-loop, duplicate (also reversed)
    ([(("links",), [[0, 2]])], "links[0][1]: unknown robot 2 (there are 2 robots)"),
    ([(("links",), [[0, 1], [-1, 0]])], "links[1][0]: unknown robot -1 (there are 2 robots)"),
    ([(("links",), [[1, 1]])], "links[0]: self-loop on robot 1"),
    ([(("links",), [[0, 1], [0, 1]])], "links[1]: duplicate of links[0] [0, 1]"),
    ([(("links",), [[1, 0], [0, 1]])], "links[1]: duplicate of links[0] [0, 1]"),
    # rho_max <= 0
    ([(("rho_max",), 0)], "rho_max: must be positive, got 0.0"),
    ([(("rho_max",), -3)], "rho_max: must be positive, got -3.0"),
    # unknown key anywhere
    ([(("extra",), 1)], f"extra: unknown key (expected one of: {ROOT_KEYS})"),
    ([(("robots", 0, "speed"), 1)], "robots[0].speed: unknown key (expected one of: start, goal, k)"),
    ([(("control", "gamma"), 1)], f"control.gamma: unknown key (expected one of: {CONTROL_KEYS})"),
    ([(("world", "boundary", "centre"), [0, 0])], "world.boundary.centre: unknown key (expected one of: center, radius)"),
    ([(("world", "obstacles", 0, "color"), "red")], "world.obstacles[0].color: unknown key (expected one of: center, radius)"),
    ([(("world", "obstacles", 1, "radius"), 1)], "world.obstacles[1].radius: unknown key (expected one of: polygon)"),
    ([(("world", "walls"), [])], "world.walls: unknown key (expected one of: boundary, obstacles)"),
    ([(("a b",), 1)], f"['a b']: unknown key (expected one of: {ROOT_KEYS})"),
    # schema string wrong or missing type
    ([(("schema",), "swarmlink.scenario/2")], "schema: expected 'swarmlink.scenario/1', got 'swarmlink.scenario/2'"),
    ([(("schema",), 1)], "schema: expected a string, got integer"),
    # control values
    ([(("control", "k"), 0)], "control.k: must be positive, got 0.0"),
    ([(("robots", 1, "k"), -6)], "robots[1].k: must be positive, got -6.0"),
    ([(("control", "dt"), 0)], "control.dt: must be positive, got 0.0"),
    ([(("control", "dt"), 300)], "control.dt: must not exceed max_time (200.0)"),
    ([(("control", "alpha"), 1.5)], "control.alpha: must be in [0, 1], got 1.5"),
    ([(("control", "alpha"), -0.1)], "control.alpha: must be in [0, 1], got -0.1"),
    ([(("control", "max_speed"), 0)], "control.max_speed: must be positive, got 0.0"),
    ([(("control", "max_time"), -1)], "control.max_time: must be positive, got -1.0"),
    ([(("control", "range_margin"), -0.1)], "control.range_margin: must be non-negative, got -0.1"),
    ([(("control", "los_margin"), -1e-9)], "control.los_margin: must be non-negative, got -1e-09"),
    ([(("control", "range_margin"), 3.0)], "control.range_margin: must be less than rho_max (3.0)"),
    # at least one robot
    ([(("robots",), []), (("links",), [])], "robots: needs at least 1 robot, got 0"),
]  # fmt: skip


@pytest.mark.parametrize(("edits", "message"), R, ids=[m for _, m in R])
def test_rejection(edits, message):
    exc = reject(mutated(*edits))
    assert str(exc) == message
    assert message.startswith(exc.field + ": ")


def test_alpha_bounds_are_closed():
    for a in (0, 1):
        s = Scenario.from_dict(mutated((("control", "alpha"), a)))
        assert s.control.alpha == a


def test_root_must_be_object():
    assert str(reject([BASE])) == "(document): expected an object, got array"


def test_boundary_radius_zero_and_obstacle_free_world():
    assert (
        str(reject(mutated((("world", "boundary", "radius"), 0))))
        == "world.boundary.radius: must be positive, got 0.0"
    )
    s = Scenario.from_dict(mutated((("world", "obstacles"), [])))
    assert isinstance(s.world, SphereWorld) and s.world.n_obstacles == 0


def test_control_and_its_keys_are_optional():
    s = Scenario.from_dict(mutated((("control",), _DELETE)))
    assert s.control == Control()
    s = Scenario.from_dict(mutated((("control",), {"alpha": 0.25})))
    assert s.control == Control(alpha=0.25)
    assert s.robot_k.tolist() == [Control().k, 6.0]


def test_links_hold_is_not_a_loading_error():
    # Robots far apart (out of range) and with the disk between them.
    d = mutated(
        (("robots",), [{"start": [-6, 0], "goal": [6, 0]}, {"start": [8, 0], "goal": [-8, 0]}])
    )  # fmt: skip
    s = Scenario.from_dict(d)
    assert not comm_graph(s.world, s.starts, s.rho_max).has_edge(0, 1)


def test_links_are_normalised_in_order():
    d = mutated((("robots",), [{"start": [-6, y], "goal": [6, y]} for y in (0, 2, 4)]))
    d["links"] = [[2, 1], [0, 2], [1, 0]]
    s = Scenario.from_dict(d)
    assert s.links == [(1, 2), (0, 2), (0, 1)]
    assert s.link_array.tolist() == [[1, 2], [0, 2], [0, 1]]


def test_direct_construction_validates():
    w = SphereWorld(Disk([0, 0], 10), [Disk([3, 0], 1)])
    with pytest.raises(ScenarioError, match=r"^robots\[1\]\.goal: inside obstacle 0$"):
        Scenario(w, [[0, 0], [0, 1]], [[0, 5], [3, 0]], [], 2.0)
    with pytest.raises(ScenarioError, match=r"^robots: starts must have shape"):
        Scenario(w, [0, 0], [0, 5], [], 2.0)
    with pytest.raises(
        ScenarioError, match=r"^robots: goals must be an \(n, 2\) array"
    ):
        Scenario(w, [[0, 0]], [[0, 5], [1]], [], 2.0)
    with pytest.raises(ScenarioError, match=r"^robots: 2 starts but 1 goals$"):
        Scenario(w, [[0, 0], [0, 1]], [[0, 5]], [], 2.0)
    with pytest.raises(ScenarioError, match=r"^robots\[0\]\.start: must be finite$"):
        Scenario(w, [[np.nan, 0]], [[0, 5]], [], 2.0)
    with pytest.raises(
        ScenarioError, match=r"^world: expected a topo.World, got dict$"
    ):
        Scenario({}, [[0, 0]], [[0, 5]], [], 2.0)
    with pytest.raises(
        ScenarioError, match=r"^robots: own_k has 2 entries for 1 robots$"
    ):
        Scenario(w, [[0, 0]], [[0, 5]], [], 2.0, own_k=[None, 3])
    s = Scenario(World(Disk([0, 0], 10), [Disk([3, 0], 1)]), [[0, 0]], [[0, 5]], [], 2)
    assert type(s.world) is SphereWorld and s.rho_max == 2.0
    assert not s.starts.flags.writeable and not s.robot_k.flags.writeable
    s2 = Scenario(w, [[0, 0], [0, 1]], [[0, 5], [0, 6]], np.array([[1, 0]]), 2.0)
    assert s2.links == [(0, 1)] and all(type(i) is int for i in s2.links[0])


# --------------------------------------------------------------- files
def write(tmp_path: Path, name: str, text: str | bytes) -> Path:
    p = tmp_path / name
    if isinstance(text, bytes):
        p.write_bytes(text)
    else:
        p.write_text(text, encoding="utf-8")
    return p


def reject_file(path) -> str:
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    msg = str(info.value)
    assert "\n" not in msg and info.value.field == "file"
    return msg


def test_invalid_json(tmp_path):
    msg = reject_file(
        write(tmp_path, "s.json", '{"schema": "swarmlink.scenario/1",\n  oops}')
    )
    assert msg.startswith("file: not valid JSON: ") and msg.endswith(
        "(line 2, column 3)"
    )


def test_invalid_toml(tmp_path):
    msg = reject_file(
        write(tmp_path, "s.toml", 'schema = "swarmlink.scenario/1"\nrho_max = \n')
    )
    assert msg.startswith("file: not valid TOML: ") and "line 2" in msg


def test_json_of_toml_file_is_invalid_toml(tmp_path):
    # Format is decided by suffix: JSON text in a .toml file is bad TOML.
    msg = reject_file(write(tmp_path, "s.toml", json.dumps(BASE)))
    assert msg.startswith("file: not valid TOML: ")


def test_unknown_suffix_is_read_as_json(tmp_path):
    p = write(tmp_path, "s.scenario", json.dumps(BASE))
    assert load_scenario(p) == Scenario.from_dict(BASE)
    msg = reject_file(write(tmp_path, "t.txt", "schema = 1"))
    assert msg.startswith("file: not valid JSON: ")


def test_json_nan_literal_is_rejected_with_field(tmp_path):
    text = json.dumps(mutated((("rho_max",), math.nan)))
    assert "NaN" in text
    with pytest.raises(ScenarioError, match=r"^rho_max: must be finite, got nan$"):
        load_scenario(write(tmp_path, "s.json", text))


def test_toml_inf_is_rejected_with_field():
    text = _toml_base().replace("rho_max = 3.0", "rho_max = inf")
    with pytest.raises(ScenarioError, match=r"^rho_max: must be finite, got inf$"):
        loads_scenario(text, "toml")


@pytest.mark.parametrize("fmt", ["json", "toml"])
def test_overlong_integer_literal_is_invalid_file(fmt):
    text = ("rho_max = " if fmt == "toml" else "") + "1" * 5000
    with pytest.raises(ScenarioError) as info:
        loads_scenario(text, fmt)
    assert str(info.value) == (
        f"file: not valid {fmt.upper()}: Exceeds the limit (4300 digits) "
        "for integer string conversion: value has 5000 digits"
    )


def test_toml_datetime_is_a_wrong_type():
    text = _toml_base().replace("rho_max = 3.0", "rho_max = 1979-05-27T07:32:00Z")
    with pytest.raises(
        ScenarioError, match=r"^rho_max: expected a number, got datetime$"
    ):
        loads_scenario(text, "toml")


def test_duplicate_json_key_is_rejected():
    text = json.dumps(BASE)[:-1] + ', "rho_max": 2.0}'
    with pytest.raises(ScenarioError, match=r"^rho_max: duplicate key$"):
        loads_scenario(text)
    text = json.dumps(BASE).replace('"k": 6', '"k": 6, "k": 7')
    with pytest.raises(ScenarioError, match=r"^robots\[1\]\.k: duplicate key$"):
        loads_scenario(text)


def test_file_larger_than_32_mib_rejected_before_reading(tmp_path, monkeypatch):
    p = tmp_path / "big.json"
    with open(p, "wb") as fh:
        fh.truncate(v.MAX_BYTES + 1)  # sparse: cheap to create

    def no_open(*a, **k):  # the size check must come first
        raise AssertionError("file was opened")

    monkeypatch.setattr(v, "open", no_open, raising=False)
    assert reject_file(p) == f"file: larger than 32 MiB ({v.MAX_BYTES + 1} bytes)"


def test_file_of_exactly_32_mib_is_read(tmp_path):
    p = write(tmp_path, "big.json", b" " * (v.MAX_BYTES - 2) + b"[]")
    assert p.stat().st_size == v.MAX_BYTES
    with pytest.raises(
        ScenarioError, match=r"^\(document\): expected an object, got array$"
    ):
        load_scenario(p)


def test_file_growing_past_the_stat_size_is_cut(tmp_path, monkeypatch):
    p = write(tmp_path, "g.json", json.dumps(BASE))
    real = os.stat(p)
    # A file that reports a small size (e.g. /proc files, or one still being
    # written) is still read at most ``limit + 1`` bytes and then refused.
    monkeypatch.setattr(
        v.os, "stat", lambda path: SimpleNamespace(st_mode=real.st_mode, st_size=0)
    )
    with pytest.raises(ScenarioError, match=r"^file: larger than 10 bytes$"):
        v.read_limited(p, limit=10)
    assert v.read_limited(p, limit=real.st_size) == p.read_text()


@pytest.mark.parametrize("depth", [33, 40, 100_000])
def test_json_nesting_too_deep(tmp_path, depth):
    inner = "[" * depth + "]" * depth
    text = json.dumps(BASE).replace('"links": [[0, 1]]', f'"links": {inner}')
    assert (
        reject_file(write(tmp_path, "d.json", text))
        == "file: nested deeper than 32 levels"
    )


def test_json_nesting_at_the_limit_is_parsed():
    # The document is level 1, "links" level 2: 31 brackets reach level 32.
    inner = "[" * 31 + "]" * 31
    text = json.dumps(BASE).replace('"links": [[0, 1]]', f'"links": {inner}')
    with pytest.raises(ScenarioError) as info:
        loads_scenario(text)
    assert str(info.value) == "links[0]: expected [i, j], got 1 item(s)"


def test_brackets_inside_json_strings_are_not_nesting():
    text = json.dumps(mutated((("schema",), "[" * 50)))
    with pytest.raises(
        ScenarioError, match=r"^schema: expected 'swarmlink.scenario/1'"
    ):
        loads_scenario(text)


def test_json_recursion_error_is_reported_as_nesting(monkeypatch):
    monkeypatch.setattr(v, "_json_bracket_depth", lambda text: 0)  # skip pre-scan
    text = "[" * 1_000_000 + "]" * 1_000_000
    with pytest.raises(ScenarioError, match=r"^file: nested deeper than 32 levels$"):
        loads_scenario(text)


def _toml_base() -> str:
    return (EXAMPLES / "fig7.toml").read_text(encoding="utf-8")


def test_toml_nesting_too_deep_recursion():
    text = _toml_base() + "\n[extra]\nx = " + "[" * 100_000 + "]" * 100_000 + "\n"
    with pytest.raises(ScenarioError, match=r"^file: nested deeper than 32 levels$"):
        loads_scenario(text, "toml")


def test_toml_nesting_too_deep_after_parse():
    base = _toml_base()
    line = next(ln for ln in base.splitlines() if ln.startswith("links = "))
    text = base.replace(line, "links = " + "[" * 40 + "]" * 40)
    with pytest.raises(ScenarioError) as info:
        loads_scenario(text, "toml")
    # The document is level 1, "links" level 2, so level 33 is links[0]*31.
    assert str(info.value) == "links" + "[0]" * 31 + ": nested deeper than 32 levels"


def test_check_depth_is_iterative_on_huge_depth():
    doc: list = []
    node = doc
    for _ in range(100_000):  # far beyond the recursion limit
        node.append([])
        node = node[0]
    with pytest.raises(
        ScenarioError, match=r"^(\[0\]){32}: nested deeper than 32 levels$"
    ):
        v.check_depth(doc)
    v.check_depth([[[]]], limit=3)  # exactly at the limit: fine
    with pytest.raises(ScenarioError):
        v.check_depth([[[]]], limit=2)


def test_missing_file_directory_and_bad_utf8(tmp_path):
    p = tmp_path / "nope.json"
    assert reject_file(p) == f"file: cannot read {str(p)!r}: No such file or directory"
    assert reject_file(tmp_path) == f"file: {str(tmp_path)!r} is a directory"
    assert (
        reject_file(write(tmp_path, "b.json", b"\xff{}"))
        == "file: not valid UTF-8 (byte 0)"
    )


def test_unreadable_file(tmp_path, monkeypatch):
    p = write(tmp_path, "s.json", json.dumps(BASE))

    def denied(*a, **k):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(v, "open", denied, raising=False)
    assert reject_file(p) == f"file: cannot read {str(p)!r}: Permission denied"


def test_loading_never_executes_code():
    # Only json/tomllib parse input: no pickle/marshal/yaml, no eval/exec.
    import analysis.scenario as sc

    for mod in (v, sc):
        tree = ast.parse(Path(mod.__file__).read_text(encoding="utf-8"))
        names = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.module:
                names.add(node.module.split(".")[0])
            elif isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
                assert node.func.id not in {"eval", "exec", "compile", "__import__"}
        assert not names & {"pickle", "marshal", "yaml", "shelve", "dill", "importlib"}


# ------------------------------------------------------ property tests
coord = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)
unit = st.floats(0.0, 1.0, allow_nan=False)


@st.composite
def worlds(draw) -> World:
    """Valid worlds by construction: m disks on a ring, maybe a small polygon."""
    c = np.array([draw(coord), draw(coord)])
    R = draw(st.floats(1.0, 1e3))
    m = draw(st.integers(0, 4))
    phase = draw(st.floats(0, 2 * np.pi))
    # Disks stay 0.1 R off the centre (room for the polygon) and apart.
    room = 0.4 * R if m <= 2 else min(0.4 * R, 0.499 * R * np.sin(np.pi / m))
    obstacles: list = []
    for i in range(m):
        a = phase + 2 * np.pi * i / m
        r = room * draw(st.floats(0.05, 0.95))
        obstacles.append(Disk(c + 0.5 * R * np.array([np.cos(a), np.sin(a)]), r))
    if draw(st.booleans()):
        angles = np.sort(
            draw(st.lists(st.floats(0, 2 * np.pi), min_size=3, max_size=5))
        )
        assume(np.min(np.diff(np.r_[angles, angles[0] + 2 * np.pi])) > 0.3)
        verts = c + 0.04 * R * np.column_stack([np.cos(angles), np.sin(angles)])
        obstacles.append(Polygon(verts))
    cls = SphereWorld if all(isinstance(o, Disk) for o in obstacles) else World
    return cls(Disk(c, R), obstacles)


@st.composite
def free_point(draw, world: World) -> list[float]:
    c, R = world.boundary.center, world.boundary.radius
    for _ in range(30):
        u, a = draw(st.floats(0, 0.99)), draw(st.floats(0, 2 * np.pi))
        p = c + R * u * np.array([np.cos(a), np.sin(a)])
        if world.clearance(p) > 0:
            return p.tolist()
    assume(False)


positive = st.floats(1e-6, 1e6, allow_nan=False)


@st.composite
def scenarios(draw) -> Scenario:
    world = draw(worlds())
    n = draw(st.integers(1, 6))
    starts = [draw(free_point(world)) for _ in range(n)]
    goals = [draw(free_point(world)) for _ in range(n)]
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    chosen = draw(st.lists(st.sampled_from(pairs), unique=True)) if pairs else []
    flips = draw(st.lists(st.booleans(), min_size=len(chosen), max_size=len(chosen)))
    links = [(j, i) if f else (i, j) for (i, j), f in zip(chosen, flips, strict=True)]
    max_time = draw(positive)
    rho = draw(positive)
    control = Control(
        k=draw(positive),
        alpha=draw(unit),
        range_margin=rho * draw(st.floats(0, 0.99)),
        los_margin=draw(st.floats(0, 1e3)),
        dt=max_time * draw(st.floats(1e-9, 1.0)),
        max_speed=draw(positive),
        max_time=max_time,
    )
    own_k = draw(st.lists(st.none() | positive, min_size=n, max_size=n))
    return Scenario(world, starts, goals, links, rho, control, own_k)


@given(scenarios())
def test_round_trip_dict(s):
    d = s.to_dict()
    t = Scenario.from_dict(d)
    assert t == s
    assert t.to_dict() == d  # the dict form is a fixed point
    assert t.robot_k.tolist() == [s.control.k if k is None else k for k in s.own_k]
    assert t.links == sorted(t.links, key=s.links.index)  # order kept
    assert all(i < j for i, j in t.links)


@given(scenarios())
def test_round_trip_file(s):
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "s.json"
        save_scenario(s, p)
        assert load_scenario(p) == s
        text = p.read_text(encoding="utf-8")
        assert text == s.to_json()
        assert json.loads(text) == s.to_dict()  # pretty form is plain JSON
        assert os.listdir(tmp) == ["s.json"]  # no temporary file left


@given(scenarios())
def test_equality_detects_any_change(s):
    d = s.to_dict()
    d["robots"][0]["start"][0] = math.nextafter(d["robots"][0]["start"][0], math.inf)
    try:
        t = Scenario.from_dict(d)
    except ScenarioError:  # nudged onto a boundary: fine, nothing to compare
        return
    assert t != s


def _exactly_free(world: World, p) -> tuple[bool, float]:
    """Exact rational oracle for disk worlds: free?, and |d^2 - r^2| margin."""
    px, py = Fraction(p[0]), Fraction(p[1])
    c, R = world.boundary.center, Fraction(world.boundary.radius)
    d2 = (px - Fraction(c[0])) ** 2 + (py - Fraction(c[1])) ** 2
    free, margin = d2 < R * R, abs(d2 - R * R)
    for (cx, cy), r in zip(world.centers, world.radii, strict=True):
        e2 = (px - Fraction(cx)) ** 2 + (py - Fraction(cy)) ** 2
        free &= e2 > Fraction(r) ** 2
        margin = min(margin, abs(e2 - Fraction(r) ** 2))
    return bool(free), float(margin)


EXAMPLE_WORLD = SphereWorld(
    Disk([0, 0], 10), [Disk([3, 0], 1), Disk([-4, 4], 2), Disk([0, -6], 1.5)]
)


@given(st.tuples(st.floats(-11, 11), st.floats(-11, 11)))
def test_robot_position_check_matches_exact_oracle(p):
    free, margin = _exactly_free(EXAMPLE_WORLD, p)
    assume(margin > 1e-9)  # stated tolerance: ignore points within 1e-9 of a boundary
    try:
        Scenario(EXAMPLE_WORLD, [p], [[0.5, 0.5]], [], 1.0)
        accepted = True
    except ScenarioError as exc:
        accepted = False
        assert exc.field == "robots[0].start"
        inside = [
            i
            for i, (c, r) in enumerate(
                zip(EXAMPLE_WORLD.centers, EXAMPLE_WORLD.radii, strict=True)
            )
            if math.dist(p, c) < r
        ]
        if inside:
            assert exc.reason == f"inside obstacle {inside[0]}"
        else:
            assert exc.reason == "outside the workspace"
    assert accepted == free


json_values = st.recursive(
    st.none() | st.booleans() | st.integers(-5, 5) | st.floats(allow_nan=True) | st.text(max_size=3),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=3), inner, max_size=3),
    max_leaves=6,
)  # fmt: skip


def _paths(d, prefix=()):
    yield prefix
    if isinstance(d, dict):
        for k, x in d.items():
            yield from _paths(x, (*prefix, k))
    elif isinstance(d, list):
        for i, x in enumerate(d):
            yield from _paths(x, (*prefix, i))


ALL_PATHS = [p for p in _paths(BASE) if p]


@given(st.sampled_from(ALL_PATHS), json_values)
def test_fuzzed_documents_fail_only_with_scenario_error(path, value):
    d = mutated((path, value))
    try:
        Scenario.from_dict(d)
    except ScenarioError as exc:
        assert "\n" not in str(exc) and str(exc).startswith(exc.field + ": ")
        # The field path starts at a top-level key (or the document).
        head = exc.field.split(".")[0].split("[")[0]
        assert head in {*BASE, "(document)", ""} or exc.field.startswith("[")


# --------------------------------------------------------- atomic save
def test_save_is_atomic_on_failure(tmp_path, monkeypatch):
    s = Scenario.from_dict(BASE)
    p = tmp_path / "s.json"
    p.write_text("old", encoding="utf-8")

    def boom(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError, match="disk full"):
        save_scenario(s, p)
    assert p.read_text(encoding="utf-8") == "old"
    assert os.listdir(tmp_path) == ["s.json"]


def test_save_keeps_mode_and_refuses_toml(tmp_path):
    s = Scenario.from_dict(BASE)
    p = tmp_path / "s.json"
    p.write_text("{}", encoding="utf-8")
    p.chmod(0o600)
    save_scenario(s, p)
    assert stat.S_IMODE(p.stat().st_mode) == 0o600 and load_scenario(p) == s
    q = tmp_path / "new.json"
    save_scenario(s, q)
    assert stat.S_IMODE(q.stat().st_mode) == 0o644
    with pytest.raises(ValueError, match="only JSON is written"):
        save_scenario(s, tmp_path / "s.toml")
    assert not (tmp_path / "s.toml").exists()


def test_to_json_is_pretty_and_exact():
    s = Scenario.from_dict(mutated((("rho_max",), 0.1 + 0.2)))
    text = s.to_json()
    assert text.endswith("}\n") and text.count("\n") > 10
    assert '"rho_max": 0.30000000000000004' in text
    assert all(len(line) <= 88 for line in text.splitlines())


# ------------------------------------------------------------ examples
def _winding(polygon: np.ndarray, p: np.ndarray) -> int:
    """Winding number by summing signed angles (independent of crossings)."""
    a = polygon - p
    b = np.roll(polygon, -1, axis=0) - p
    ang = np.arctan2(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0], np.sum(a * b, axis=1))
    return int(round(ang.sum() / (2 * np.pi)))


@pytest.mark.parametrize(("name", "n", "m"), [("fig7", 5, 5), ("fig8", 12, 15)])
def test_examples_are_feasible(name, n, m):
    s = load_scenario(EXAMPLES / f"{name}.json")
    assert (s.n_robots, len(s.links)) == (n, m)
    assert isinstance(s.world, SphereWorld) and s.world.n_obstacles >= 3
    cycles = list(nx.simple_cycles(nx.Graph(s.links)))
    assert cycles  # G* has cycles, so the homotopy condition is not vacuous
    d = s.link_array
    for pos in (s.starts, s.goals):
        G = comm_graph(s.world, pos, s.rho_max)
        assert all(G.has_edge(i, j) for i, j in s.links)
        a, b = pos[d[:, 0]], pos[d[:, 1]]
        assert np.all(line_of_sight(s.world, a, b))
        ratio = np.hypot(*(a - b).T) / s.rho_max
        assert ratio.min() >= 0.7 and ratio.max() <= 0.95  # range will matter
        for cyc in cycles:
            ring = pos[cyc]
            shape = shapely.Polygon(ring)
            for c in s.world.centers:
                assert _winding(ring, c) == 0
                if shape.is_valid:
                    assert not shape.contains(shapely.Point(c))
    # The group must pass around obstacles: some straight paths are blocked.
    assert not np.all(line_of_sight(s.world, s.starts, s.goals))
    # Start group on the left, goals on the right.
    assert s.starts[:, 0].max() < 0 < s.goals[:, 0].min()


@pytest.mark.parametrize("name", ["fig7", "fig8"])
def test_example_files_are_canonical(name):
    text = (EXAMPLES / f"{name}.json").read_text(encoding="utf-8")
    assert load_scenario(EXAMPLES / f"{name}.json").to_json() == text


def test_fig7_toml_equals_json():
    t = load_scenario(EXAMPLES / "fig7.toml")
    assert t == load_scenario(EXAMPLES / "fig7.json")
    raw = tomllib.loads((EXAMPLES / "fig7.toml").read_text(encoding="utf-8"))
    assert raw == json.loads((EXAMPLES / "fig7.json").read_text(encoding="utf-8"))


def _depth(x) -> int:
    if isinstance(x, dict):
        return 1 + max(map(_depth, x.values()), default=0)
    if isinstance(x, list):
        return 1 + max(map(_depth, x), default=0)
    return 0


tricky_text = st.text(alphabet='[]{}"\\ aé€', max_size=6)
nested = st.recursive(
    st.integers(0, 9) | tricky_text,
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(tricky_text, inner, max_size=3),
    max_leaves=12,
)  # fmt: skip


@given(nested, st.booleans())
def test_json_depth_prescan_matches_parsed_depth(doc, indent):
    # Oracle: the depth of the parsed value; strings full of brackets,
    # quotes and backslashes must not count.
    text = json.dumps(doc, indent=2 if indent else None, ensure_ascii=indent)
    assert v._json_bracket_depth(text) == _depth(json.loads(text))


@given(
    st.text(alphabet='[]{}",:0123456789.eE+-\\ \nanNIfitrulsxyz=#', max_size=60),
    st.sampled_from(["json", "toml"]),
)
def test_arbitrary_text_fails_only_with_scenario_error(text, fmt):
    with pytest.raises(ScenarioError) as info:
        loads_scenario(text, fmt)
    assert "\n" not in str(info.value)


def test_from_dict_rejects_deep_nesting_with_path():
    deep: list = []
    node = deep
    for _ in range(50):
        node.append([])
        node = node[0]
    exc = reject(mutated((("control", "k"), deep)))
    # document 1, control 2, control.k 3: level 33 is control.k[0] * 30.
    assert str(exc) == "control.k" + "[0]" * 30 + ": nested deeper than 32 levels"


def test_points_near_a_disk_boundary_follow_the_exact_predicate():
    # both points round to hypot(p - c) - r == 0.0; exactly, the first is
    # strictly free and the second strictly inside the disk
    c, r = [0.3, -0.7], 1.3
    w = SphereWorld(Disk([0, 0], 10), [Disk(c, r)])
    free, inside = (
        [0.1387953567954944, 0.5899663030518698],
        [
            -0.547621142659676,
            -1.6856664742783458,
        ],
    )
    for p, sign in ((free, 1), (inside, -1)):
        F = Fraction
        e = (F(p[0]) - F(c[0])) ** 2 + (F(p[1]) - F(c[1])) ** 2 - F(r) ** 2
        assert (e > 0) - (e < 0) == sign
    s = Scenario(w, [free], [[5, 5]], [], 1.0)
    assert s.starts.tolist() == [free]
    with pytest.raises(ScenarioError, match="inside obstacle 0"):
        Scenario(w, [inside], [[5, 5]], [], 1.0)
    with pytest.raises(ScenarioError, match="on the workspace boundary"):
        Scenario(w, [[10.0, 0.0]], [[5, 5]], [], 1.0)
