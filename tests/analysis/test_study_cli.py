"""``swarmlink study``: the real trial end to end, report, counterexamples, search."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from analysis import load_scenario
from analysis._study import artefacts
from analysis.cli import main
from analysis.families import get_family, sample_scenario, scenario_hash
from analysis.study import (
    StudyDB,
    TrialSpec,
    conjecture_trial,
    null_trial,
    run_one,
    run_study,
    search,
    write_counterexamples,
)

CHECKS = {
    "links_at_start",
    "links_at_goal",
    "cycle_homotopy",
    "cycles_trivial",
    "graph_connected",
    "navfn_validity",
    "separatrix_crossing",
    "convex_obstacles",
    "flow_same_side",
}


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def test_real_trial_end_to_end(tmp_path):
    db = tmp_path / "t.db"
    r = run(
        "study",
        "run",
        "--family",
        "tiny",
        "--n",
        1,
        "--seed",
        0,
        "--db",
        db,
        "--workers",
        1,
    )
    assert r.exit_code == 0, r.output
    assert r.stdout.startswith("done: 1 trials written (0 errors), 0 already there")
    with StudyDB(db) as store:
        (row,) = store.trials()
        links = store.links()
        study = store.study()
    s = sample_scenario("tiny", 0, 0)
    assert study["family"] == "tiny" and study["seed"] == 0
    assert json.loads(study["params"]) == get_family("tiny").params()
    assert row["status"] == "ok", row["error"]
    assert row["scenario_hash"] == scenario_hash(s)
    assert row["verdict"] in ("covered", "open", "infeasible")
    assert set(json.loads(row["checks"])) == CHECKS
    assert row["outcome"] in ("success", "link_lost", "blocked", "stalled", "timeout")
    assert row["reached"] == s.n_robots or row["outcome"] != "success"
    assert row["simulate_seconds"] > 0 and row["report_seconds"] > 0
    assert row["candidate"] in (0, 1)
    assert (row["rerun_outcome"] is not None) == bool(row["candidate"])
    assert len(links) == len(s.links) == row["n_links"]
    for lk, (i, j) in zip(links, s.links, strict=True):
        assert (lk["i"], lk["j"]) == (i, j)
        hyp = json.loads(lk["hypotheses"])
        assert {"links_at_start", "links_at_goal", "flow_same_side"} <= set(hyp)
        assert set(hyp.values()) <= {"pass", "fail", "skip"}
        assert lk["failed"] == (
            bool(lk["lost"]) or not lk["both_reached"] or lk["failed"]
        )
    # the worker's row equals the same trial run here (timings aside)
    again, again_links = run_one(TrialSpec(get_family("tiny"), 0, conjecture_trial), 0)
    skip = ("worker", "host", "attempts", "finished_at")
    for have, want in ((row, again), *zip(links, again_links, strict=True)):
        for key, value in want.items():
            if key.endswith("_seconds") or key in skip or key == "trial":
                continue
            stored = have[key]
            if isinstance(value, (dict, list)):
                stored = json.loads(stored)
            elif isinstance(value, bool):
                stored = bool(stored)
            assert stored == value, key
    # resume: nothing to do
    r = run("study", "run", "--family", "tiny", "--n", 1, "--seed", 0, "--db", db)
    assert (
        r.exit_code == 0
        and "0 trials written" in r.stdout
        and "1 already there" in r.stdout
    )

    r = run("study", "report", db, "--json", "--plots", tmp_path / "figs")
    assert r.exit_code == 0, r.output
    rep = json.loads(r.stdout)["families"][0]
    assert rep["trials"] == 1 and sum(rep["verdicts"].values()) == 1
    group = rep[row["verdict"]] if row["verdict"] != "infeasible" else None
    if group is not None:
        assert group["trials"] == 1
        fr = group["failure_rate"]
        assert fr["n"] == 1 and fr["failures"] == int(bool(row["confirmed"]))
    assert sorted(p.name for p in (tmp_path / "figs").iterdir()) == [
        "tiny-margins.png",
        "tiny-outcomes.png",
    ]
    r = run("study", "report", db)
    assert r.exit_code == 0 and r.stdout.startswith("family tiny (seed 0")


def test_report_counts_and_bounds(tmp_path):
    db = tmp_path / "p.db"
    run_study(
        db, "tiny", 12, 2, workers=1, trial=null_trial, options={"planted_robots": 2}
    )
    with StudyDB(db) as store:
        rows = store.trials()
    k = sum(r["n_robots"] == 2 for r in rows)
    r = run("study", "report", db, "--json")
    f = json.loads(r.stdout)["families"][0]
    assert f["verdicts"] == {"covered": k, "open": 12 - k, "infeasible": 0}
    assert f["covered"]["confirmed"] == k and f["covered"]["confirmed_by_outcome"] == {
        "link_lost": k
    }
    assert f["covered"]["failure_rate"]["rate"] == 1.0
    assert f["open"]["failure_rate"]["failures"] == 0
    assert f["open"]["failure_rate"]["upper_one_sided"] == 1 - 0.01 ** (1 / (12 - k))
    assert f["confirmed_covered_trials"] == sorted(
        r["trial"] for r in rows if r["n_robots"] == 2
    )


def test_counterexamples_written_for_confirmed_trials(tmp_path):
    db = tmp_path / "p.db"
    run_study(
        db, "tiny", 3, 2, workers=1, trial=null_trial, options={"planted_robots": 2}
    )
    with StudyDB(db) as store:
        want = [r["trial"] for r in store.trials() if r["n_robots"] == 2]
    assert want
    got = write_counterexamples(db, tmp_path / "cex", figures=False)
    assert [g["trial"] for g in got] == want
    for g in got:
        assert load_scenario(g["files"][0]) == sample_scenario("tiny", 2, g["trial"])
    r = run("study", "counterexamples", db, "--out", tmp_path / "cex2", "--no-figures")
    assert r.exit_code == 0, r.output
    assert f"{len(want)} confirmed counterexample(s) written" in r.stdout


def test_search_shrinks_and_reports(tmp_path, monkeypatch):
    def planted(s):
        return s.n_robots >= 2 and len(s.links) >= 1 and s.world.n_obstacles >= 1

    found = search(
        get_family("tiny"),
        3,
        2,
        tmp_path,
        workers=1,
        predicate=planted,
        trial=null_trial,
        options={"planted_robots": 2},
    )
    assert found
    for f in found:
        m = load_scenario(f["minimal"])
        assert (m.n_robots, len(m.links), m.world.n_obstacles) == (2, 1, 1)
        assert planted(m) and f["steps"] > 0
    monkeypatch.setattr(artefacts, "search", lambda *a, **k: found)
    r = run("study", "search", "--family", "tiny", "--budget", 3, "--out", tmp_path)
    assert r.exit_code == 0
    assert f"replay: swarmlink check {found[0]['minimal']} --simulate" in r.stdout
    monkeypatch.setattr(artefacts, "search", lambda *a, **k: [])
    r = run("study", "search", "--family", "tiny", "--budget", 3, "--out", tmp_path)
    assert r.exit_code == 3 and "no confirmed counterexample in 3 trials" in r.stdout
    r = run("study", "search", "--family", "nope", "--budget", 3, "--out", tmp_path)
    assert r.exit_code == 2


def test_report_refuses_what_is_not_a_study(tmp_path):
    junk = tmp_path / "junk.db"
    junk.write_bytes(b"not sqlite at all, not even close" * 10)
    for path, reason in (
        (tmp_path / "missing.db", "no such study database"),
        (junk, "not a study database"),
    ):
        r = run("study", "report", path)
        assert r.exit_code == 2, r.output
        assert r.stderr.count("\n") == 1 and reason in r.stderr
    r = run(
        "study", "counterexamples", tmp_path / "missing.db", "--out", tmp_path / "o"
    )
    assert r.exit_code == 2 and "no such study database" in r.stderr


def assert_one_line(r, message: str) -> None:
    """Exit 2, exactly ``Error: message`` on stderr, no traceback."""
    assert r.exit_code == 2, r.output
    assert r.stderr == f"Error: {message}\n"
    assert "Traceback" not in r.output and isinstance(r.exception, SystemExit)


def _tiny_args(*more):
    return ["study", "run", "--family", "tiny", "--n", 1, "--workers", 1, *more]


def test_run_refuses_a_db_path_it_cannot_create(tmp_path):
    (tmp_path / "afile").write_text("x")
    r = run(*_tiny_args("--db", tmp_path / "nodir" / "s.db"))
    assert_one_line(r, f"--db: directory {tmp_path / 'nodir'} does not exist")
    r = run(*_tiny_args("--db", tmp_path / "afile" / "s.db"))
    assert_one_line(r, f"--db: directory {tmp_path / 'afile'} does not exist")
    r = run(*_tiny_args("--db", tmp_path))
    assert_one_line(r, f"--db: {tmp_path} is a directory")
    assert [p.name for p in tmp_path.iterdir()] == ["afile"]


def test_run_leaves_no_new_db_when_the_scheduler_is_unreachable(tmp_path, monkeypatch):
    from analysis._study import execute

    def unreachable(*a, **k):
        raise execute.SchedulerUnavailable("--scheduler: cannot connect to tcp://x:1")

    monkeypatch.setattr(execute, "_run_dask", unreachable)
    db = tmp_path / "s.db"
    args = ["study", "run", "--family", "tiny", "--n", 1, "--db", db]
    r = run(*args, "--scheduler", "tcp://x:1")
    assert_one_line(r, "--scheduler: cannot connect to tcp://x:1")
    assert list(tmp_path.iterdir()) == []  # no empty study (nor -wal, -shm)
    # an existing study is kept: only what this command created is removed
    run_study(db, "tiny", 1, 0, workers=1, trial=null_trial)
    r = run(*args, "--scheduler", "tcp://x:1", "--seed", 3)
    assert r.exit_code == 2 and "made by another study configuration" in r.stderr
    with StudyDB(db) as store:
        assert store.finished() == {0}


@pytest.mark.parametrize(
    ("option", "value"),
    [
        ("--trial-timeout", "nan"),  # NaN passes FloatRange: every trial an error
        ("--trial-timeout", "inf"),
        ("--trial-timeout", "1e10"),  # past setitimer's range: OverflowError rows
        ("--seed", str(2**63)),  # not an SQLite INTEGER: OverflowError, exit 1
    ],
)
def test_run_refuses_option_values_the_trials_cannot_use(tmp_path, option, value):
    r = run(*_tiny_args("--db", tmp_path / "s.db", option, value))
    assert r.exit_code == 2 and "Traceback" not in r.output
    assert r.stderr.splitlines()[-1].startswith(
        f"Error: Invalid value for '{option}': "
    )
    assert list(tmp_path.iterdir()) == []


def test_sample_refuses_the_output_path_before_sampling(tmp_path, monkeypatch):
    from analysis._study import cli

    def boom(*a, **k):
        raise AssertionError("sampled although --output is bad")

    monkeypatch.setattr(cli, "sample_scenario", boom)
    args = ["study", "sample", "--family", "tiny", "--index", 0, "-o"]
    r = run(*args, tmp_path / "nodir" / "s.json")  # was a temporary file's name
    assert_one_line(r, f"--output: directory {tmp_path / 'nodir'} does not exist")
    r = run(*args, tmp_path)
    assert_one_line(r, f"--output: {tmp_path} is a directory")
    assert list(tmp_path.iterdir()) == []


def test_output_directories_that_are_files_are_bad_input(tmp_path):
    db = tmp_path / "s.db"
    run_study(db, "tiny", 1, 0, workers=1, trial=null_trial)
    afile = tmp_path / "afile"
    afile.write_text("x")
    for cmd in (
        ["study", "report", db, "--plots"],
        ["study", "counterexamples", db, "--out"],
        ["study", "search", "--family", "tiny", "--budget", 1, "--out"],
    ):
        for out in (afile, afile / "sub"):  # FileExistsError / NotADirectoryError
            r = run(*cmd, out)
            assert_one_line(r, f"{cmd[-1]}: {afile} is not a directory")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", "s.db"]


def test_counterexamples_of_a_bad_db_create_no_out_dir(tmp_path):
    junk = tmp_path / "junk.db"
    junk.write_bytes(b"\x00\x01 not sqlite" * 50)
    for db, reason in (
        (junk, "not a study database (file is not a database)"),
        (tmp_path, "not a file"),
    ):
        r = run("study", "counterexamples", db, "--out", tmp_path / "cex")
        assert_one_line(r, f"db: {db}: {reason}")
    assert [p.name for p in tmp_path.iterdir()] == ["junk.db"]


def test_search_refuses_a_search_db_of_another_configuration(tmp_path):
    run_study(tmp_path / "search.db", "tiny", 1, 0, workers=1, trial=null_trial)
    r = run(
        "study", "search", "--family", "tiny", "--budget", 1, "--seed", 5,
        "--workers", 1, "--out", tmp_path,
    )  # fmt: skip
    assert_one_line(
        r,
        f"db: {tmp_path / 'search.db'}: made by another study configuration "
        "(seed 0, not 5)",
    )
    assert [p.name for p in tmp_path.iterdir()] == ["search.db"]
