"""Command-line interface: ``swarmlink`` (a click group).

Subcommands only adapt arguments for library calls (``validate``,
``graph``, ``cycles``, ``check``, ``simulate`` and the ``study`` group).
Their shared pieces:

* :data:`scenario_argument`, :data:`json_option` - option decorators;
* :func:`handle_errors` - turns bad input into exit status 2 with one line on
  stderr and no traceback;
* :func:`load` - load a scenario or fail with :class:`BadInput`;
* :func:`emit_json` - print a JSON object on stdout;
* :func:`check_output_paths`, :func:`write_outputs` - refuse unwritable
  output paths before the work, and write every output or none.

They live in :mod:`analysis._clikit` (so that subcommand modules such as
:mod:`analysis._study.cli` need not import this one) and are re-exported here.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import click

from ._clikit import (
    BAD_INPUT_ERRORS,
    EXIT_BAD_INPUT,
    EXIT_COUNTEREXAMPLE,
    EXIT_FINDING,
    EXIT_OK,
    BadInput,
    check_output_paths,
    emit_json,
    finite,
    handle_errors,
    json_option,
    load,
    scenario_argument,
    write_outputs,
)
from ._study.cli import study
from ._validate import MAX_MAGNITUDE, one_line
from .scenario import Scenario
from .summary import cycles_summary, graph_summary

__all__ = [
    "EXIT_OK",
    "EXIT_BAD_INPUT",
    "EXIT_FINDING",
    "EXIT_COUNTEREXAMPLE",
    "BAD_INPUT_ERRORS",
    "BadInput",
    "handle_errors",
    "scenario_argument",
    "json_option",
    "load",
    "emit_json",
    "main",
]


F = TypeVar("F", bound=Callable[..., Any])


def _format_graph(name: str, g: dict[str, Any]) -> str:
    lines = [
        f"{name} at {g['at']}: {g['n_robots']} robots, {len(g['edges'])} edges, "
        f"{g['n_desired']} desired links (rho_max {g['rho_max']:g})",
        f"{'i':>4} {'j':>4} {'distance':>10} {'clearance':>10}  desired",
    ]
    for e in g["edges"]:
        c = "inf" if e["clearance"] is None else f"{e['clearance']:.4f}"
        lines.append(
            f"{e['i']:>4} {e['j']:>4} {e['distance']:>10.4f} {c:>10}  "
            f"{'yes' if e['desired'] else 'no'}"
        )
    if not g["broken"]:
        lines.append(f"all {g['n_desired']} desired links hold")
    else:
        lines.append(f"{len(g['broken'])} desired link(s) do NOT hold:")
        for b in g["broken"]:
            lines.append(
                f"{b['i']:>4} {b['j']:>4} {b['distance']:>10.4f}  "
                f"BROKEN: {', '.join(b['reasons'])}"
            )
    return "\n".join(lines)


def _print_summary(
    scenario: Path,
    as_json: bool,
    summarize: Callable[[Scenario], dict[str, Any]],
    fmt: Callable[[str, dict[str, Any]], str],
) -> None:
    """Load SCENARIO and print ``summarize(s)``: JSON, or ``fmt(file name, it)``."""
    summary = summarize(load(scenario))
    if as_json:
        emit_json(summary)
    else:
        click.echo(fmt(scenario.name, summary))


def _file_option(flag: str, dest: str, help: str) -> Callable[[F], F]:
    """An optional output ``FILE`` option, passed as ``dest`` (None: not given)."""
    return click.option(
        flag,
        dest,
        type=click.Path(path_type=Path, dir_okay=False),
        default=None,
        help=help,
    )


@click.group()
@click.version_option(package_name="swarmlink")
def main() -> None:
    """swarmlink: keep a swarm's wireless links among obstacles.

    Scenario files are JSON or TOML (schema swarmlink.scenario/1); see the
    README for the format.

    \b
    Exit status:
      0  success
      1  internal error (a bug: please report it)
      2  bad input (invalid scenario, missing or unreadable file) or bad
         usage; one line on stderr names the field and the reason
      3  negative finding (simulate: outcome other than success, or a link
         of G* broken at the start; check: verdict infeasible)
      4  check --simulate confirmed a counterexample
    """


@main.command()
@scenario_argument
@handle_errors
def validate(scenario: Path) -> None:
    """Check SCENARIO: schema and geometry.

    Prints "ok: N robots, M links, K obstacles" and exits 0, or prints one
    line "Error: FIELD.PATH: reason" on stderr and exits 2.

    \b
    Example:
      swarmlink validate examples/fig7.json
    """
    s = load(scenario)
    click.echo(
        f"ok: {s.n_robots} robots, {len(s.links)} links, "
        f"{s.world.n_obstacles} obstacles"
    )


@main.command()
@scenario_argument
@click.option(
    "--at",
    type=click.Choice(["start", "goal"]),
    default="start",
    show_default=True,
    help="Robot positions to use.",
)
@json_option
@handle_errors
def graph(scenario: Path, at: str, as_json: bool) -> None:
    """Print the communication graph of SCENARIO at its start or goal.

    One row per edge (range and line of sight hold): robots i < j, distance,
    clearance (smallest distance from the link to an obstacle) and whether it
    is a desired link; then every desired link that does not hold, with the
    reason (range, line of sight).  A broken desired link is reported, not an
    error: the exit status is still 0.

    \b
    Example:
      swarmlink graph examples/fig7.json --at goal
      swarmlink graph examples/fig8.json --json
    """
    _print_summary(scenario, as_json, lambda s: graph_summary(s, at), _format_graph)


def _format_cycles(name: str, r: dict[str, Any]) -> str:
    if not r["checked"]:
        return f"{name}: cycles not checked: {r['reason']}"
    lines = [f"{name}: {r['message']}"]
    for c in r["cycles"]:
        verdict = "ok" if c["conjugate"] else "NOT conjugate"
        lines.append(
            f"  cycle {c['index']} (robots {'-'.join(map(str, c['robots']))}): "
            f"start {c['word_start_text']}, goal {c['word_goal_text']}  {verdict}"
        )
    lines.append(
        f"Remark 3.1 (all cycles trivial): {'yes' if r['all_cycles_trivial'] else 'no'}"
    )
    lines.append(
        f"necessary condition (simultaneous conjugacy): {'holds' if r['necessary'] else 'FAILS'}"
    )
    if r["witness"] is not None:
        w = r["witness"]
        lines.append(
            f"  witness: component {w['component']}, cycles {w['cycles']} ({w['kind']})"
        )
    return "\n".join(lines)


@main.command()
@scenario_argument
@json_option
@handle_errors
def cycles(scenario: Path, as_json: bool) -> None:
    """Check that the cycles of G* keep their homotopy class (Fig. 2).

    Each fundamental cycle of G* is read as a free-group word at the start and
    at the goal.  Prints each word, Remark 3.1's sufficient condition (every
    cycle null-homotopic at both ends) and the necessary condition (the start
    and goal tuples are simultaneously conjugate; when it fails, a minimal
    failing set of cycles is named).  A failed condition is a finding: the
    exit status is still 0.

    \b
    Example:
      swarmlink cycles examples/fig8.json --json
    """
    _print_summary(scenario, as_json, cycles_summary, _format_cycles)


@main.command()
@scenario_argument
@json_option
@click.option(
    "--simulate",
    is_flag=True,
    help="Also run the simulator (margin mode) and look for a counterexample.",
)
@click.option(
    "--k-intervals",
    "k_intervals",
    is_flag=True,
    help="Also compute each robot's valid k intervals (slower).",
)
@_file_option(
    "--plot",
    "plot_file",
    "Draw the world, G*, cycles and offending separatrices to FILE.",
)
@handle_errors
def check(
    scenario: Path,
    as_json: bool,
    simulate: bool,
    k_intervals: bool,
    plot_file: Path | None,
) -> None:
    """Report whether SCENARIO can be solved and is covered.

    Runs every check (links at start and goal, homotopy of G*'s cycles,
    Remark 3.1, connectivity, navigation-function validity, separatrix
    crossings, convex obstacles, same side of the descents) and prints a
    verdict: covered (the conjecture predicts success), open (a hypothesis
    fails; the reasons name it) or infeasible (the certificate is named).

    \b
    Exit status:
      0  verdict covered or open
      3  verdict infeasible
      4  --simulate confirmed a counterexample to the conjecture
      2  bad input or usage

    \b
    Example:
      swarmlink check examples/fig7.json
      swarmlink check examples/fig2_infeasible.json --json
      swarmlink check examples/split.json --simulate --plot split.png
    """
    from .report import feasibility_report

    s = load(scenario)
    check_output_paths([("--plot", plot_file)])
    rep = feasibility_report(s, simulate=simulate, k_intervals=k_intervals)
    if plot_file is not None:
        _save_report_plot(rep, s, plot_file)
    if as_json:
        emit_json(rep.to_dict())
    else:
        click.echo(rep.format(scenario.name))
    if rep.counterexample:
        raise SystemExit(EXIT_COUNTEREXAMPLE)
    if rep.verdict == "infeasible":
        raise SystemExit(EXIT_FINDING)


@main.command()
@scenario_argument
@_file_option("--out", "out_file", "Save the run: .json (swarmlink.run/1) or .npz.")
@_file_option(
    "--plot",
    "plot_file",
    "Draw the trajectories with snapshots to FILE (PNG, PDF, SVG).",
)
@_file_option(
    "--animate",
    "anim_file",
    "Write an animation: .gif (Pillow) or .mp4 (imageio-ffmpeg).",
)
@click.option("--mode", type=click.Choice(["margin", "paper"]), default=None)
@click.option("--method", type=click.Choice(["paper", "goal_closest"]), default=None)
@click.option(
    "--coupling", type=click.Choice(["cooperative", "one_sided"]), default=None
)
@click.option(
    "--dt",
    type=click.FloatRange(min=0, min_open=True, max=MAX_MAGNITUDE),
    default=None,
    callback=finite,
)
@click.option(
    "--max-time",
    "max_time",
    type=click.FloatRange(min=0, min_open=True, max=MAX_MAGNITUDE),
    default=None,
    callback=finite,
)
@json_option
@handle_errors
def simulate(
    scenario: Path,
    out_file: Path | None,
    plot_file: Path | None,
    anim_file: Path | None,
    mode: str | None,
    method: str | None,
    coupling: str | None,
    dt: float | None,
    max_time: float | None,
    as_json: bool,
) -> None:
    """Simulate SCENARIO with the certified control law.

    Prints the outcome, the simulated time, events by kind, the minimum
    margins and the number of shortened steps (--json: one object).  Options
    override the scenario's control keys.  Sphere worlds only.

    \b
    Exit status:
      0  outcome success
      3  any other outcome (link_lost, blocked, stalled, timeout), or a
         link of G* that does not hold at the start (one line names it)
      2  bad input or usage (e.g. a polygon obstacle)

    \b
    Example:
      swarmlink simulate examples/fig7.json --plot run.png --animate run.gif
      swarmlink simulate examples/fig8.json --mode paper --json
    """
    from .simulation import LinksBrokenAtStart
    from .simulation import simulate as run_simulation

    s = load(scenario)
    _check_step(s, dt, max_time)
    check_output_paths(
        [("--out", out_file), ("--plot", plot_file), ("--animate", anim_file)]
    )
    _check_animation_suffix(anim_file)
    try:
        r = run_simulation(
            s,
            mode=mode,
            method=method,
            coupling=coupling,
            dt=dt,
            max_time=max_time,
            progress=True,
        )
    except LinksBrokenAtStart as exc:
        click.echo(f"Error: {one_line(str(exc))}", err=True)
        raise SystemExit(EXIT_FINDING) from None
    except ValueError as exc:
        raise BadInput(str(exc)) from None
    _write_outputs(r, s, out_file, plot_file, anim_file)
    if as_json:
        emit_json(r.summary())
    else:
        click.echo(r.format(scenario.name))
    if r.outcome != "success":
        raise SystemExit(EXIT_FINDING)


def _write_outputs(r: Any, s: Scenario, out_file, plot_file, anim_file) -> None:
    """Save a run, its plot and its animation: all of them or none (exit 2)."""
    items: list = [("--out", out_file, r.save)]
    if plot_file is not None or anim_file is not None:
        _use_agg()
        from .plot import animate, plot_run

        items.append(("--plot", plot_file, lambda p: _save_figure(plot_run(r, s), p)))
        items.append(("--animate", anim_file, lambda p: animate(r, s, p)))
    write_outputs(items)


def _save_report_plot(rep: Any, s: Scenario, path: Path) -> None:
    """Draw :func:`analysis.plot.plot_report` to ``path`` (bad path: exit 2)."""
    _use_agg()
    from .plot import plot_report

    write_outputs([("--plot", path, lambda p: _save_figure(plot_report(rep, s), p))])


def _check_step(s: Scenario, dt: float | None, max_time: float | None) -> None:
    """Refuse ``--dt`` / ``--max-time`` with ``dt > max_time`` (exit 2).

    The same rule as the scenario's ``control.dt``, for the values in effect.
    """
    step = s.control.dt if dt is None else dt
    limit = s.control.max_time if max_time is None else max_time
    if step > limit:
        option = "--dt" if dt is not None else "--max-time"
        raise BadInput(f"{option}: dt {step!r} exceeds max_time {limit!r}")


def _check_animation_suffix(path: Path | None) -> None:
    """Refuse an --animate path of the wrong format before the run (exit 2)."""
    if path is None:
        return
    from .plot import animation_format

    try:
        animation_format(path)
    except ValueError as exc:
        raise BadInput(f"--animate: {exc}") from None


def _use_agg() -> None:
    """Select matplotlib's non-interactive Agg backend (before drawing)."""
    import matplotlib

    matplotlib.use("Agg")


def _save_figure(ax: Any, path: Path) -> None:
    """Save the figure of ``ax`` to ``path`` (130 dpi, tight) and close it."""
    import matplotlib.pyplot as plt

    try:
        ax.figure.savefig(path, dpi=130, bbox_inches="tight")
    finally:
        plt.close(ax.figure)


main.add_command(study)
