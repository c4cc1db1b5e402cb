"""SQLite storage of a study: the ``study``, ``trials`` and ``links`` tables.

The coordinator is the only writer.  Each trial (its ``trials`` row and its
``links`` rows) is written in one ``BEGIN IMMEDIATE ... COMMIT`` transaction
in WAL mode, so a reader or a killed run sees a trial completely or not at
all; ``trials.trial`` is the primary key, so a row can never be written
twice.
"""

from __future__ import annotations

import json
import math
import os
import sqlite3
from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

from topo import SwarmlinkError

__all__ = [
    "SCHEMA_VERSION",
    "TRIAL_COLUMNS",
    "LINK_COLUMNS",
    "BOOKKEEPING_COLUMNS",
    "StudyConfig",
    "StudyMismatch",
    "StudyDB",
    "package_version",
    "canonical_json",
]

SCHEMA_VERSION = 2
"""Version of the table layout below (also ``PRAGMA user_version``).

2: the per-link infeasibility rule (``own_infeasible_steps``,
``joint_infeasible_on_covered``; ``links.own_infeasible_count``).
"""

TRIAL_COLUMNS: dict[str, str] = {
    "trial": "INTEGER PRIMARY KEY",
    "status": "TEXT NOT NULL",  # "ok" or "error"
    "error": "TEXT",
    "scenario_hash": "TEXT",
    "n_robots": "INTEGER",
    "n_links": "INTEGER",
    "n_obstacles": "INTEGER",
    "n_cycles": "INTEGER",
    "ks": "TEXT",
    "k_max": "REAL",
    "verdict": "TEXT",
    "reasons": "TEXT",
    "checks": "TEXT",
    "flow_same_side": "TEXT",
    "covered_links": "INTEGER",
    "outcome": "TEXT",
    "sim_time": "REAL",
    "reached": "INTEGER",
    "event_counts": "TEXT",
    "min_range_margin": "REAL",
    "min_los_margin": "REAL",
    "min_robot_distance": "REAL",
    "shortened_steps": "INTEGER",
    "infeasible_steps": "INTEGER",
    "own_infeasible_steps": "INTEGER",
    "infeasible_on_covered": "TEXT",
    "joint_infeasible_on_covered": "TEXT",
    "same_side": "TEXT",
    "candidate": "INTEGER",
    "rerun_outcome": "TEXT",
    "confirmed": "INTEGER",
    "paper_outcome": "TEXT",
    "sample_seconds": "REAL",
    "report_seconds": "REAL",
    "simulate_seconds": "REAL",
    "rerun_seconds": "REAL",
    "paper_seconds": "REAL",
    "trial_seconds": "REAL",
    "trial_cpu_seconds": "REAL",
    "worker": "TEXT",
    "host": "TEXT",
    "attempts": "INTEGER",
    "finished_at": "TEXT",
}
"""Columns of ``trials`` (one row per scenario index) and their SQL types."""

LINK_COLUMNS: dict[str, str] = {
    "trial": "INTEGER NOT NULL REFERENCES trials(trial)",
    "link": "INTEGER NOT NULL",
    "i": "INTEGER NOT NULL",
    "j": "INTEGER NOT NULL",
    "covered": "INTEGER",
    "hypotheses": "TEXT",
    "flow_same_side": "TEXT",
    "lost": "INTEGER",
    "both_reached": "INTEGER",
    "failed": "INTEGER",
    "rerun_failed": "INTEGER",
    "confirmed": "INTEGER",
    "min_range_margin": "REAL",
    "min_los_margin": "REAL",
    "active_count": "INTEGER",
    "infeasible_count": "INTEGER",
    "own_infeasible_count": "INTEGER",
    "same_side": "INTEGER",
}
"""Columns of ``links`` (one row per trial and desired link)."""

BOOKKEEPING_COLUMNS = ("worker", "host", "attempts", "finished_at")
"""Columns that depend on where and when a trial ran (with ``*_seconds``)."""


class StudyMismatch(SwarmlinkError, ValueError):
    """The database belongs to another study configuration or schema."""


def package_version() -> str:
    """The installed swarmlink version (``"unknown"`` when not installed).

    Examples
    --------
    >>> package_version().count(".") >= 1 or package_version() == "unknown"
    True
    """
    try:
        return version("swarmlink")
    except PackageNotFoundError:  # pragma: no cover - source checkout
        return "unknown"


def canonical_json(obj: Any) -> str:
    """Compact JSON with sorted keys; non-finite floats become null.

    Examples
    --------
    >>> canonical_json({"b": 1.5, "a": [float("inf"), 2]})
    '{"a":[null,2],"b":1.5}'
    """
    return json.dumps(_finite(obj), sort_keys=True, separators=(",", ":"))


def _finite(obj: Any) -> Any:
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {str(k): _finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite(v) for v in obj]
    if hasattr(obj, "item") and callable(obj.item):  # numpy scalar
        return _finite(obj.item())
    return obj


@dataclass(frozen=True)
class StudyConfig:
    """What defines a study: rows are comparable only within one config.

    Parameters
    ----------
    family : str
    params : dict
        The family's parameters (:meth:`analysis.families.Family.params`).
    seed : int
    options : dict
        Trial options (e.g. ``paper_mode``).
    trial_function : str
        ``module:qualname`` of the trial function.
    package_version, schema_version
        Filled in automatically.

    Examples
    --------
    >>> c = StudyConfig("tiny", {"n_robots": [2, 3]}, 1, {}, "m:f")
    >>> c.schema_version
    2
    """

    family: str
    params: dict[str, Any]
    seed: int
    options: dict[str, Any] = field(default_factory=dict)
    trial_function: str = ""
    package_version: str = field(default_factory=package_version)
    schema_version: int = SCHEMA_VERSION

    def row(self) -> dict[str, Any]:
        """The ``study`` table row (JSON columns as canonical text)."""
        return {
            "family": self.family,
            "params": canonical_json(self.params),
            "seed": int(self.seed),
            "options": canonical_json(self.options),
            "trial_function": self.trial_function,
            "package_version": self.package_version,
            "schema_version": int(self.schema_version),
        }


_STUDY_COLUMNS = (
    "family",
    "params",
    "seed",
    "options",
    "trial_function",
    "package_version",
    "schema_version",
)


def _ddl() -> list[str]:
    trials = ", ".join(f'"{c}" {t}' for c, t in TRIAL_COLUMNS.items())
    links = ", ".join(f'"{c}" {t}' for c, t in LINK_COLUMNS.items())
    study = ", ".join(
        f"{c} {'INTEGER' if c in ('seed', 'schema_version') else 'TEXT'} NOT NULL"
        for c in _STUDY_COLUMNS
    )
    return [
        f"CREATE TABLE study (id INTEGER PRIMARY KEY CHECK (id = 1), {study}, "
        "created_at TEXT NOT NULL)",
        f"CREATE TABLE trials ({trials})",
        f"CREATE TABLE links ({links}, PRIMARY KEY (trial, link))",
        f"PRAGMA user_version = {SCHEMA_VERSION}",
    ]


class StudyDB:
    """A study database, opened for writing (coordinator) or reading.

    Parameters
    ----------
    path : str or os.PathLike
    config : StudyConfig, optional
        When given, the database is created if missing, and refused with
        :class:`StudyMismatch` if it holds another configuration.  Without
        it, the database must exist (read-only use).

    Examples
    --------
    >>> import tempfile, os
    >>> d = tempfile.mkdtemp()
    >>> c = StudyConfig("tiny", {}, 1, {}, "m:f")
    >>> db = StudyDB(os.path.join(d, "s.db"), c)
    >>> db.write_trial({"trial": 0, "status": "ok"}, [])
    >>> db.finished() == {0}
    True
    >>> db.close()
    """

    def __init__(self, path: str | os.PathLike, config: StudyConfig | None = None):
        self.path = Path(path)
        if self.path.exists() and not self.path.is_file():
            raise StudyMismatch(f"db: {self.path}: not a file")
        if config is None and not self.path.exists():
            raise StudyMismatch(f"db: {self.path}: no such study database")
        self.conn = sqlite3.connect(self.path, isolation_level=None, timeout=30)
        try:
            self._open(config)
        except BaseException:
            self.conn.close()
            raise

    def _open(self, config: StudyConfig | None) -> None:
        c = self.conn
        try:
            tables = {
                r[0]
                for r in c.execute("SELECT name FROM sqlite_master WHERE type='table'")
            }
        except sqlite3.DatabaseError as exc:
            raise StudyMismatch(
                f"db: {self.path}: not a study database ({exc})"
            ) from None
        if not tables:
            if config is None:
                raise StudyMismatch(f"db: {self.path}: empty, not a study database")
            c.execute("PRAGMA journal_mode=WAL")
            c.execute("BEGIN IMMEDIATE")
            for stmt in _ddl():
                c.execute(stmt)
            row = config.row()
            cols = ", ".join(row) + ", id, created_at"
            marks = ", ".join("?" for _ in row)
            c.execute(
                f"INSERT INTO study ({cols}) VALUES ({marks}, 1, datetime('now'))",
                list(row.values()),
            )
            c.execute("COMMIT")
        elif not {"study", "trials", "links"} <= tables:
            raise StudyMismatch(f"db: {self.path}: not a study database")
        c.execute("PRAGMA journal_mode=WAL")
        c.execute("PRAGMA synchronous=NORMAL")
        (uv,) = c.execute("PRAGMA user_version").fetchone()
        if uv != SCHEMA_VERSION:
            raise StudyMismatch(
                f"db: {self.path}: schema version {uv}, this swarmlink writes {SCHEMA_VERSION}"
            )
        stored = self.study()
        if config is not None:
            want = config.row()
            for key in _STUDY_COLUMNS:
                if stored[key] != want[key]:
                    raise StudyMismatch(
                        f"db: {self.path}: made by another study configuration "
                        f"({key} {_short(stored[key])}, not {_short(want[key])})"
                    )

    # ---------------------------------------------------------------- reads
    def study(self) -> dict[str, Any]:
        """The ``study`` row as a dict (JSON columns as text)."""
        cur = self.conn.execute("SELECT * FROM study WHERE id = 1")
        names = [d[0] for d in cur.description]
        row = cur.fetchone()
        if row is None:
            raise StudyMismatch(f"db: {self.path}: study table is empty")
        return dict(zip(names, row, strict=True))

    def finished(self) -> set[int]:
        """Indices of the trials that have a row."""
        return {r[0] for r in self.conn.execute("SELECT trial FROM trials")}

    def trials(self) -> list[dict[str, Any]]:
        """Every ``trials`` row as a dict, by trial index."""
        return self._rows("SELECT * FROM trials ORDER BY trial")

    def links(self) -> list[dict[str, Any]]:
        """Every ``links`` row as a dict, by (trial, link)."""
        return self._rows("SELECT * FROM links ORDER BY trial, link")

    def _rows(self, sql: str) -> list[dict[str, Any]]:
        cur = self.conn.execute(sql)
        names = [d[0] for d in cur.description]
        return [dict(zip(names, r, strict=True)) for r in cur]

    # --------------------------------------------------------------- writes
    def write_trial(self, row: dict[str, Any], links: list[dict[str, Any]]) -> None:
        """Insert one trial and its link rows in one transaction.

        Raises ``sqlite3.IntegrityError`` (and writes nothing) if the trial
        already has a row.  Unknown keys are refused with ``KeyError``.
        """
        c = self.conn
        trow = _check(row, TRIAL_COLUMNS, "trials")
        c.execute("BEGIN IMMEDIATE")
        try:
            _insert(c, "trials", trow)
            for lk in links:
                _insert(
                    c,
                    "links",
                    _check({"trial": row["trial"], **lk}, LINK_COLUMNS, "links"),
                )
            c.execute("COMMIT")
        except BaseException:
            c.execute("ROLLBACK")
            raise

    def close(self) -> None:
        """Close the connection (the WAL is checkpointed by SQLite)."""
        self.conn.close()

    def __enter__(self) -> StudyDB:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _short(x: Any) -> str:
    s = repr(x)
    return s if len(s) <= 60 else s[:57] + "..."


def _check(row: dict[str, Any], columns: dict[str, str], table: str) -> dict[str, Any]:
    bad = set(row) - set(columns)
    if bad:
        raise KeyError(f"{table}: unknown column(s) {sorted(bad)}")
    return {k: _sql_value(v) for k, v in row.items()}


def _sql_value(v: Any) -> Any:
    if v is None or isinstance(v, str | int):
        return int(v) if isinstance(v, bool) else v
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if hasattr(v, "item"):
        return _sql_value(v.item())
    return canonical_json(v)


def _insert(c: sqlite3.Connection, table: str, row: dict[str, Any]) -> None:
    cols = ", ".join(f'"{k}"' for k in row)
    marks = ", ".join("?" for _ in row)
    c.execute(f"INSERT INTO {table} ({cols}) VALUES ({marks})", list(row.values()))
