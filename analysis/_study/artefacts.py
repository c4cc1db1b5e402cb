"""Counterexample files: write a study's confirmed ones; search and shrink.

For each confirmed counterexample (a ``covered`` trial whose run and ``dt/2``
rerun both fail) :func:`write_counterexamples` writes the scenario file, a
figure and an animation of the margin-mode run (:mod:`analysis.plot`;
``figures=False`` writes the scenario files only).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from .. import plot, simulation
from ..families import Family, sample_scenario
from ..scenario import Scenario, save_scenario
from .shrink import confirmed_counterexample, shrink
from .storage import StudyDB

__all__ = ["write_counterexamples", "search", "write_figures"]


def write_figures(scenario: Scenario, stem: Path) -> list[Path]:
    """Figure (``stem.png``) and animation (``stem.gif``) of the margin run.

    Returns the files written: both, or none for a scenario whose links do
    not hold at the start (it has no run).  Drawn headless (Agg figures).

    Examples
    --------
    >>> import tempfile
    >>> from analysis.families import sample_scenario
    >>> stem = Path(tempfile.mkdtemp()) / "t0"
    >>> [p.suffix for p in write_figures(sample_scenario("tiny", 0, 0), stem)]
    ['.png', '.gif']
    """
    from matplotlib.figure import Figure

    try:
        res = simulation.simulate(scenario, mode="margin")
    except simulation.LinksBrokenAtStart:
        return []
    fig = Figure(figsize=(6, 6))
    ax = fig.add_subplot()
    plot.plot_run(res, scenario, ax=ax)
    ax.set_title(f"{stem.name}: {res.outcome}")
    png = stem.with_suffix(".png")
    fig.savefig(png, dpi=110)
    gif = plot.animate(res, scenario, stem.with_suffix(".gif"))
    return [png, Path(gif)]


def _confirmed_trials(db: StudyDB) -> list[int]:
    rows = db.conn.execute(
        "SELECT trial FROM trials WHERE status = 'ok' AND verdict = 'covered' "
        "AND confirmed = 1 ORDER BY trial"
    )
    return [r[0] for r in rows]


def _family_of(db: StudyDB) -> tuple[Family, int]:
    import json

    st = db.study()
    params = json.loads(st["params"])
    tuples = {k: tuple(v) if isinstance(v, list) else v for k, v in params.items()}
    return Family(**tuples), int(st["seed"])


def write_counterexamples(
    db: str | os.PathLike, out: str | os.PathLike, *, figures: bool = True
) -> list[dict[str, Any]]:
    """Write every confirmed counterexample of study ``db`` into ``out``.

    ``figures=False`` writes the scenario files only (no run, no plots).

    Returns
    -------
    list of dict
        Per counterexample: ``trial`` and ``files`` (scenario JSON first).

    Examples
    --------
    >>> import os, tempfile
    >>> from analysis._study.execute import run_study
    >>> from analysis._study.trial import null_trial
    >>> d = tempfile.mkdtemp()
    >>> opts = {"planted_robots": 3}  # fake confirmed counterexamples
    >>> _ = run_study(os.path.join(d, "s.db"), "tiny", 2, 0, workers=1,
    ...               trial=null_trial, options=opts)
    >>> got = write_counterexamples(os.path.join(d, "s.db"), d, figures=False)
    >>> [(g["trial"], g["files"][0].name) for g in got]
    [(1, 'tiny-seed0-trial1.json')]
    """
    with StudyDB(db) as store:  # a bad database: nothing created
        family, seed = _family_of(store)
        trials = _confirmed_trials(store)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for t in trials:
        s = sample_scenario(family, seed, t)
        stem = out / f"{family.name}-seed{seed}-trial{t}"
        path = stem.with_suffix(".json")
        save_scenario(s, path)
        figs = write_figures(s, stem) if figures else []
        written.append({"trial": t, "files": [path, *figs]})
    return written


def search(
    family: Family,
    budget: int,
    seed: int,
    out: str | os.PathLike,
    *,
    workers: int | None = None,
    progress: bool = False,
    predicate=confirmed_counterexample,
    trial=None,
    options: dict[str, Any] | None = None,
) -> list[dict[str, Any]]:
    """Sample ``budget`` trials, shrink every confirmed counterexample.

    The trials run as a (resumable) study in ``out/search.db``.  Each
    covered, confirmed counterexample is written as ``trial-I.json`` and,
    shrunk with :func:`analysis._study.shrink.shrink` under ``predicate``,
    as ``trial-I-minimal.json``.  ``trial`` and ``options`` are passed to
    :func:`analysis.study.run_study` (default: the conjecture trial).

    Returns
    -------
    list of dict
        Per counterexample: ``trial``, ``original``, ``minimal`` (paths),
        ``robots``, ``links``, ``obstacles`` (of the minimal one), ``steps``.

    Examples
    --------
    >>> import tempfile
    >>> from analysis.families import get_family
    >>> from analysis._study.trial import null_trial
    >>> found = search(get_family("tiny"), 2, 0, tempfile.mkdtemp(), workers=1,
    ...                predicate=lambda s: s.world.n_obstacles >= 1,
    ...                trial=null_trial, options={"planted_robots": 3})
    >>> [(f["trial"], f["robots"], f["obstacles"]) for f in found]
    [(1, 1, 1)]
    """
    from .execute import run_study

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    db = out / "search.db"
    run_study(
        db,
        family,
        budget,
        seed,
        workers=workers,
        progress=progress,
        trial=trial,
        options=options,
    )
    with StudyDB(db) as store:
        trials = _confirmed_trials(store)
    found = []
    for t in trials:
        s = sample_scenario(family, seed, t)
        orig = out / f"trial-{t}.json"
        save_scenario(s, orig)
        if not predicate(s):  # not reproducible: keep the original only
            continue
        r = shrink(s, predicate)
        m = r.scenario
        mini = out / f"trial-{t}-minimal.json"
        save_scenario(m, mini)
        found.append(
            {
                "trial": t,
                "original": orig,
                "minimal": mini,
                "robots": m.n_robots,
                "links": len(m.links),
                "obstacles": m.world.n_obstacles,
                "steps": len(r.steps),
            }
        )
    return found
