"""Study storage and execution: equal rows across workers, resume, refusal."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from analysis.cli import main
from analysis.study import (
    BOOKKEEPING_COLUMNS,
    StudyConfig,
    StudyDB,
    StudyMismatch,
    null_trial,
    run_study,
)

ROOT = Path(__file__).resolve().parents[2]


def comparable(path) -> tuple[list, list]:
    """Rows without ``*_seconds`` and bookkeeping columns."""
    with StudyDB(path) as db:
        trials, links = db.trials(), db.links()

    def strip(r):
        return {
            k: v
            for k, v in r.items()
            if not k.endswith("_seconds") and k not in BOOKKEEPING_COLUMNS
        }

    return [strip(r) for r in trials], [strip(r) for r in links]


def test_one_and_two_workers_give_equal_rows(tmp_path):
    opts = {"fail_robots": 2}  # some error rows too
    a = run_study(
        tmp_path / "a.db", "tiny", 20, 7, workers=1, trial=null_trial, options=opts
    )
    b = run_study(
        tmp_path / "b.db", "tiny", 20, 7, workers=2, trial=null_trial, options=opts
    )
    assert (a.written, b.written) == (20, 20)
    ta, la = comparable(tmp_path / "a.db")
    assert comparable(tmp_path / "b.db") == (ta, la)
    assert [r["trial"] for r in ta] == list(range(20))
    errors = [r for r in ta if r["status"] == "error"]
    assert errors and all(
        r["error"] == "ValueError: planted failure (2 robots)" for r in errors
    )
    assert all(r["n_robots"] == 2 for r in errors)  # the study went on
    assert len(la) == sum(r["n_links"] for r in ta if r["status"] == "ok")


def test_resume_skips_finished_and_extends(tmp_path):
    db = tmp_path / "s.db"
    r1 = run_study(db, "tiny", 4, 3, workers=1, trial=null_trial)
    r2 = run_study(db, "tiny", 4, 3, workers=1, trial=null_trial)
    r3 = run_study(db, "tiny", 7, 3, workers=1, trial=null_trial)
    assert (r1.written, r2.written, r2.skipped, r3.written, r3.skipped) == (
        4,
        0,
        4,
        3,
        4,
    )
    run_study(tmp_path / "u.db", "tiny", 7, 3, workers=1, trial=null_trial)
    assert comparable(db) == comparable(tmp_path / "u.db")


def test_rows_are_written_once_and_atomically(tmp_path):
    db = tmp_path / "s.db"
    run_study(db, "tiny", 2, 0, workers=1, trial=null_trial)
    with StudyDB(db) as store:
        n_links = len(store.links())
        row = store.trials()[0]
        with pytest.raises(sqlite3.IntegrityError):
            store.write_trial({"trial": row["trial"], "status": "ok"}, [])
        # a failing link insert rolls the whole trial back
        with pytest.raises(sqlite3.IntegrityError):
            store.write_trial(
                {"trial": 99, "status": "ok"},
                [{"link": 0, "i": 0, "j": 1}, {"link": 0, "i": 0, "j": 1}],
            )
        assert 99 not in store.finished() and len(store.links()) == n_links
        assert store.conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"


def test_mismatched_database_is_refused(tmp_path):
    db = tmp_path / "s.db"
    run_study(db, "tiny", 1, 3, workers=1, trial=null_trial)
    with pytest.raises(StudyMismatch, match=r"seed 3, not 4"):
        run_study(db, "tiny", 1, 4, workers=1, trial=null_trial)
    with pytest.raises(StudyMismatch, match="family 'tiny', not 'paper-small'"):
        run_study(db, "paper-small", 1, 3, workers=1, trial=null_trial)
    with pytest.raises(StudyMismatch, match="options"):
        run_study(db, "tiny", 1, 3, workers=1, trial=null_trial, options={"sleep": 0})
    other = tmp_path / "other.db"
    sqlite3.connect(other).execute("CREATE TABLE x (y)").connection.commit()
    r = CliRunner().invoke(
        main, ["study", "run", "--family", "tiny", "--n", "1", "--db", str(other)]
    )
    assert r.exit_code == 2
    assert r.stderr.count("\n") == 1 and "not a study database" in r.stderr
    r = CliRunner().invoke(
        main,
        [
            "study",
            "run",
            "--family",
            "tiny",
            "--n",
            "1",
            "--seed",
            "9",
            "--db",
            str(db),
        ],
    )
    assert r.exit_code == 2 and r.stderr.count("\n") == 1
    assert "made by another study configuration" in r.stderr

    with sqlite3.connect(db) as c:
        c.execute("PRAGMA user_version = 99")
    with pytest.raises(StudyMismatch, match="schema version 99"):
        run_study(db, "tiny", 1, 3, workers=1, trial=null_trial)


def test_dead_worker_is_retried_once_then_error(tmp_path):
    db = tmp_path / "s.db"
    r = run_study(
        db, "tiny", 4, 7, workers=2, trial=null_trial, options={"crash_robots": 2}
    )
    with StudyDB(db) as store:
        rows = store.trials()
    assert r.written == 4 and len(rows) == 4
    dead = [x for x in rows if x["status"] == "error"]
    ok = [x for x in rows if x["status"] == "ok"]
    assert dead and ok
    assert all(
        x["error"].startswith("worker died twice") and x["attempts"] == 2 for x in dead
    )
    assert all(x["attempts"] == 1 and x["n_robots"] == 3 for x in ok)


def test_trial_timeout_gives_an_error_row(tmp_path):
    db = tmp_path / "s.db"
    run_study(
        db,
        "tiny",
        3,
        7,
        workers=1,
        trial=null_trial,
        options={"hang_robots": 2},
        trial_timeout=0.5,
    )
    with StudyDB(db) as store:
        rows = store.trials()
    hung = [x for x in rows if x["n_robots"] == 2]
    assert hung and all(x["error"] == "timeout: trial exceeded 0.5 s" for x in hung)
    assert all(x["status"] == "ok" for x in rows if x["n_robots"] == 3)


SCRIPT = """
import sys
from analysis.study import null_trial, run_study
run_study(sys.argv[1], "tiny", int(sys.argv[2]), 5, workers=2, trial=null_trial,
          options={"sleep": float(sys.argv[3])})
"""


def wait_for_trials(db, n: int, timeout: float = 60.0) -> int:
    """Poll ``db`` (written by another process) until it holds ``n`` trial rows.

    Returns the last count seen (below ``n`` when ``timeout`` s ran out).
    """
    deadline = time.monotonic() + timeout
    done = 0
    while time.monotonic() < deadline and done < n:
        time.sleep(0.1)
        if db.exists():
            try:
                with sqlite3.connect(db, timeout=5) as c:
                    done = c.execute("SELECT count(*) FROM trials").fetchone()[0]
            except sqlite3.OperationalError:
                pass
    return done


def test_sigkill_then_resume_equals_uninterrupted(tmp_path):
    db = tmp_path / "killed.db"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.Popen(
        [sys.executable, "-c", SCRIPT, str(db), "20", "0.1"], cwd=ROOT, env=env
    )
    try:
        done = wait_for_trials(db, 5)
        assert 5 <= done < 20, done
        p.send_signal(signal.SIGKILL)
        p.wait(10)
    finally:
        if p.poll() is None:
            p.kill()
    with StudyDB(db) as store:
        kept = store.finished()
    assert 5 <= len(kept) < 20
    r = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(db), "20", "0.1"],
        cwd=ROOT,
        env=env,
        timeout=120,
    )
    assert r.returncode == 0
    run_study(
        tmp_path / "whole.db",
        "tiny",
        20,
        5,
        workers=2,
        trial=null_trial,
        options={"sleep": 0.1},
    )
    ta, la = comparable(db)
    tb, lb = comparable(tmp_path / "whole.db")
    assert [x["trial"] for x in ta] == list(range(20))
    assert ta == tb and la == lb


INTERRUPTIBLE = """
import sys
from analysis.study import null_trial, run_study
r = run_study(sys.argv[1], "tiny", 24, 5, workers=2, trial=null_trial,
              options={"sleep": 0.1})
print("interrupted" if r.interrupted else "done", r.written)
"""


def test_ctrl_c_stops_cleanly_and_keeps_rows(tmp_path):
    db = tmp_path / "s.db"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.Popen(
        [sys.executable, "-c", INTERRUPTIBLE, str(db)],
        cwd=ROOT,
        env=env,
        stdout=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group, like a terminal job
    )
    try:
        wait_for_trials(db, 3)
        os.killpg(p.pid, signal.SIGINT)  # Ctrl-C reaches the whole group
        out, _ = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 0
    state, written = out.split()
    assert state == "interrupted" and 3 <= int(written) < 24
    with StudyDB(db) as store:
        assert len(store.finished()) == int(written)
        assert all(r["status"] == "ok" for r in store.trials())
    r = run_study(
        db, "tiny", 24, 5, workers=2, trial=null_trial, options={"sleep": 0.1}
    )
    assert r.skipped == int(written) and r.total == 24


_floats = st.floats(allow_nan=False, allow_infinity=False)
_json = st.one_of(
    st.lists(_floats, max_size=4),
    st.dictionaries(st.text(max_size=5), st.integers(), max_size=3),
)


@settings(max_examples=30)
@given(
    row=st.fixed_dictionaries(
        {},
        optional={  # each column with the types the trial functions put there
            "verdict": st.none() | st.text(max_size=20),
            "min_range_margin": st.none() | _floats,
            "event_counts": st.none() | _json,
            "n_robots": st.none() | st.booleans() | st.integers(-(2**62), 2**62),
        },
    )
)
def test_rows_round_trip_through_sqlite(row):
    with tempfile.TemporaryDirectory() as d:
        with StudyDB(Path(d) / "s.db", StudyConfig("tiny", {}, 0)) as db:
            db.write_trial({"trial": 0, "status": "ok", **row}, [])
            (back,) = db.trials()
    for k, v in row.items():
        got = back[k]
        if isinstance(v, list | dict):
            assert json.loads(got) == v
        elif isinstance(v, bool):
            assert got == int(v)
        else:
            assert got == v
