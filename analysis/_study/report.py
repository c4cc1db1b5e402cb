"""The study report: counts, failure rates with exact bounds, splits, plots.

A trial *fails* when its margin-mode run does not succeed; a failure of a
``covered`` or ``open`` trial is a *candidate*, *confirmed* when the ``dt/2``
rerun fails too and a *discretisation artefact* otherwise.  Failure rates
count confirmed failures only.  Among ``covered`` trials a confirmed failure
is a counterexample to the conjecture.

A link fails when it is lost or one of its robots does not reach its goal;
per-link rates use the links table (``confirmed``: failed in both runs).
"""

from __future__ import annotations

import json
import os
from collections import Counter
from pathlib import Path
from typing import Any

from .stats import rate_summary
from .storage import StudyDB

__all__ = ["study_report", "format_report", "report_plots"]

SCHEMA = "swarmlink.study-report/1"

_OUTCOME_COLOURS = {
    "success": "tab:green",
    "link_lost": "tab:red",
    "blocked": "tab:purple",
    "stalled": "tab:orange",
    "timeout": "tab:gray",
}
_VERDICT_COLOURS = {
    "covered": "tab:blue",
    "open": "tab:orange",
    "infeasible": "tab:red",
}


def _trial_group(rows: list[dict[str, Any]]) -> dict[str, Any]:
    n = len(rows)
    success = sum(r["outcome"] == "success" and not r["candidate"] for r in rows)
    cand = [r for r in rows if r["candidate"]]
    conf = [r for r in cand if r["confirmed"]]
    # a run that reaches every goal but logs an infeasible direction on a
    # covered link fails the conjecture's "a feasible direction always exists"
    kinds = Counter(
        "infeasible_direction" if r["outcome"] == "success" else r["outcome"]
        for r in conf
    )
    return {
        "trials": n,
        "successes": success,
        "failures": n - success,
        "confirmed": len(conf),
        "confirmed_by_outcome": dict(sorted(kinds.items())),
        "artefacts": len(cand) - len(conf),
        "failure_rate": rate_summary(len(conf), n),
    }


def _link_group(links: list[dict[str, Any]]) -> dict[str, Any]:
    n = len(links)
    failed = sum(bool(lk["failed"]) for lk in links)
    conf = sum(bool(lk["confirmed"]) for lk in links)
    return {
        "links": n,
        "failed": failed,
        "confirmed": conf,
        # failed in the first run only: the dt/2 rerun succeeded, or there was
        # no rerun (the trial was no candidate, e.g. an uncovered link failed)
        "unconfirmed": failed - conf,
        "failure_rate": rate_summary(conf, n),
    }


def _load_json(x: Any) -> Any:
    return json.loads(x) if isinstance(x, str) else x


def _family_report(path: str | os.PathLike) -> dict[str, Any]:
    with StudyDB(path) as db:
        study = db.study()
        trials = db.trials()
        links = db.links()
    ok = [r for r in trials if r["status"] == "ok"]
    for r in ok:
        r["checks"] = _load_json(r["checks"]) or {}
    verdicts = Counter(r["verdict"] for r in ok)
    by_trial = {r["trial"]: r for r in ok}
    tested = [r for r in ok if r["verdict"] in ("covered", "open")]
    tested_ids = {r["trial"] for r in tested}
    tlinks = [lk for lk in links if lk["trial"] in tested_ids]
    for lk in tlinks:
        lk["hypotheses"] = _load_json(lk["hypotheses"]) or {}

    def split_trials(key) -> dict[str, Any]:
        groups: dict[str, list] = {}
        for r in tested:
            groups.setdefault(str(key(r)), []).append(r)
        return {k: _trial_group(v) for k, v in sorted(groups.items())}

    def split_links(key) -> dict[str, Any]:
        groups: dict[str, list] = {}
        for lk in tlinks:
            groups.setdefault(str(key(lk)), []).append(lk)
        return {k: _link_group(v) for k, v in sorted(groups.items())}

    check_names = sorted({c for r in tested for c in r["checks"]})
    hyp_names = sorted({h for lk in tlinks for h in lk["hypotheses"]})
    return {
        "db": str(path),
        "family": study["family"],
        "seed": study["seed"],
        "params": json.loads(study["params"]),
        "options": json.loads(study["options"]),
        "package_version": study["package_version"],
        "trials": len(trials),
        "ok": len(ok),
        "errors": len(trials) - len(ok),
        "error_messages": dict(
            Counter(r["error"] for r in trials if r["status"] != "ok").most_common(5)
        ),
        "verdicts": {v: verdicts.get(v, 0) for v in ("covered", "open", "infeasible")},
        "covered": _trial_group([r for r in tested if r["verdict"] == "covered"]),
        "open": _trial_group([r for r in tested if r["verdict"] == "open"]),
        "per_link": split_links(lambda lk: "covered" if lk["covered"] else "open"),
        "by_flow_same_side": split_trials(lambda r: r["flow_same_side"]),
        "by_check": {
            c: split_trials(lambda r, c=c: r["checks"].get(c)) for c in check_names
        },
        "by_hypothesis": {
            h: split_links(lambda lk, h=h: lk["hypotheses"].get(h)) for h in hyp_names
        },
        "confirmed_covered_trials": sorted(
            r["trial"] for r in tested if r["verdict"] == "covered" and r["confirmed"]
        ),
        "_rows": by_trial,
    }


def study_report(*dbs: str | os.PathLike) -> dict[str, Any]:
    """Report on one or more study databases (one entry per database/family).

    Returns
    -------
    dict
        Schema ``swarmlink.study-report/1``: ``families``, a list with, per
        study, ``trials``, ``errors``, ``verdicts`` (covered/open/infeasible
        counts), ``covered`` and ``open`` (successes, confirmed
        counterexamples by outcome, artefacts, ``failure_rate`` with the
        exact 99% interval and, with zero failures, the one-sided bound),
        ``per_link``, ``by_flow_same_side``, ``by_check`` (trial level) and
        ``by_hypothesis`` (link level).

    Examples
    --------
    >>> import os, tempfile
    >>> from analysis._study.execute import run_study
    >>> from analysis._study.trial import null_trial
    >>> p = os.path.join(tempfile.mkdtemp(), "s.db")
    >>> _ = run_study(p, "tiny", 2, workers=1, trial=null_trial)
    >>> r = study_report(p)["families"][0]
    >>> r["trials"], r["verdicts"]["open"], r["open"]["failure_rate"]["ci"][0]
    (2, 2, 0.0)
    """
    fams = [_family_report(p) for p in dbs]
    for f in fams:
        f.pop("_rows")
    return {"schema": SCHEMA, "families": fams}


def _rate_text(fr: dict[str, Any]) -> str:
    if not fr["n"]:
        return "no trials"
    lo, hi = fr["ci"]
    s = f"{fr['failures']}/{fr['n']} = {fr['rate']:.4g}, 99% CI [{lo:.4g}, {hi:.4g}]"
    if fr["upper_one_sided"] is not None:
        s += f", one-sided 99% upper {fr['upper_one_sided']:.4g}"
    return s


def _group_lines(name: str, g: dict[str, Any]) -> list[str]:
    by = ", ".join(f"{k} {v}" for k, v in g["confirmed_by_outcome"].items()) or "none"
    return [
        f"  {name}: {g['trials']} trials, {g['successes']} successes, "
        f"{g['confirmed']} confirmed failures ({by}), {g['artefacts']} artefacts",
        f"    failure rate {_rate_text(g['failure_rate'])}",
    ]


def format_report(report: dict[str, Any]) -> str:
    """Human-readable text of :func:`study_report`'s result.

    Examples
    --------
    >>> import os, tempfile
    >>> from analysis._study.execute import run_study
    >>> from analysis._study.trial import null_trial
    >>> p = os.path.join(tempfile.mkdtemp(), "s.db")
    >>> _ = run_study(p, "tiny", 3, workers=1, trial=null_trial)
    >>> print(format_report(study_report(p)).splitlines()[0])  # doctest: +ELLIPSIS
    family tiny (seed 0, ...): 3 trials, 0 errors; covered 0, open 3, infeasible 0
    """
    out: list[str] = []
    for f in report["families"]:
        v = f["verdicts"]
        out.append(
            f"family {f['family']} (seed {f['seed']}, {f['db']}): {f['trials']} trials, "
            f"{f['errors']} errors; covered {v['covered']}, open {v['open']}, "
            f"infeasible {v['infeasible']}"
        )
        for msg, c in f["error_messages"].items():
            out.append(f"  error x{c}: {msg}")
        out += _group_lines("covered", f["covered"])
        out.append(
            "    confirmed counterexamples (covered): "
            + (", ".join(map(str, f["confirmed_covered_trials"])) or "none")
        )
        out += _group_lines("open", f["open"])
        out.append("  per link:")
        for k, g in f["per_link"].items():
            out.append(
                f"    {k}: {g['links']} links, {g['failed']} failed, "
                f"{g['unconfirmed']} unconfirmed; {_rate_text(g['failure_rate'])}"
            )
        out.append("  by flow_same_side (trials, covered + open):")
        for k, g in f["by_flow_same_side"].items():
            out.append(f"    {k}: {_rate_text(g['failure_rate'])}")
        out.append("  by link hypothesis (links, covered + open trials):")
        for h, split in f["by_hypothesis"].items():
            for k, g in split.items():
                out.append(f"    {h}={k}: {_rate_text(g['failure_rate'])}")
    return "\n".join(out)


def report_plots(dbs, out_dir: str | os.PathLike) -> list[Path]:
    """Write ``outcomes.png`` (outcomes against parameters) and ``margins.png``.

    One pair per database, prefixed with the family name.  Returns the paths.

    Examples
    --------
    >>> import os, tempfile
    >>> from analysis._study.execute import run_study
    >>> from analysis._study.trial import null_trial
    >>> d = tempfile.mkdtemp()
    >>> _ = run_study(os.path.join(d, "s.db"), "tiny", 3, workers=1, trial=null_trial)
    >>> [p.name for p in report_plots([os.path.join(d, "s.db")], d)]
    ['tiny-outcomes.png', 'tiny-margins.png']
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    import numpy as np

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths: list[Path] = []
    for p in dbs:
        with StudyDB(p) as db:
            fam = db.study()["family"]
            rows = [r for r in db.trials() if r["status"] == "ok"]
        outcomes = sorted({str(r["outcome"]) for r in rows})
        params = [
            ("n_robots", "robots"),
            ("n_obstacles", "obstacles"),
            ("n_cycles", "cycles of G*"),
            ("k_max", "largest k"),
        ]
        fig, axes = plt.subplots(1, len(params), figsize=(4 * len(params), 3.4))
        for ax, (col, label) in zip(axes, params, strict=True):
            xs = sorted({r[col] for r in rows if r[col] is not None})
            bottom = np.zeros(len(xs))
            for o in outcomes:
                cnt = np.array(
                    [
                        sum(r[col] == x and str(r["outcome"]) == o for r in rows)
                        for x in xs
                    ],
                    dtype=float,
                )
                ax.bar([f"{x:g}" for x in xs], cnt, bottom=bottom, label=o,
                       color=_OUTCOME_COLOURS.get(o, "tab:brown"))  # fmt: skip
                bottom += cnt
            conf = [sum(r[col] == x and bool(r["confirmed"]) for r in rows) for x in xs]
            for k, c in enumerate(conf):
                if c:
                    ax.annotate(f"{c} conf.", (k, bottom[k]), ha="center", va="bottom",
                                fontsize=7)  # fmt: skip
            ax.set_ylim(0, max(1.0, float(bottom.max(initial=0))) * 1.15)
            ax.set_xlabel(label)
            ax.set_ylabel("trials")
        axes[0].legend(title="outcome", fontsize=8)
        fig.suptitle(
            f"{fam}: simulation outcomes against parameters ({len(rows)} trials; "
            "'conf.' = confirmed at dt/2)"
        )
        fig.tight_layout()
        path = out / f"{fam}-outcomes.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)

        fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
        for ax, col, label in (
            (axes[0], "min_range_margin", "range margin  ρmax − distance"),
            (axes[1], "min_los_margin", "line-of-sight margin (link clearance)"),
        ):
            allv = [r[col] for r in rows if r[col] is not None]
            if not allv:
                continue
            lo, hi = min(min(allv), 0.0), max(allv)
            bins = np.linspace(lo, hi if hi > lo else lo + 1, 31)
            for verdict in ("covered", "open", "infeasible"):
                vals = [
                    r[col]
                    for r in rows
                    if r[col] is not None and r["verdict"] == verdict
                ]
                if vals:
                    ax.hist(vals, bins=bins, alpha=0.6, label=f"{verdict} ({len(vals)})",
                            color=_VERDICT_COLOURS[verdict])  # fmt: skip
            ax.axvline(0, color="k", lw=0.8)
            ax.set_xlabel(f"minimum {label} over the run")
            ax.set_ylabel("trials")
            ax.legend(fontsize=8)
        fig.suptitle(f"{fam}: smallest margin of any link (below 0: link broken)")
        fig.tight_layout()
        path = out / f"{fam}-margins.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    return paths
