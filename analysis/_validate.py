"""Schema helpers for scenario files: typed field access with exact error paths.

Every check raises :class:`topo.ScenarioError` whose ``field`` is the dotted
path of the offending value (``robots[2].start[0]``) and whose ``reason`` is a
short, single-line text.  Nothing here executes code from the input: values
come from :mod:`json` or :mod:`tomllib` and are only inspected.

This module is private; :mod:`analysis.scenario` is the public face.
"""

from __future__ import annotations

import json
import math
import os
import re
import stat
import tomllib
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from topo import ScenarioError

__all__ = [
    "MAX_BYTES",
    "MAX_DEPTH",
    "MAX_MAGNITUDE",
    "DuplicateKeyDict",
    "check_depth",
    "check_keys",
    "check_real",
    "child",
    "index",
    "get_int",
    "get_list",
    "get_mapping",
    "get_number",
    "get_point",
    "get_points",
    "get_string",
    "one_line",
    "parse_text",
    "read_limited",
]

MAX_BYTES = 32 * 1024 * 1024
"""Largest scenario file accepted, in bytes (32 MiB)."""

MAX_DEPTH = 32
"""Deepest nesting of arrays/objects accepted (the document itself is level 1)."""

MAX_MAGNITUDE = 1e12
"""Largest magnitude of any number in a scenario.

Far beyond any real workspace, and far below where squared lengths or the
navigation functions' powers overflow (about 1e150).
"""

_PLAIN = (int, float)  # exact types: bool is excluded on purpose
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def one_line(text: str) -> str:
    """Collapse ``text`` to a single line (error messages must be one line)."""
    return " ".join(str(text).split())


def child(parent: str, key: str) -> str:
    """Dotted path of ``key`` under ``parent`` (odd keys are quoted)."""
    if not isinstance(key, str) or not _IDENT.match(key):
        part = f"[{key!r}]"
        return f"{parent}{part}" if parent else part
    return f"{parent}.{key}" if parent else key


def index(parent: str, i: int) -> str:
    """Path of item ``i`` of the list at ``parent``."""
    return f"{parent}[{i}]"


def _type_name(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, int):
        return "integer"
    if isinstance(value, float):
        return "number"
    if isinstance(value, str):
        return "string"
    if isinstance(value, list):
        return "array"
    if isinstance(value, Mapping):
        return "object"
    return type(value).__name__


class DuplicateKeyDict(dict):
    """A dict built from JSON pairs that remembers keys given more than once."""

    duplicates: tuple[str, ...] = ()


def _pairs_hook(pairs: list[tuple[str, Any]]) -> DuplicateKeyDict:
    out = DuplicateKeyDict()
    dups = []
    for k, v in pairs:
        if k in out:
            dups.append(k)
        out[k] = v
    out.duplicates = tuple(dups)
    return out


def check_keys(
    d: Mapping, path: str, required: Iterable[str], optional: Iterable[str] = ()
) -> None:
    """Reject duplicate, unknown and missing keys of the object at ``path``.

    Unknown keys are reported before missing ones, in document order.
    """
    required = tuple(required)
    allowed = required + tuple(optional)
    for k in getattr(d, "duplicates", ()):
        raise ScenarioError(child(path, k), "duplicate key")
    for k in d:
        if k not in allowed:
            raise ScenarioError(
                child(path, k), f"unknown key (expected one of: {', '.join(allowed)})"
            )
    for k in required:
        if k not in d:
            raise ScenarioError(child(path, k), "missing")


def get_mapping(value: Any, path: str) -> Mapping:
    """``value`` as an object (dict), else a wrong-type error."""
    if not isinstance(value, Mapping):
        raise ScenarioError(
            path or "(document)", f"expected an object, got {_type_name(value)}"
        )
    return value


def get_list(value: Any, path: str, *, min_len: int = 0, what: str = "items") -> list:
    """``value`` as an array of at least ``min_len`` items (``what`` names them)."""
    if not isinstance(value, list):
        raise ScenarioError(path, f"expected an array, got {_type_name(value)}")
    if len(value) < min_len:
        raise ScenarioError(path, f"needs at least {min_len} {what}, got {len(value)}")
    return value


def get_string(value: Any, path: str) -> str:
    """``value`` as a string."""
    if not isinstance(value, str):
        raise ScenarioError(path, f"expected a string, got {_type_name(value)}")
    return value


def get_number(
    value: Any,
    path: str,
    *,
    positive: bool = False,
    nonnegative: bool = False,
    unit: bool = False,
) -> float:
    """``value`` as a finite float; bools are not numbers.

    ``positive`` requires ``> 0``, ``nonnegative`` ``>= 0`` and ``unit`` the
    closed interval ``[0, 1]``.
    """
    if isinstance(value, np.generic) and not isinstance(value, np.bool_):
        value = value.item()
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ScenarioError(path, f"expected a number, got {_type_name(value)}")
    try:
        x = float(value)
    except OverflowError:
        raise ScenarioError(path, "number too large") from None
    return check_real(x, path, positive=positive, nonnegative=nonnegative, unit=unit)


def check_real(
    x: float,
    path: str,
    *,
    positive: bool = False,
    nonnegative: bool = False,
    unit: bool = False,
) -> float:
    """Range checks shared by the loader and direct construction."""
    if not math.isfinite(x):
        raise ScenarioError(path, f"must be finite, got {x}")
    if abs(x) > MAX_MAGNITUDE:
        raise ScenarioError(
            path, f"must be at most {MAX_MAGNITUDE:g} in magnitude, got {x!r}"
        )
    if positive and not x > 0:
        raise ScenarioError(path, f"must be positive, got {x!r}")
    if nonnegative and not x >= 0:
        raise ScenarioError(path, f"must be non-negative, got {x!r}")
    if unit and not 0 <= x <= 1:
        raise ScenarioError(path, f"must be in [0, 1], got {x!r}")
    return x


def get_int(value: Any, path: str) -> int:
    """``value`` as an integer (bools and floats such as ``1.0`` are rejected)."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise ScenarioError(path, f"expected an integer, got {_type_name(value)}")
    return int(value)


def get_point(value: Any, path: str) -> tuple[float, float]:
    """``value`` as an ``[x, y]`` pair of finite numbers (at most ``MAX_MAGNITUDE``)."""
    if type(value) is list and len(value) == 2:
        x, y = value
        # Fast path (no path strings built): two plain finite floats/ints.
        if type(x) in _PLAIN and type(y) in _PLAIN:
            try:
                fx, fy = float(x), float(y)
            except OverflowError:
                pass
            else:
                if abs(fx) <= MAX_MAGNITUDE and abs(fy) <= MAX_MAGNITUDE:
                    return fx, fy  # NaN fails the test: checked below
    if not isinstance(value, list):
        raise ScenarioError(path, f"expected [x, y], got {_type_name(value)}")
    if len(value) != 2:
        raise ScenarioError(path, f"expected [x, y], got {len(value)} item(s)")
    return (get_number(value[0], index(path, 0)), get_number(value[1], index(path, 1)))


def get_points(
    value: Any, path: str, *, min_len: int, what: str = "points"
) -> np.ndarray:
    """``value`` as an ``(n, 2)`` float array of at least ``min_len`` points."""
    items = get_list(value, path, min_len=min_len, what=what)
    return np.array(
        [get_point(p, index(path, i)) for i, p in enumerate(items)], dtype=float
    ).reshape(-1, 2)


def _trail_path(trail: tuple | None) -> str:
    keys = []
    while trail is not None:
        trail, key = trail
        keys.append(key)
    path = ""
    for key in reversed(keys):
        path = index(path, key) if isinstance(key, int) else child(path, key)
    return path


def check_depth(doc: Any, limit: int = MAX_DEPTH) -> None:
    """Reject arrays/objects nested deeper than ``limit`` (iterative, no recursion).

    The document itself is level 1.  The error names the path of the first
    container found beyond the limit (in document order).
    """
    # Each entry: (container, its depth, trail); a trail is a linked list
    # ``(parent_trail, key)`` so paths are only spelled out on failure.
    stack: list[tuple[Any, int, tuple | None]] = [(doc, 1, None)]
    while stack:
        node, depth, trail = stack.pop()
        if isinstance(node, Mapping):
            items = list(node.items())
        elif isinstance(node, list):
            items = list(enumerate(node))
        else:
            continue
        if depth > limit:
            raise ScenarioError(
                _trail_path(trail) or "(document)", f"nested deeper than {limit} levels"
            )
        stack.extend(
            (x, depth + 1, (trail, k))
            for k, x in reversed(items)
            if type(x) not in _PLAIN and type(x) is not str
        )


def _json_bracket_depth(text: str) -> int:
    """Deepest ``[``/``{`` nesting of JSON text, ignoring string contents.

    Vectorized over the sparse positions of quotes, backslashes and brackets:
    a ``"`` opens or closes a string unless an odd number of backslashes
    precedes it, and brackets inside strings are not counted.  (UTF-8
    continuation bytes never equal these ASCII codes.)
    """
    buf = np.frombuffer(text.encode("utf-8", "surrogatepass"), dtype=np.uint8)
    quotes = np.flatnonzero(buf == ord('"'))
    bs = np.flatnonzero(buf == ord("\\"))
    if len(bs) and len(quotes):
        # Start of the backslash run holding each backslash.
        new_run = np.r_[True, np.diff(bs) != 1]
        run_start = bs[np.maximum.accumulate(np.where(new_run, np.arange(len(bs)), 0))]
        k = np.searchsorted(bs, quotes - 1)
        hit = (k < len(bs)) & (bs[np.minimum(k, len(bs) - 1)] == quotes - 1)
        n_bs = np.where(hit, quotes - run_start[np.minimum(k, len(bs) - 1)], 0)
        quotes = quotes[n_bs % 2 == 0]
    opens = np.flatnonzero((buf == ord("[")) | (buf == ord("{")))
    closes = np.flatnonzero((buf == ord("]")) | (buf == ord("}")))
    where = np.concatenate([opens, closes])
    step = np.concatenate(
        [np.ones(len(opens), np.int64), -np.ones(len(closes), np.int64)]
    )
    outside = np.searchsorted(quotes, where) % 2 == 0  # even number of quotes before
    order = np.argsort(where[outside], kind="stable")
    return int(np.cumsum(step[outside][order]).max(initial=0))


def _value_error(fmt: str, exc: ValueError) -> str:
    return one_line(f"not valid {fmt}: {str(exc).split(';')[0]}")


def parse_text(text: str, fmt: str) -> Any:
    """Parse scenario text as ``"json"`` or ``"toml"``; never executes code.

    JSON ``NaN``/``Infinity`` parse to floats and are rejected later by the
    finiteness checks, with the field's path.  Duplicate JSON keys are kept
    on the result (:class:`DuplicateKeyDict`) and rejected by
    :func:`check_keys`.
    """
    if fmt == "json":
        if _json_bracket_depth(text) > MAX_DEPTH:
            raise ScenarioError("file", f"nested deeper than {MAX_DEPTH} levels")
        try:
            return json.loads(text, object_pairs_hook=_pairs_hook)
        except json.JSONDecodeError as exc:
            raise ScenarioError(
                "file",
                f"not valid JSON: {exc.msg} (line {exc.lineno}, column {exc.colno})",
            ) from None
        except RecursionError:
            raise ScenarioError(
                "file", f"nested deeper than {MAX_DEPTH} levels"
            ) from None
        except ValueError as exc:  # e.g. an integer literal over 4300 digits
            raise ScenarioError("file", _value_error("JSON", exc)) from None
    if fmt == "toml":
        try:
            return tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ScenarioError("file", one_line(f"not valid TOML: {exc}")) from None
        except RecursionError:
            raise ScenarioError(
                "file", f"nested deeper than {MAX_DEPTH} levels"
            ) from None
        except ValueError as exc:
            raise ScenarioError("file", _value_error("TOML", exc)) from None
    raise ValueError(f"unknown scenario format {fmt!r} (expected 'json' or 'toml')")


def _size(n: int) -> str:
    mib = 1024 * 1024
    return f"{n // mib} MiB" if n % mib == 0 else f"{n} bytes"


def read_limited(path: str | os.PathLike, limit: int = MAX_BYTES) -> str:
    """Read a regular file as UTF-8, refusing it if it is over ``limit`` bytes.

    The size is checked with ``stat`` before reading, and again while reading
    (at most ``limit + 1`` bytes are read), so a growing file cannot slip by.
    """
    p = Path(path)
    try:
        st = os.stat(p)
    except OSError as exc:
        raise ScenarioError(
            "file", one_line(f"cannot read {str(p)!r}: {exc.strerror}")
        ) from None
    if stat.S_ISDIR(st.st_mode):
        raise ScenarioError("file", f"{str(p)!r} is a directory")
    if not stat.S_ISREG(st.st_mode):
        raise ScenarioError("file", f"{str(p)!r} is not a regular file")
    if st.st_size > limit:
        raise ScenarioError("file", f"larger than {_size(limit)} ({st.st_size} bytes)")
    try:
        with open(p, "rb") as fh:
            data = fh.read(limit + 1)
    except OSError as exc:
        raise ScenarioError(
            "file", one_line(f"cannot read {str(p)!r}: {exc.strerror}")
        ) from None
    if len(data) > limit:
        raise ScenarioError("file", f"larger than {_size(limit)}")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError("file", f"not valid UTF-8 (byte {exc.start})") from None
