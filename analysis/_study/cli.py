"""``swarmlink study``: run, report, sample, counterexamples, search."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from .._clikit import (
    EXIT_FINDING,
    BadInput,
    check_output_dir,
    check_output_paths,
    emit_json,
    finite,
    handle_errors,
)
from ..families import FAMILIES, SamplingError, get_family, sample_scenario
from ..scenario import save_scenario
from .storage import StudyMismatch

__all__ = ["study"]


def _remove_db(db: Path) -> None:
    """Remove a study database and its SQLite side files (WAL, shared memory)."""
    for suffix in ("", "-wal", "-shm", "-journal"):
        Path(f"{db}{suffix}").unlink(missing_ok=True)


def _family(name: str):
    try:
        return get_family(name)
    except ValueError as exc:
        raise BadInput(f"--family: {exc}") from None


_family_option = click.option(
    "--family",
    required=True,
    metavar="NAME",
    help=f"Scenario family ({', '.join(FAMILIES)}).",
)
_seed_option = click.option(
    "--seed",
    type=click.IntRange(min=0, max=2**63 - 1),  # an SQLite INTEGER
    default=0,
    show_default=True,
    help="Study seed: scenario i comes from SeedSequence([seed, i]).",
)


@click.group()
def study() -> None:
    """Monte Carlo studies of the conjecture (Sect. V) on scenario families.

    \b
    Exit status: 0 done; 1 internal error; 2 bad input or usage (also a
    database made by another study configuration); 3 (search) no
    counterexample found.
    """


@study.command("run")
@_family_option
@click.option(
    "--n", "n", type=click.IntRange(min=0), required=True, help="Trials 0..N-1."
)
@_seed_option
@click.option(
    "--db", type=click.Path(path_type=Path), required=True, help="SQLite file."
)
@click.option(
    "--workers",
    type=click.IntRange(min=1),
    default=None,
    help="Local worker processes [default: all cores].",
)
@click.option(
    "--scheduler",
    metavar="tcp://HOST:PORT",
    default=None,
    help="Run on an existing Dask distributed cluster.",
)
@click.option(
    "--trial-timeout",
    type=click.FloatRange(min=0, min_open=True, max=1e9),  # setitimer's range
    default=None,
    callback=finite,
    help="Wall-clock limit per trial, seconds (then an error row).",
)
@click.option("--paper-mode", is_flag=True, help="Also record a paper-mode run.")
@click.option(
    "--progress/--no-progress",
    default=None,
    help="Progress bar on stderr [default: when stderr is a terminal].",
)
@handle_errors
def run_cmd(
    family, n, seed, db, workers, scheduler, trial_timeout, paper_mode, progress
):
    """Run trials 0..N-1 of a study into DB (resumes; a larger N extends).

    Finished trials are skipped, so rerunning the same command resumes a
    killed run and a larger --n extends the study.  A database made with
    another family, parameters, seed, options or schema is refused (exit 2).
    Ctrl-C stops cleanly; every finished trial is kept.

    \b
    Example:
      swarmlink study run --family paper-small --n 1000 --seed 1 --db ps.db
      swarmlink study run --family tiny --n 200 --db t.db --scheduler tcp://10.0.0.5:8786
    """
    from .execute import SchedulerUnavailable, run_study

    if workers is not None and scheduler is not None:
        raise BadInput("--workers: not with --scheduler")
    check_output_paths([("--db", db)])
    fam = _family(family)
    created = not db.exists()
    if progress is None:
        progress = sys.stderr.isatty()
    options = {"paper_mode": True} if paper_mode else {}
    try:
        r = run_study(
            db,
            fam,
            n,
            seed,
            workers=workers,
            scheduler=scheduler,
            options=options,
            trial_timeout=trial_timeout,
            progress=progress,
        )
    except (StudyMismatch, SchedulerUnavailable) as exc:
        if created:  # e.g. no scheduler: leave no empty study behind
            _remove_db(db)
        raise BadInput(str(exc)) from None
    state = "interrupted" if r.interrupted else "done"
    click.echo(
        f"{state}: {r.written} trials written ({r.errors} errors), {r.skipped} already "
        f"there, {r.total}/{n} in {db} ({r.seconds:.1f} s)"
    )
    if r.interrupted:
        sys.exit(130)


@study.command("report")
@click.argument(
    "dbs", nargs=-1, required=True, type=click.Path(path_type=Path), metavar="DB..."
)
@click.option(
    "--json", "as_json", is_flag=True, help="Print one JSON object on stdout."
)
@click.option(
    "--plots",
    type=click.Path(path_type=Path),
    default=None,
    metavar="DIR",
    help="Write outcome and margin plots (PNG) to DIR.",
)
@handle_errors
def report_cmd(dbs, as_json, plots):
    """Summarise studies: verdicts, failure rates with exact 99% bounds, splits.

    \b
    Example:
      swarmlink study report ps.db --plots figs/
      swarmlink study report ps.db pl.db --json
    """
    from .report import format_report, report_plots, study_report

    check_output_dir("--plots", plots)
    try:
        rep = study_report(*dbs)
        paths = report_plots(dbs, plots) if plots is not None else []
    except StudyMismatch as exc:
        raise BadInput(str(exc)) from None
    if as_json:
        emit_json(rep)
    else:
        click.echo(format_report(rep))
    for p in paths:
        click.echo(f"wrote {p}", err=as_json)


@study.command("sample")
@_family_option
@_seed_option
@click.option(
    "--index", type=click.IntRange(min=0), required=True, help="Scenario index."
)
@click.option(
    "-o",
    "--output",
    type=click.Path(path_type=Path),
    required=True,
    help="Scenario file to write (JSON).",
)
@handle_errors
def sample_cmd(family, seed, index, output):
    """Write scenario INDEX of a study (byte for byte the same every time).

    \b
    Example:
      swarmlink study sample --family paper-small --seed 1 --index 17 -o s17.json
      swarmlink check s17.json --simulate
    """
    check_output_paths([("--output", output)])
    try:
        s = sample_scenario(_family(family), seed, index)
    except SamplingError as exc:
        raise BadInput(f"--family: {exc}") from None
    try:
        save_scenario(s, output)
    except (OSError, ValueError) as exc:
        raise BadInput(f"--output: {exc}") from None
    click.echo(f"wrote {output}")


@study.command("counterexamples")
@click.argument("db", type=click.Path(path_type=Path))
@click.option("--out", type=click.Path(path_type=Path), required=True, metavar="DIR")
@click.option(
    "--figures/--no-figures",
    default=True,
    show_default=True,
    help="Also write a figure (PNG) and an animation (GIF) of each run.",
)
@handle_errors
def counterexamples_cmd(db, out, figures):
    """Write every confirmed counterexample of DB: scenario, figure, animation.

    \b
    Example:
      swarmlink study counterexamples ps.db --out cex/
    """
    from .artefacts import write_counterexamples

    check_output_dir("--out", out)
    try:
        written = write_counterexamples(db, out, figures=figures)
    except StudyMismatch as exc:
        raise BadInput(str(exc)) from None
    for item in written:
        click.echo(f"trial {item['trial']}: {' '.join(str(p) for p in item['files'])}")
    click.echo(f"{len(written)} confirmed counterexample(s) written to {out}")


@study.command("search")
@_family_option
@click.option(
    "--budget", type=click.IntRange(min=1), required=True, help="Trials to sample."
)
@_seed_option
@click.option("--out", type=click.Path(path_type=Path), required=True, metavar="DIR")
@click.option(
    "--workers",
    type=click.IntRange(min=1),
    default=None,
    help="Local worker processes for the sampling [default: all cores].",
)
@handle_errors
def search_cmd(family, budget, seed, out, workers):
    """Look for confirmed counterexamples and shrink each to a minimal one.

    Runs BUDGET trials (a resumable study in DIR/search.db), then shrinks
    every covered, confirmed counterexample: fewest robots, links and
    obstacles, then simplest coordinates, each step re-checked.  Writes
    DIR/trial-I.json and DIR/trial-I-minimal.json and prints the replay
    command.  Exit 0 when one was found, 3 when none.

    \b
    Example:
      swarmlink study search --family gauntlet --budget 500 --out found/
    """
    from .artefacts import search

    fam = _family(family)
    check_output_dir("--out", out)
    try:
        found = search(
            fam, budget, seed, out, workers=workers, progress=sys.stderr.isatty()
        )
    except StudyMismatch as exc:  # DIR/search.db of another configuration
        raise BadInput(str(exc)) from None
    for f in found:
        click.echo(
            f"trial {f['trial']}: {f['robots']} robots, {f['links']} links, "
            f"{f['obstacles']} obstacles after {f['steps']} shrink steps"
        )
        click.echo(f"  replay: swarmlink check {f['minimal']} --simulate")
    if not found:
        click.echo(f"no confirmed counterexample in {budget} trials")
        sys.exit(EXIT_FINDING)
