"""Monte Carlo studies of the conjecture (Sect. V): public entry points.

A study runs the trial function (default: feasibility report, margin-mode
simulation, ``dt/2`` confirmation) on scenarios ``0 .. n-1`` of a family
(:mod:`analysis.families`) and stores one row per trial in SQLite; see the
README section "Studies" for the tables and how to read the report.

The pieces live in :mod:`analysis._study` (storage, trial, execute, stats,
report, shrink, artefacts, cli).
"""

from __future__ import annotations

from ._study.artefacts import search, write_counterexamples
from ._study.execute import StudyRun, TrialSpec, run_one, run_study
from ._study.report import format_report, report_plots, study_report
from ._study.shrink import ShrinkResult, confirmed_counterexample, shrink
from ._study.stats import clopper_pearson, rate_summary, zero_failure_upper
from ._study.storage import (
    BOOKKEEPING_COLUMNS,
    LINK_COLUMNS,
    SCHEMA_VERSION,
    TRIAL_COLUMNS,
    StudyConfig,
    StudyDB,
    StudyMismatch,
)
from ._study.trial import conjecture_trial, null_trial

__all__ = [
    "run_study",
    "StudyRun",
    "TrialSpec",
    "run_one",
    "conjecture_trial",
    "null_trial",
    "study_report",
    "format_report",
    "report_plots",
    "clopper_pearson",
    "zero_failure_upper",
    "rate_summary",
    "shrink",
    "ShrinkResult",
    "confirmed_counterexample",
    "search",
    "write_counterexamples",
    "StudyDB",
    "StudyConfig",
    "StudyMismatch",
    "SCHEMA_VERSION",
    "TRIAL_COLUMNS",
    "LINK_COLUMNS",
    "BOOKKEEPING_COLUMNS",
]
