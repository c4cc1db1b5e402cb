"""Pieces every ``swarmlink`` subcommand shares (re-exported by analysis.cli).

Exit statuses, the bad-input decorator and exception, the ``SCENARIO``
argument and ``--json`` option, the scenario loader and the JSON printer.
Subcommand modules (:mod:`analysis.cli`, :mod:`analysis._study.cli`) import
them from here, so neither imports the other's module for them.
"""

from __future__ import annotations

import functools
import json
import math
import os
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TypeVar

import click

from topo import InvalidWorldError, ScenarioError

from ._validate import one_line
from .scenario import Scenario, load_scenario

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
    "finite",
    "check_output_paths",
    "check_output_dir",
    "write_outputs",
]

EXIT_OK = 0
"""Success."""
EXIT_BAD_INPUT = 2
"""Bad input (invalid scenario, missing/unreadable file) or usage error."""
EXIT_FINDING = 3
"""A negative finding (``check``: verdict ``infeasible``)."""
EXIT_COUNTEREXAMPLE = 4
"""``check --simulate`` confirmed a counterexample to the conjecture."""

BAD_INPUT_ERRORS: tuple[type[Exception], ...] = (ScenarioError, InvalidWorldError)
"""Library errors that :func:`handle_errors` reports as bad input (exit 2)."""

F = TypeVar("F", bound=Callable[..., Any])


class BadInput(click.ClickException):
    """Bad input: printed as one ``Error: FIELD.PATH: reason`` line, exit 2."""

    exit_code = EXIT_BAD_INPUT

    def __init__(self, message: str) -> None:
        super().__init__(one_line(message))


def handle_errors(func: F) -> F:
    """Decorator: report :data:`BAD_INPUT_ERRORS` as :class:`BadInput` (exit 2)."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except BAD_INPUT_ERRORS as exc:
            raise BadInput(str(exc)) from None

    return wrapper  # type: ignore[return-value]


# No ``exists=True``: click would print a multi-line usage error; the loader
# reports a missing or unreadable file itself, in one line.
scenario_argument = click.argument(
    "scenario", metavar="SCENARIO", type=click.Path(path_type=Path)
)
"""Positional ``SCENARIO`` path (``.json``, ``.toml``; other suffixes: JSON)."""

json_option = click.option(
    "--json", "as_json", is_flag=True, help="Print one JSON object on stdout."
)
"""``--json`` flag, passed to the command as ``as_json``."""


def load(path: Path) -> Scenario:
    """Load a scenario for a subcommand; bad input raises :class:`BadInput`."""
    try:
        return load_scenario(path)
    except BAD_INPUT_ERRORS as exc:
        raise BadInput(str(exc)) from None


def emit_json(obj: Any) -> None:
    """Print ``obj`` as indented JSON on stdout (non-finite floats refused)."""
    click.echo(json.dumps(obj, indent=2, allow_nan=False))


def finite(
    ctx: click.Context, param: click.Parameter, value: float | None
) -> float | None:
    """Click callback: refuse NaN and infinities (``FloatRange`` lets NaN through).

    A usage error naming the option (exit 2).
    """
    if value is not None and not math.isfinite(value):
        raise click.BadParameter(f"must be finite, got {value}")
    return value


def check_output_paths(paths: Sequence[tuple[str, Path | None]]) -> None:
    """Refuse output paths that cannot be written, before any work is done.

    ``paths`` holds ``(option, path)`` pairs (``None``: not requested).  A
    path whose directory does not exist, or which is itself a directory,
    raises :class:`BadInput` naming the option (exit 2, nothing written).
    """
    for option, path in paths:
        if path is None:
            continue
        parent = path.parent if str(path.parent) else Path(".")
        if path.is_dir():
            raise BadInput(f"{option}: {path} is a directory")
        if not parent.is_dir():
            raise BadInput(f"{option}: directory {parent} does not exist")


def check_output_dir(option: str, path: Path | None) -> None:
    """Refuse an output directory that cannot be made, before any work is done.

    ``path`` (``None``: not requested) is either a directory or does not
    exist yet (it is created later, with its missing parents); a file in its
    place or in place of one of its parents raises :class:`BadInput` naming
    the option (exit 2, nothing written).
    """
    if path is None:
        return
    p = path
    while not p.exists() and p.parent != p:
        p = p.parent
    if not p.is_dir():
        raise BadInput(f"{option}: {p} is not a directory")


def write_outputs(
    items: Sequence[tuple[str, Path | None, Callable[[Path], Any]]],
) -> None:
    """Write every requested output, or none of them.

    ``items`` holds ``(option, path, writer)``; ``writer(tmp)`` writes the
    output to a temporary file next to ``path`` with the same suffix (the
    writers choose the format by suffix).  Once all writers have succeeded
    the temporary files replace their targets; if one fails (``OSError`` or
    ``ValueError``), every temporary file is removed, no target is touched,
    and :class:`BadInput` names the option (exit 2).
    """
    done: list[tuple[Path, Path]] = []
    try:
        for option, path, writer in items:
            if path is None:
                continue
            fd, name = tempfile.mkstemp(
                prefix=f".{path.name}.", suffix=path.suffix, dir=path.parent or "."
            )
            os.close(fd)
            tmp = Path(name)
            done.append((tmp, path))
            try:
                writer(tmp)
            except (OSError, ValueError) as exc:
                raise BadInput(f"{option}: {exc}") from None
        for tmp, path in done:
            os.replace(tmp, path)
    except OSError as exc:  # mkstemp or replace
        raise BadInput(f"output: {exc}") from None
    finally:
        for tmp, _ in done:
            tmp.unlink(missing_ok=True)
