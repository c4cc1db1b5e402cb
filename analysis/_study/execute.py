"""Running a study's trials: one trial, a local process pool, a Dask cluster.

Workers compute rows; the coordinator (the process that called
:func:`run_study`) is the only one that writes to the database.

* :func:`run_one` samples scenario ``index`` and runs the trial function on
  it, turning any exception (and the ``--trial-timeout`` alarm) into an
  ``error`` row.  It is all a worker does, locally or on Dask.
* The local pool is a set of worker processes (``forkserver`` with swarmlink
  preloaded, else ``spawn``), one trial in flight each, started with
  BLAS/OpenMP pinned to one thread.  A worker that dies (or hangs
  past the hard deadline and is killed) loses only its trial in flight, which
  is retried once on a fresh worker and then recorded as an ``error`` row.
* On Dask, trials are submitted to an existing scheduler with a bounded
  window; a killed worker's task is rescheduled by Dask itself
  (``distributed.scheduler.allowed-failures``) and then recorded as an
  ``error`` row.
"""

from __future__ import annotations

import contextlib
import datetime
import multiprocessing as mp
import os
import signal
import socket
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from multiprocessing.connection import wait
from typing import Any

from topo import SwarmlinkError

from .._validate import one_line
from ..families import Family, get_family, sample_scenario, scenario_hash
from .storage import StudyConfig, StudyDB

__all__ = [
    "TrialSpec",
    "TrialTimeout",
    "SchedulerUnavailable",
    "run_one",
    "scenario_columns",
    "run_study",
    "StudyRun",
    "THREAD_ENV",
]

THREAD_ENV = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "BLIS_NUM_THREADS": "1",
    "VECLIB_MAXIMUM_THREADS": "1",
    "NUMEXPR_NUM_THREADS": "1",
}
"""Environment that pins BLAS and OpenMP to one thread in every worker."""

HARD_GRACE = 5.0
"""Seconds past ``trial_timeout`` after which a local worker is killed."""

_HOST = socket.gethostname()

TrialFunction = Callable[[Any, dict[str, Any]], dict[str, Any]]


class SchedulerUnavailable(SwarmlinkError, ConnectionError):
    """The Dask scheduler given with ``--scheduler`` cannot be reached."""


class TrialTimeout(BaseException):
    """Raised inside a trial by the wall-clock alarm (not an ``Exception``)."""


@dataclass(frozen=True)
class TrialSpec:
    """Everything a worker needs to run any trial of a study (picklable).

    Parameters
    ----------
    family : Family
    seed : int
    trial : callable
        ``trial(scenario, options) -> dict`` of ``trials`` columns plus
        ``"links"``: a list of ``links`` rows (without ``trial``).  Must be a
        module-level function (it is pickled by name).
    options : dict
    timeout : float or None
        Wall-clock limit of one trial, seconds.
    """

    family: Family
    seed: int
    trial: TrialFunction
    options: dict[str, Any] = field(default_factory=dict)
    timeout: float | None = None


def _qualname(fn: Callable) -> str:
    return f"{fn.__module__}:{fn.__qualname__}"


@contextlib.contextmanager
def _alarm(seconds: float | None) -> Iterator[None]:
    """SIGALRM-based wall-clock limit (only in a main thread on POSIX)."""
    usable = (
        seconds is not None
        and hasattr(signal, "setitimer")
        and threading.current_thread() is threading.main_thread()
    )
    if not usable:
        yield
        return

    def fire(signum, frame):
        raise TrialTimeout

    old = signal.signal(signal.SIGALRM, fire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def scenario_columns(scenario) -> dict[str, Any]:
    """The ``trials`` columns that describe the scenario itself.

    Examples
    --------
    >>> s = sample_scenario("tiny", 0, 0)
    >>> c = scenario_columns(s)
    >>> c["n_robots"] == s.n_robots, len(c["scenario_hash"])
    (True, 64)
    """
    ks = [float(k) for k in scenario.robot_k]
    return {
        "scenario_hash": scenario_hash(scenario),
        "n_robots": scenario.n_robots,
        "n_links": len(scenario.links),
        "n_obstacles": scenario.world.n_obstacles,
        "n_cycles": len(scenario.links) - scenario.n_robots + 1,
        "ks": ks,
        "k_max": max(ks),
    }


def _now() -> str:
    return datetime.datetime.now(datetime.UTC).isoformat(timespec="milliseconds")


def error_row(index: int, message: str, **extra: Any) -> dict[str, Any]:
    """An ``error`` row for trial ``index``."""
    return {
        "trial": index,
        "status": "error",
        "error": one_line(message),
        "host": _HOST,
        "finished_at": _now(),
        **extra,
    }


def run_one(
    spec: TrialSpec, index: int, worker: str = ""
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Sample scenario ``index`` and run the trial on it; never raises.

    Returns
    -------
    (row, links)
        ``row`` has ``status`` ``"ok"`` or ``"error"`` (with ``error``: the
        exception's type and message, or the timeout).

    Examples
    --------
    >>> from analysis._study.trial import null_trial
    >>> spec = TrialSpec(get_family("tiny"), 0, null_trial)
    >>> row, links = run_one(spec, 3)
    >>> row["status"], len(links) == row["n_links"]
    ('ok', True)
    """
    t0, c0 = time.perf_counter(), time.process_time()
    row: dict[str, Any] = {"trial": index, "status": "ok"}
    links: list[dict[str, Any]] = []
    try:
        with _alarm(spec.timeout):
            scenario = sample_scenario(spec.family, spec.seed, index)
            row.update(scenario_columns(scenario))
            row["sample_seconds"] = time.perf_counter() - t0
            out = dict(spec.trial(scenario, spec.options))
        links = list(out.pop("links", []))
        row.update(out)
    except TrialTimeout:
        keep = {k: row[k] for k in row if k != "status"}
        row = error_row(index, f"timeout: trial exceeded {spec.timeout:g} s", **keep)
        links = []
    except Exception as exc:  # a failing trial is a finding, not a crash
        keep = {k: row[k] for k in row if k != "status"}
        row = error_row(index, f"{type(exc).__name__}: {exc}", **keep)
        links = []
    row["trial_seconds"] = time.perf_counter() - t0
    row["trial_cpu_seconds"] = time.process_time() - c0
    row.update(worker=worker, host=_HOST, finished_at=_now())
    return row, links


# ------------------------------------------------------------ local pool


@contextlib.contextmanager
def _pinned_env() -> Iterator[None]:
    old = {k: os.environ.get(k) for k in THREAD_ENV}
    os.environ.update(THREAD_ENV)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _worker_main(conn, spec: TrialSpec, name: str) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the coordinator handles Ctrl-C
    while True:
        try:
            index = conn.recv()
        except (EOFError, OSError):
            return
        if index is None:
            return
        result = run_one(spec, index, name)
        try:
            conn.send(result)
        except (BrokenPipeError, OSError):
            return


class _Worker:
    def __init__(self, ctx, spec: TrialSpec, name: str) -> None:
        parent, child = ctx.Pipe()
        self.name = name
        self.proc = ctx.Process(
            target=_worker_main, args=(child, spec, name), name=name, daemon=True
        )
        with _pinned_env():
            self.proc.start()
        child.close()
        self.conn = parent
        self.index: int | None = None
        self.started = 0.0

    def give(self, index: int) -> None:
        self.index, self.started = index, time.monotonic()
        self.conn.send(index)

    def stop(self) -> None:
        with contextlib.suppress(OSError, BrokenPipeError):
            if self.index is None:
                self.conn.send(None)
        self.proc.join(0.5 if self.index is None else 0)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join(5)
        self.conn.close()


def _context():
    """``forkserver`` with swarmlink preloaded (fast worker start), else spawn.

    The fork server is started (once per process) inside :func:`_pinned_env`,
    so it and every worker forked from it have BLAS/OpenMP pinned.
    """
    if "forkserver" in mp.get_all_start_methods():
        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload(["analysis", "analysis._study.execute"])
        return ctx
    return mp.get_context("spawn")  # pragma: no cover - not POSIX


def _run_local(spec, todo, n_workers, emit, attempts) -> None:
    ctx = _context()
    queue = deque(todo)
    serial = iter(range(10**9))
    pool: list[_Worker] = []

    def fresh() -> _Worker:
        return _Worker(ctx, spec, f"local-{next(serial)}")

    def feed(w: _Worker) -> None:
        if queue:
            i = queue.popleft()
            attempts[i] += 1
            w.give(i)

    hard = None if spec.timeout is None else spec.timeout + HARD_GRACE
    try:
        pool = [fresh() for _ in range(max(1, min(n_workers, len(queue))))]
        for w in pool:
            feed(w)
        while any(w.index is not None for w in pool):
            busy = [w for w in pool if w.index is not None]
            ready = wait([w.conn for w in busy] + [w.proc.sentinel for w in busy], 0.5)
            for k, w in enumerate(pool):
                if w.index is None:
                    continue
                got = None
                if w.conn in ready or w.proc.sentinel in ready:
                    try:
                        if w.conn.poll():
                            got = w.conn.recv()
                    except (EOFError, OSError):
                        got = None
                    if got is not None:
                        w.index = None
                        emit(got)
                        feed(w)
                        continue
                    # the worker died with its trial in flight
                    i, code = w.index, w.proc.exitcode
                    w.proc.join(1)
                    code = w.proc.exitcode if code is None else code
                    w.index = None
                    w.stop()
                    if attempts[i] < 2:
                        queue.appendleft(i)
                    else:
                        emit(
                            (error_row(i, f"worker died twice (exit code {code})"), [])
                        )
                    pool[k] = fresh()
                    feed(pool[k])
                elif hard is not None and time.monotonic() - w.started > hard:
                    i = w.index
                    w.stop()
                    emit(
                        (
                            error_row(
                                i,
                                f"timeout: trial exceeded {spec.timeout:g} s (worker killed)",
                            ),
                            [],
                        )
                    )
                    pool[k] = fresh()
                    feed(pool[k])
    finally:
        for w in pool:
            w.stop()


# ------------------------------------------------------------------ Dask


def _dask_task(spec: TrialSpec, index: int):
    try:
        from distributed import get_worker

        name = get_worker().address
    except Exception:  # pragma: no cover - not on a worker
        name = "dask"
    return run_one(spec, index, name)


def _run_dask(spec, todo, address, emit, attempts) -> None:
    try:
        from distributed import Client
        from distributed import wait as dwait
    except ImportError:  # pragma: no cover - optional extra
        raise RuntimeError(
            "--scheduler needs dask.distributed: pip install 'swarmlink[dask]'"
        ) from None
    try:
        client = Client(address, timeout=10)
    except (OSError, TimeoutError, ValueError) as exc:
        raise SchedulerUnavailable(
            f"--scheduler: cannot connect to {address}: {exc}"
        ) from None
    try:
        nthreads = max(1, sum(client.nthreads().values()))
        window = nthreads if spec.timeout is not None else 2 * nthreads
        queue = deque(todo)
        inflight: dict[Any, tuple[int, float]] = {}

        def feed() -> None:
            while queue and len(inflight) < window:
                i = queue.popleft()
                attempts[i] += 1
                f = client.submit(_dask_task, spec, i, pure=False)
                inflight[f] = (i, time.monotonic())

        feed()
        while inflight:
            try:
                done, _ = dwait(
                    list(inflight), timeout=0.5, return_when="FIRST_COMPLETED"
                )
            except TimeoutError:
                done = set()
            for f in done:
                i, _t = inflight.pop(f)
                try:
                    emit(f.result())
                except Exception as exc:
                    emit((error_row(i, f"dask: {type(exc).__name__}: {exc}"), []))
            if spec.timeout is not None:
                now = time.monotonic()
                for f, (i, t) in list(inflight.items()):
                    if now - t > spec.timeout + HARD_GRACE:
                        f.cancel()
                        del inflight[f]
                        emit(
                            (
                                error_row(
                                    i,
                                    f"timeout: trial exceeded {spec.timeout:g} s (cancelled)",
                                ),
                                [],
                            )
                        )
            feed()
    finally:
        with contextlib.suppress(Exception):
            client.cancel(list(inflight) if "inflight" in locals() else [])
        client.close()


# ---------------------------------------------------------------- driver


@dataclass
class StudyRun:
    """What one call of :func:`run_study` did.

    ``total`` rows exist for ``range(n)`` after the call unless
    ``interrupted``; ``written`` of them were written now, ``skipped`` were
    already there, ``errors`` of the new ones are ``error`` rows.
    """

    db: str
    n: int
    written: int = 0
    skipped: int = 0
    errors: int = 0
    interrupted: bool = False
    seconds: float = 0.0

    @property
    def total(self) -> int:
        """Rows in ``range(n)`` now."""
        return self.written + self.skipped


def run_study(
    db: str | os.PathLike,
    family: Family | str,
    n: int,
    seed: int = 0,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    trial: TrialFunction | None = None,
    options: dict[str, Any] | None = None,
    trial_timeout: float | None = None,
    progress: bool = False,
) -> StudyRun:
    """Run (or resume, or extend) a study of ``n`` trials into ``db``.

    Parameters
    ----------
    db : path
        SQLite file; created if missing, refused with
        :class:`StudyMismatch` if it holds another configuration.
    family : Family or str
    n : int
        Trials ``0 .. n-1``; those already in ``db`` are skipped.
    seed : int
        Study seed: scenario ``i`` comes from ``SeedSequence([seed, i])``.
    workers : int, optional
        Local processes (default: all cores).
    scheduler : str, optional
        ``tcp://HOST:PORT`` of a Dask scheduler; overrides ``workers``.
    trial : callable, optional
        The trial function (default :func:`analysis._study.trial.conjecture_trial`).
    options : dict, optional
        Trial options, part of the study configuration.
    trial_timeout : float, optional
        Wall-clock limit per trial, seconds.
    progress : bool
        Show a progress bar (tqdm) with rate and time left on stderr.

    Returns
    -------
    StudyRun
        A Ctrl-C (``KeyboardInterrupt``) stops the run cleanly: finished rows
        are kept and ``interrupted`` is set.

    Examples
    --------
    >>> import os, tempfile
    >>> from analysis._study.trial import null_trial
    >>> path = os.path.join(tempfile.mkdtemp(), "s.db")
    >>> r = run_study(path, "tiny", 3, seed=1, workers=1, trial=null_trial)
    >>> r.written, run_study(path, "tiny", 3, seed=1, workers=1, trial=null_trial).skipped
    (3, 3)
    """
    if n < 0:
        raise ValueError(f"n must be >= 0, got {n}")
    fam = get_family(family) if isinstance(family, str) else family
    if trial is None:
        from .trial import conjecture_trial as trial
    options = dict(options or {})
    config = StudyConfig(fam.name, fam.params(), int(seed), options, _qualname(trial))
    spec = TrialSpec(fam, int(seed), trial, options, trial_timeout)
    t0 = time.perf_counter()
    store = StudyDB(db, config)
    run = StudyRun(str(db), n)
    try:
        have = store.finished()
        todo = [i for i in range(n) if i not in have]
        run.skipped = n - len(todo)
        attempts: dict[int, int] = {i: 0 for i in todo}
        bar = _progress(progress, n, run.skipped)

        def emit(result) -> None:
            row, links = result
            row["attempts"] = attempts.get(row["trial"], 1)
            store.write_trial(row, links)
            run.written += 1
            run.errors += row["status"] == "error"
            if bar is not None:
                bar.update(1)
                if run.errors:
                    bar.set_postfix(errors=run.errors, refresh=False)

        try:
            if not todo:
                pass
            elif scheduler is not None:
                _run_dask(spec, todo, scheduler, emit, attempts)
            else:
                _run_local(spec, todo, workers or _cores(), emit, attempts)
        except KeyboardInterrupt:
            run.interrupted = True
        finally:
            if bar is not None:
                bar.close()
    finally:
        store.close()
    run.seconds = time.perf_counter() - t0
    return run


def _cores() -> int:
    """Cores this process may run on (its CPU affinity), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def _progress(enabled: bool, total: int, initial: int):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(
        total=total,
        initial=initial,
        unit="trial",
        file=sys.stderr,
        dynamic_ncols=True,
        smoothing=0.1,
    )
