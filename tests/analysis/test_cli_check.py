"""CLI ``swarmlink check``: exit statuses, JSON, plots and a malformed-file corpus."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from analysis import feasibility_report, load_scenario
from analysis.cli import (
    EXIT_BAD_INPUT,
    EXIT_COUNTEREXAMPLE,
    EXIT_FINDING,
    EXIT_OK,
    main,
)

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def test_exit_constants():
    assert (EXIT_OK, EXIT_BAD_INPUT, EXIT_FINDING, EXIT_COUNTEREXAMPLE) == (0, 2, 3, 4)


@pytest.mark.parametrize(
    ("name", "verdict", "code"),
    [
        ("fig7.json", "covered", 0),
        ("fig8.json", "covered", 0),
        ("fig7.toml", "covered", 0),
        ("split.json", "open", 0),
        ("fig2_infeasible.json", "infeasible", 3),
    ],
)
def test_verdicts_and_exit_statuses_of_the_examples(name, verdict, code):
    r = run("check", EXAMPLES / name, "--json")
    assert r.exit_code == code, r.output
    assert r.stderr == ""
    out = json.loads(r.stdout)
    assert out["verdict"] == verdict and out["schema"] == "swarmlink.check/1"
    lib = feasibility_report(load_scenario(EXAMPLES / name)).to_dict()
    assert out == json.loads(json.dumps(lib))  # the CLI only formats
    text = run("check", EXAMPLES / name)
    assert text.exit_code == code
    assert f"verdict: {verdict.upper()}" in text.stdout
    assert "\x1b[" not in text.stdout  # no colour when not a terminal


def test_text_names_the_certificate():
    r = run("check", EXAMPLES / "fig2_infeasible.json")
    assert r.exit_code == 3
    lines = r.stdout.splitlines()
    assert lines[1] == "verdict: INFEASIBLE"
    assert lines[2].startswith(
        "  cycle_homotopy: component 0: cycle 0 (robots 0-1-2-0)"
    )


def test_plot_writes_a_png(tmp_path):
    out = tmp_path / "report.png"
    r = run("check", EXAMPLES / "split.json", "--plot", out)
    assert r.exit_code == 0, r.output
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_plot_to_a_bad_path_is_bad_input(tmp_path):
    r = run("check", EXAMPLES / "split.json", "--plot", tmp_path / "no" / "x.png")
    assert r.exit_code == 2 and r.stdout == ""
    assert r.stderr.startswith("Error: --plot: ") and r.stderr.count("\n") == 1
    r = run("check", EXAMPLES / "split.json", "--plot", tmp_path / "x.unknownfmt")
    assert r.exit_code == 2 and r.stderr.startswith("Error: --plot: ")


def test_help_lists_the_exit_statuses():
    r = run("check", "--help")
    assert r.exit_code == 0
    for text in (
        "0  verdict covered or open",
        "3  verdict infeasible",
        "4  ",
        "Example:",
    ):
        assert text in r.stdout
    top = run("--help").stdout
    assert "3  negative finding" in top and "4  check --simulate" in top


def test_real_process_exit_statuses(tmp_path):
    code = "from analysis.cli import main; main()"

    def proc(*args):
        return subprocess.run(
            [sys.executable, "-c", code, "check", *map(str, args)],
            capture_output=True,
            text=True,
        )

    ok = proc(EXAMPLES / "fig7.json")
    assert ok.returncode == 0 and "verdict: COVERED" in ok.stdout
    bad = proc(EXAMPLES / "fig2_infeasible.json", "--json")
    assert bad.returncode == 3 and json.loads(bad.stdout)["verdict"] == "infeasible"
    missing = proc(tmp_path / "nope.json")
    assert missing.returncode == 2 and missing.stdout == ""
    assert missing.stderr.count("\n") == 1 and "Traceback" not in missing.stderr
    assert missing.stderr.startswith("Error: file: ")
    usage = proc(EXAMPLES / "fig7.json", "--no-such-option")
    assert usage.returncode == 2 and usage.stdout == ""


def _doc(**over) -> dict:
    d = {
        "schema": "swarmlink.scenario/1",
        "world": {
            "boundary": {"center": [0, 0], "radius": 10},
            "obstacles": [{"center": [3, 0], "radius": 1}],
        },
        "robots": [
            {"start": [-6, 0], "goal": [-6, -2]},
            {"start": [-6, 2], "goal": [-4, -2]},
        ],
        "links": [[0, 1]],
        "rho_max": 3.0,
    }
    d.update(over)
    return d


_OB = {"center": [3, 0], "radius": 1}
CORPUS = [
    ("not json {", "file: "),
    (json.dumps(_doc(schema="swarmlink.scenario/2")), "schema: "),
    (json.dumps(_doc(extra=1)), "extra: unknown key"),
    (json.dumps({k: v for k, v in _doc().items() if k != "rho_max"}), "rho_max: "),
    (json.dumps(_doc(rho_max=-1)), "rho_max: "),
    (json.dumps(_doc(rho_max=True)), "rho_max: "),
    (json.dumps(_doc(links=[[0, 5]])), "links[0][1]: unknown robot 5"),
    (json.dumps(_doc(links=[[0, 1], [1, 0]])), "links[1]: duplicate"),
    (json.dumps(_doc(links=[[0, 0]])), "links[0]: "),
    (json.dumps(_doc(robots=[])), "robots: "),
    (
        json.dumps(
            _doc(
                robots=[
                    {"start": [3, 0.2], "goal": [-6, -2]},
                    {"start": [-6, 2], "goal": [-4, -2]},
                ]
            )
        ),  # fmt: skip
        "robots[0].start: inside obstacle 0",
    ),
    (
        json.dumps(
            _doc(robots=[{"start": [-6, 0]}, {"start": [-6, 2], "goal": [0, 0]}])
        ),
        "robots[0].goal: ",
    ),
    (json.dumps(_doc(control={"alpha": 1.5})), "control.alpha: "),
    (json.dumps(_doc(control={"dt": 0})), "control.dt: "),
    (json.dumps(_doc(control={"mode": "magic"})), "control.mode: "),
    (
        json.dumps(
            _doc(
                world={
                    "boundary": {"center": [0, 0], "radius": 10},
                    "obstacles": [_OB, {"center": [3.5, 0], "radius": 1}],
                }
            )
        ),
        "world.obstacles[1]: ",
    ),  # fmt: skip
    (
        json.dumps(
            _doc(
                world={
                    "boundary": {"center": [0, 0], "radius": 10},
                    "obstacles": [{"polygon": [[0, 0], [1, 1]]}],
                }
            )
        ),
        "world.obstacles[0]",
    ),  # fmt: skip
    ('{"rho_max": 1, "rho_max": 2}', "rho_max: duplicate key"),
    # huge numbers: refused by the loader, not an overflow in the report
    (
        json.dumps(
            _doc(
                world={"boundary": {"center": [0, 0], "radius": 1e308}, "obstacles": []}
            )
        ),
        "world.boundary.radius: must be at most 1e+12 in magnitude, got 1e+308",
    ),  # fmt: skip
    (json.dumps(_doc(rho_max=1e300)), "rho_max: must be at most 1e+12 in magnitude"),
    (json.dumps(_doc(control={"k": 1e308})), "control.k: must be at most 1e+12"),
    (
        json.dumps(_doc(robots=[{"start": [1e13, 0], "goal": [-6, -2]}])),
        "robots[0].start[0]: must be at most 1e+12 in magnitude, got 10000000000000.0",
    ),
    ("[1, 2, 3]", ""),
    ("", "file: "),
]


@pytest.mark.parametrize(("text", "prefix"), CORPUS)
def test_malformed_files_exit_2_with_one_line_naming_the_field(tmp_path, text, prefix):
    p = tmp_path / "bad.json"
    p.write_text(text, encoding="utf-8")
    r = run("check", p)
    assert r.exit_code == 2, r.output
    assert r.stdout == ""
    assert r.stderr.startswith("Error: " + prefix), r.stderr
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    assert isinstance(r.exception, SystemExit)


def test_directory_and_bad_toml_are_bad_input(tmp_path):
    r = run("check", tmp_path)
    assert r.exit_code == 2 and r.stderr.startswith("Error: file: ")
    t = tmp_path / "bad.toml"
    t.write_text("schema = [", encoding="utf-8")
    r = run("check", t)
    assert r.exit_code == 2 and r.stderr.startswith("Error: file: ")


def test_confirmed_counterexample_exits_4(monkeypatch):
    import analysis

    class Run:
        outcome, events = "stalled", []
        options = {"dt": 0.01, "goal_tolerance": 0.05}

        def summary(self):
            return {"outcome": "stalled"}

    monkeypatch.setattr(analysis.simulation, "simulate", lambda s, **kw: Run())
    r = run("check", EXAMPLES / "fig7.json", "--simulate", "--json")
    assert r.exit_code == 4, r.output
    out = json.loads(r.stdout)
    assert out["counterexample"] is True and len(out["simulation"]["runs"]) == 2
    text = run("check", EXAMPLES / "fig7.json", "--simulate")
    assert text.exit_code == 4 and "COUNTEREXAMPLE" in text.stdout


def test_k_intervals_option(tmp_path):
    p = tmp_path / "one.json"
    doc = _doc(links=[], robots=[{"start": [-6, 0], "goal": [-6, -2]}])
    p.write_text(json.dumps(doc), encoding="utf-8")
    r = run("check", p, "--json", "--k-intervals")
    assert r.exit_code == 0, r.output
    (robot,) = json.loads(r.stdout)["robots"]
    assert robot["k_in_valid_interval"] is True and robot["k_intervals"]
    plain = json.loads(run("check", p, "--json").stdout)["robots"][0]
    assert "k_intervals" not in plain


def test_plot_path_refused_before_the_report(tmp_path, monkeypatch):
    import analysis.report

    def boom(*a, **k):
        raise AssertionError("report computed although --plot is bad")

    monkeypatch.setattr(analysis.report, "feasibility_report", boom)
    bad = tmp_path / "missing" / "r.png"
    r = run("check", EXAMPLES / "fig8.json", "--plot", bad)
    assert r.exit_code == 2
    assert r.stderr == f"Error: --plot: directory {bad.parent} does not exist\n"
    assert list(tmp_path.iterdir()) == []


def test_failing_plot_leaves_no_file(tmp_path):
    r = run("check", EXAMPLES / "fig8.json", "--plot", tmp_path / "r.notaformat")
    assert r.exit_code == 2 and r.stderr.startswith("Error: --plot: ")
    assert r.stdout == "" and list(tmp_path.iterdir()) == []
