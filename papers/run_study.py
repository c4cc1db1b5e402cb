"""Run the Monte Carlo studies of the conjecture and render ``papers/conjecture.md``.

The conjecture (Sect. V of the paper): for a link of G* whose start and goal
segments cross no stable manifold (hypothesis 1) among convex obstacles
(hypothesis 2), a feasible direction always exists, and following
Algorithm 1 the link is kept for all time and both robots reach their goals.

Steps (all resumable: rerunning skips finished trials):

1. one study per family (:func:`analysis.study.run_study`, the default
   conjecture trial: feasibility report, margin-mode run, ``dt/2`` rerun of
   candidates) into ``OUT/study/FAMILY.db``;
2. the smallest confirmed counterexample of each family, shrunk with
   :func:`analysis.study.shrink` under
   :func:`analysis.study.confirmed_counterexample` within a wall-clock budget,
   written with a figure and a replay command to ``OUT/study/counterexamples``;
3. plots (:func:`analysis.study.report_plots` and the rates figure) in
   ``OUT/study/figures``;
4. ``OUT/conjecture.md``: every number and yes/no computed here from the
   databases, each answer with the rule that decides it.

``python papers/run_study.py`` (the full run, about 30 min on 2 cores) or
``python papers/run_study.py --quick --out DIR`` (under 2 minutes; the same
sections on a handful of ``tiny`` trials).  ``--render-only`` re-renders the
report from existing databases.
"""

from __future__ import annotations

import argparse
import json
import math
import sqlite3
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # after PYTHONPATH, so a snapshot can take over
    sys.path.append(str(ROOT))

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import analysis  # noqa: E402
import analysis.plot  # noqa: E402
from analysis import study  # noqa: E402
from analysis.families import get_family, sample_scenario  # noqa: E402
from analysis.scenario import save_scenario  # noqa: E402

SEED = 2026
CONFIDENCE = 0.99
FULL = {"tiny": 800, "paper-small": 240, "gauntlet": 200, "paper-large": 60}
QUICK = {"tiny": 3}
EFFECT_OPEN = (
    "cycles_trivial",
    "navfn_validity",
    "separatrix_crossing",
    "convex_obstacles",
)
SPLIT_CHECKS = (*EFFECT_OPEN, "flow_same_side")
SECTIONS = (
    "## Setup",
    "## Verdicts",
    "## Outcomes",
    "## Failure rates",
    "## Split by hypothesis and by flow_same_side",
    "## Per link",
    "## Plots",
    "## Minimal counterexamples",
    "## What the evidence says",
    "## Limits",
)


# --------------------------------------------------------------------- data
def load(db: Path) -> dict:
    """The study row, the ok trials (JSON columns decoded) and their links."""
    con = sqlite3.connect(db)
    con.row_factory = sqlite3.Row
    st = dict(con.execute("SELECT * FROM study").fetchone())
    trials = [dict(r) for r in con.execute("SELECT * FROM trials ORDER BY trial")]
    links = [dict(r) for r in con.execute("SELECT * FROM links ORDER BY trial, link")]
    con.close()
    for r in trials:
        for col in (
            "checks",
            "reasons",
            "infeasible_on_covered",
            "event_counts",
            "joint_infeasible_on_covered",
        ):
            r[col] = json.loads(r[col]) if r.get(col) else None
    for lk in links:
        lk["hypotheses"] = json.loads(lk["hypotheses"]) if lk.get("hypotheses") else {}
    ok = [r for r in trials if r["status"] == "ok"]
    okset = {r["trial"] for r in ok}
    return {
        "db": db,
        "study": st,
        "params": json.loads(st["params"]),
        "all": trials,
        "trials": ok,
        "errors": [r for r in trials if r["status"] != "ok"],
        "links": [lk for lk in links if lk["trial"] in okset],
    }


def confirmed(r: dict) -> bool:
    """A trial failed: its run failed (outcome not success, or an
    infeasible_direction on a covered link) and so did the dt/2 rerun."""
    return bool(r.get("candidate")) and bool(r.get("confirmed"))


def artefact(r: dict) -> bool:
    """A candidate whose dt/2 rerun succeeded (a discretisation artefact)."""
    return bool(r.get("candidate")) and not r.get("confirmed")


def link_failed(lk: dict) -> bool:
    """A link failed: lost, own-link infeasible direction, or a robot of it did
    not reach its goal, in the run and again in the dt/2 rerun."""
    return bool(lk.get("confirmed"))


def ci(k: int, n: int) -> tuple[float, float]:
    return study.clopper_pearson(k, n, CONFIDENCE) if n else (math.nan, math.nan)


def rate(k: int, n: int) -> str:
    """``k/n = p [lo, hi]`` with the exact two-sided 99% interval (and the
    one-sided 99% upper bound when k = 0)."""
    if n == 0:
        return "no trials"
    lo, hi = ci(k, n)
    s = f"{k}/{n} = {k / n:.3g} [{lo:.3g}, {hi:.3g}]"
    if k == 0:
        s += f", one-sided upper {study.zero_failure_upper(n, CONFIDENCE):.3g}"
    return s


def disjoint(a: tuple[int, int], b: tuple[int, int]) -> bool | None:
    """Whether the 99% intervals of a = (k, n) and b are disjoint (None if
    either group is empty)."""
    if a[1] == 0 or b[1] == 0:
        return None
    la, ha = ci(*a)
    lb, hb = ci(*b)
    return ha < lb or hb < la


def only_h1(r: dict) -> bool:
    """Open only because of hypothesis 1: separatrix_crossing fails and every
    other check whose effect is 'open' passes."""
    ch = r["checks"] or {}
    return (
        r["verdict"] == "open"
        and ch.get("separatrix_crossing") == "fail"
        and all(ch.get(c) == "pass" for c in EFFECT_OPEN if c != "separatrix_crossing")
    )


def predictors(links: list[dict]) -> dict[str, dict]:
    """Per-link confusion counts of three conditions as predictors of success.

    A condition predicts success when it passes.  FN: it fails but the link
    succeeded; FP: it passes but the link failed (confirmed).  Links whose
    condition was skipped are left out of that condition's counts.
    """
    conds = {
        "hypothesis 1": lambda h: h.get("separatrix_crossing"),
        "flow_same_side": lambda h: h.get("flow_same_side"),
        "both": lambda h: (
            None
            if "skip" in (h.get("separatrix_crossing"), h.get("flow_same_side"))
            or None in (h.get("separatrix_crossing"), h.get("flow_same_side"))
            else (
                "pass"
                if h["separatrix_crossing"] == "pass" and h["flow_same_side"] == "pass"
                else "fail"
            )
        ),
    }
    out = {}
    for name, get in conds.items():
        c = Counter()
        for lk in links:
            v = get(lk["hypotheses"])
            if v not in ("pass", "fail"):
                continue
            c[(v == "pass", link_failed(lk))] += 1
        out[name] = {
            "n": sum(c.values()),
            "TP": c[(True, False)],  # predicted success, succeeded
            "FP": c[(True, True)],
            "FN": c[(False, False)],
            "TN": c[(False, True)],
        }
    return out


# ------------------------------------------------------------------ running
def run_studies(plan: dict[str, int], out: Path, workers: int) -> dict[str, Path]:
    dbs = {}
    (out / "study").mkdir(parents=True, exist_ok=True)
    for fam, n in plan.items():
        db = out / "study" / f"{fam}.db"
        t0 = time.perf_counter()
        r = study.run_study(
            db, fam, n, SEED, workers=workers, progress=sys.stderr.isatty()
        )
        print(
            f"{fam}: {r.written} trials written, {r.skipped} already there, "
            f"{r.errors} errors ({time.perf_counter() - t0:.0f} s)",
            flush=True,
        )
        dbs[fam] = db
    return dbs


def size(s) -> tuple[int, int, int]:
    return (s.n_robots, len(s.links), s.world.n_obstacles)


def shrink_counterexamples(
    data: dict[str, dict], out: Path, seconds: float
) -> list[dict]:
    """Shrink the smallest confirmed counterexample of each family."""
    cdir = out / "study" / "counterexamples"
    found = []
    fams = [f for f in data if any(r["verdict"] == "covered" and confirmed(r)
                                   for r in data[f]["trials"])]  # fmt: skip
    per = seconds / max(1, len(fams))
    for fam in fams:
        d = data[fam]
        seed = int(d["study"]["seed"])
        cands = [
            r["trial"]
            for r in d["trials"]
            if r["verdict"] == "covered" and confirmed(r)
        ]
        scen = {t: sample_scenario(get_family(fam), seed, t) for t in cands}
        t = min(cands, key=lambda t: (size(scen[t]), t))
        s = scen[t]
        cdir.mkdir(parents=True, exist_ok=True)
        stem = f"{fam}-seed{seed}-trial{t}"
        save_scenario(s, cdir / f"{stem}.json")
        deadline = time.monotonic() + per
        evaluated = [0]

        def pred(x, deadline=deadline, evaluated=evaluated):
            if time.monotonic() >= deadline:
                return False
            evaluated[0] += 1
            return study.confirmed_counterexample(x)

        t0 = time.perf_counter()
        try:
            res = study.shrink(s, pred)
            m, steps, calls, note = res.scenario, res.steps, evaluated[0], ""
        except ValueError:  # the budget ran out before the first re-check
            m, steps, calls, note = s, [], 0, "not shrunk (budget)"
        done = time.monotonic() < deadline
        mpath = cdir / f"{stem}-minimal.json"
        save_scenario(m, mpath)
        # the minimal one must still be a confirmed covered counterexample
        row = study.conjecture_trial(m, {})
        still = row.get("verdict") == "covered" and bool(row.get("confirmed"))
        fig = figure_of(m, cdir / f"{stem}-minimal.png", f"{fam} trial {t}, shrunk")
        found.append(
            {
                "family": fam,
                "seed": seed,
                "trial": t,
                "original": cdir / f"{stem}.json",
                "minimal": mpath,
                "figure": fig,
                "size_before": size(s),
                "size_after": size(m),
                "steps": len(steps),
                "calls": calls,
                "complete": done and not note,
                "note": note,
                "still_confirmed": still,
                "outcome": row.get("outcome"),
                "rerun_outcome": row.get("rerun_outcome"),
                "infeasible_on_covered": row.get("infeasible_on_covered"),
                "seconds": time.perf_counter() - t0,
            }
        )
        print(f"{fam}: trial {t} {size(s)} -> {size(m)} in {calls} checks; "
              f"still confirmed: {still}", flush=True)  # fmt: skip
    return found


def figure_of(s, path: Path, title: str) -> Path | None:
    try:
        res = analysis.simulate(s, mode="margin")
    except Exception as exc:  # noqa: BLE001 - the report says it
        print(f"  no figure for {path.name}: {exc}")
        return None
    fig, ax = plt.subplots(figsize=(7.5, 6.5), layout="constrained")
    analysis.plot.plot_run(res, s, ax=ax)
    ax.set_title(f"{title}: outcome {res.outcome}", fontsize=10)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def rates_figure(data: dict[str, dict], path: Path) -> Path:
    """Failure rate with exact 99% intervals per family and trial group."""
    groups = [
        ("covered", lambda r: r["verdict"] == "covered"),
        ("open: H1 only", only_h1),
        ("open", lambda r: r["verdict"] == "open"),
        ("flow_same_side pass", lambda r: r["verdict"] != "infeasible"
         and (r["checks"] or {}).get("flow_same_side") == "pass"),
        ("flow_same_side fail", lambda r: r["verdict"] != "infeasible"
         and (r["checks"] or {}).get("flow_same_side") == "fail"),
    ]  # fmt: skip
    fig, ax = plt.subplots(figsize=(9, 4.2), layout="constrained")
    width = 0.8 / max(1, len(data))
    for f, (fam, d) in enumerate(data.items()):
        for g, (_, pick) in enumerate(groups):
            rows = [r for r in d["trials"] if pick(r)]
            n, k = len(rows), sum(confirmed(r) for r in rows)
            x = g + (f - (len(data) - 1) / 2) * width
            if n:
                lo, hi = ci(k, n)
                ax.errorbar(x, k / n, yerr=[[k / n - lo], [hi - k / n]], fmt="o",
                            color=f"C{f}", capsize=3,
                            label=fam if g == 0 else None)  # fmt: skip
                ax.annotate(f"{k}/{n}", (x, hi), xytext=(0, 3), textcoords="offset points",
                            ha="center", fontsize=7)  # fmt: skip
    ax.set_xticks(range(len(groups)), [g for g, _ in groups])
    ax.set_ylim(-0.03, 1.1)
    ax.set_ylabel("confirmed failure rate (trials)")
    ax.set_title("failure rate by trial group, exact two-sided 99% intervals")
    ax.legend(title="family", fontsize=8)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


# ---------------------------------------------------------------- rendering
def git(*args: str) -> str:
    try:
        return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True,
                              check=True).stdout.strip()  # fmt: skip
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def table(head: list[str], rows: list[list]) -> list[str]:
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return out + [""]


def repo_path(p, out: Path) -> str:
    """``p`` relative to the repository when ``out`` is its ``papers/``."""
    if out.resolve().name == "papers":
        return "papers/" + rel(p, out)
    return str(p)


def rel(p: Path | None, base: Path) -> str:
    if p is None:
        return "(none)"
    try:
        return str(Path(p).resolve().relative_to(base.resolve()))
    except ValueError:
        return str(p)


def render(data: dict[str, dict], cx: list[dict], figs: list[Path], out: Path,
           meta: dict) -> str:  # fmt: skip
    L: list[str] = []
    add = L.append
    fams = list(data)
    add("# Does Algorithm 1 keep every covered link? The study report")
    add("")
    add(f"Generated by `python papers/run_study.py{' --quick' if meta['quick'] else ''}` "
        f"on {meta['when']}; do not edit by hand.  Every number and every yes/no below "
        "is computed by the script from the SQLite databases, with the rule that "
        "decides it stated beside it.")  # fmt: skip
    add("")
    add("**The conjecture** (Sect. V): given a link e_ij of G*, if (1) neither the "
        "start nor the goal segment of the link crosses a stable manifold of "
        "Remark 4.2 and (2) the obstacles are convex, then a feasible direction "
        "always exists, the link is kept for all time and both robots reach their "
        "goals under Algorithm 1.")  # fmt: skip
    add("")
    add("A trial is one seeded scenario: `swarmlink check` (verdict `covered` = "
        "every hypothesis and assumption holds for every link; `open` = one fails; "
        "`infeasible` = proved unsolvable), then a margin-mode simulation.  A run "
        "*fails* when its outcome is not `success` or, at some tick, a robot of a "
        "covered link had no feasible direction for its goal together with *that "
        "link's own* range and line-of-sight constraints (the conjecture is "
        "stated per link, 'given any e_ij'); a robot left without a direction "
        "only by all its links together (*joint-only* infeasibility) is counted "
        "but is not a failure.  A failure is *confirmed* when the rerun at dt/2 "
        "fails too, else it is a discretisation artefact.  Only confirmed "
        "failures count below.")  # fmt: skip
    add("")

    add(SECTIONS[0])
    add("")
    add(f"- package version {meta['version']}, commit `{meta['commit']}`"
        f"{' (working tree had uncommitted changes)' if meta['dirty'] else ''}; "
        f"Python {sys.version.split()[0]}, numpy {np.__version__}")  # fmt: skip
    add(
        f"- study seed {SEED}; scenario i of a family is "
        "`SeedSequence([seed, i])`; confidence level "
        f"{CONFIDENCE:.0%} (exact Clopper-Pearson intervals, two-sided)"
    )
    add("")
    rows = []
    for fam, d in data.items():
        p = d["params"]
        rows.append([
            f"`{fam}`", len(d["all"]), len(d["errors"]),
            p.get("n_robots"), p.get("n_obstacles"), p.get("obstacle_radius"),
            p.get("extra_links"), p.get("rho_max"), p.get("workspace_radius"),
            p.get("k_policy"), f"`{rel(d['db'], out)}`",
        ])  # fmt: skip
    L += table(["family", "trials", "errors", "robots", "obstacles", "radii",
                "extra links", "rho_max", "workspace", "k", "database"], rows)  # fmt: skip
    add("Full parameters of each family (from the `study` table):")
    add("")
    for fam, d in data.items():
        add(f"- `{fam}`: `{json.dumps(d['params'], sort_keys=True)}`")
    add("")

    add(SECTIONS[1])
    add("")
    add("Share of trials with each verdict (99% interval on the proportion).")
    add("")
    rows = []
    for fam, d in data.items():
        n = len(d["trials"])
        c = Counter(r["verdict"] for r in d["trials"])
        rows.append(
            [f"`{fam}`", n] + [rate(c[v], n) for v in ("covered", "open", "infeasible")]
        )
    L += table(["family", "trials", "covered", "open", "infeasible"], rows)
    add(
        "Why trials are `open` (checks with effect 'open' that did not pass; a "
        "trial can have several):"
    )
    add("")
    rows = []
    for fam, d in data.items():
        op = [r for r in d["trials"] if r["verdict"] == "open"]
        c = Counter(ch for r in op for ch in EFFECT_OPEN
                    if (r["checks"] or {}).get(ch) != "pass")  # fmt: skip
        rows.append([f"`{fam}`", len(op)] + [c[ch] for ch in EFFECT_OPEN]
                    + [sum(only_h1(r) for r in op)])  # fmt: skip
    L += table(["family", "open", *EFFECT_OPEN, "hypothesis 1 only"], rows)

    add(SECTIONS[2])
    add("")
    add("Margin-mode outcomes of the first run, by verdict (counts), and what the "
        "dt/2 rerun made of the failures.")  # fmt: skip
    add("")
    outcomes = sorted({str(r["outcome"]) for d in data.values() for r in d["trials"]})
    rows = []
    for fam, d in data.items():
        for v in ("covered", "open", "infeasible"):
            rs = [r for r in d["trials"] if r["verdict"] == v]
            if not rs:
                continue
            c = Counter(str(r["outcome"]) for r in rs)
            rows.append([f"`{fam}`", v, len(rs)] + [c[o] for o in outcomes] + [
                sum(bool(r["infeasible_on_covered"]) for r in rs),
                sum(bool(r.get("joint_infeasible_on_covered")) for r in rs),
                sum(bool(r.get("candidate")) for r in rs),
                sum(confirmed(r) for r in rs), sum(artefact(r) for r in rs)])  # fmt: skip
    L += table(["family", "verdict", "trials", *outcomes,
                "own-link infeasible direction", "joint-only infeasible",
                "candidates", "confirmed", "artefacts"], rows)  # fmt: skip

    add(SECTIONS[3])
    add("")
    add("Confirmed failure rate per trial, with the exact 99% interval "
        "(and the one-sided 99% upper bound 1 - 0.01^(1/N) when there is no "
        "failure).")  # fmt: skip
    add("")
    rows = []
    for fam, d in data.items():
        row = [f"`{fam}`"]
        for v in ("covered", "open"):
            rs = [r for r in d["trials"] if r["verdict"] == v]
            row.append(rate(sum(confirmed(r) for r in rs), len(rs)))
        rs = [r for r in d["trials"] if only_h1(r)]
        row.append(rate(sum(confirmed(r) for r in rs), len(rs)))
        rows.append(row)
    L += table(["family", "covered", "open", "open only because of hypothesis 1"], rows)

    add(SECTIONS[4])
    add("")
    add("Trials with verdict `covered` or `open`, grouped by the status of one "
        "check at a time (trial level: a link-level check fails when it fails on "
        "any link); confirmed failure rate with its 99% interval.")  # fmt: skip
    add("")
    rows = []
    for fam, d in data.items():
        rs = [r for r in d["trials"] if r["verdict"] != "infeasible"]
        for ch in SPLIT_CHECKS:
            cells = []
            for st in ("pass", "fail"):
                g = [r for r in rs if (r["checks"] or {}).get(ch) == st]
                cells.append(rate(sum(confirmed(r) for r in g), len(g)))
            rows.append([f"`{fam}`", f"`{ch}`", *cells])
    L += table(
        ["family", "check", "failure rate when pass", "failure rate when fail"], rows
    )

    add(SECTIONS[5])
    add("")
    add("One row per (trial, link) of G*, trials `covered` or `open`.  A link "
        "*fails* when it was lost, a robot of it had no feasible direction for "
        "its own constraints, or one of its robots missed its goal, in the run "
        "and again in the dt/2 rerun.")  # fmt: skip
    add("")
    rows = []
    for fam, d in data.items():
        tv = {r["trial"]: r["verdict"] for r in d["trials"]}
        lks = [lk for lk in d["links"] if tv.get(lk["trial"]) in ("covered", "open")]
        for label, pick in (
            ("covered links", lambda lk: lk["covered"] == 1),
            ("not covered", lambda lk: lk["covered"] == 0),
            ("hypothesis 1 pass", lambda lk: lk["hypotheses"].get("separatrix_crossing") == "pass"),
            ("hypothesis 1 fail", lambda lk: lk["hypotheses"].get("separatrix_crossing") == "fail"),
            ("flow_same_side pass", lambda lk: lk["flow_same_side"] == "pass"),
            ("flow_same_side fail", lambda lk: lk["flow_same_side"] == "fail"),
        ):  # fmt: skip
            g = [lk for lk in lks if pick(lk)]
            rows.append(
                [f"`{fam}`", label, rate(sum(link_failed(lk) for lk in g), len(g))]
            )
    L += table(["family", "links", "link failure rate"], rows)
    add("Each condition as a predictor of a link's success (it predicts success "
        "when it passes): TP passes and succeeded, FP passes but failed, FN fails "
        "but succeeded, TN fails and failed.")  # fmt: skip
    add("")
    rows = []
    pred_all = {}
    for fam, d in data.items():
        tv = {r["trial"]: r["verdict"] for r in d["trials"]}
        lks = [lk for lk in d["links"] if tv.get(lk["trial"]) in ("covered", "open")]
        pred_all[fam] = predictors(lks)
        for name, c in pred_all[fam].items():
            rows.append([f"`{fam}`", name, c["n"], c["TP"], c["FP"], c["FN"], c["TN"],
                         c["FP"] + c["FN"]])  # fmt: skip
    L += table(
        ["family", "condition", "links", "TP", "FP", "FN", "TN", "FP + FN"], rows
    )

    add(SECTIONS[6])
    add("")
    for p in figs:
        add(f"![{p.stem}]({rel(p, out)})")
        add("")

    add(SECTIONS[7])
    add("")
    add("For each family with a confirmed counterexample (a `covered` trial "
        "whose run and dt/2 rerun both fail), the smallest one (robots, links, "
        "obstacles) is shrunk greedily (`analysis.study.shrink`: drop robots, "
        "links, obstacles, then round numbers), each step re-checked by the full "
        "trial: still `covered`, still confirmed.")  # fmt: skip
    add("")
    if not cx:
        add("None: no family has a confirmed counterexample in these trials.")
        add("")
    for c in cx:
        add(f"### `{c['family']}` trial {c['trial']}")
        add("")
        b, a = tuple(c["size_before"]), tuple(c["size_after"])
        add(f"- size (robots, links, obstacles): {b} -> {a} after {c['steps']} kept "
            f"steps and {c['calls']} checks in {c['seconds']:.0f} s"
            + ("" if c["complete"] else
               " (budget ran out: smaller, but not necessarily 1-minimal)"))  # fmt: skip
        add(f"- the shrunk scenario re-checked: still a confirmed covered "
            f"counterexample: **{'yes' if c['still_confirmed'] else 'no'}** "
            f"(run `{c['outcome']}`, rerun `{c['rerun_outcome']}`, infeasible "
            f"direction on covered links {c['infeasible_on_covered'] or 'none'})")  # fmt: skip
        add(
            f"- files: `{rel(c['original'], out)}` (original), "
            f"`{rel(c['minimal'], out)}` (shrunk)"
        )
        add(f"- replay the original: `swarmlink study sample --family {c['family']} "
            f"--seed {c['seed']} --index {c['trial']} -o cx.json && swarmlink check "
            f"cx.json --simulate` (exit status 4 = confirmed counterexample)")  # fmt: skip
        add(
            f"- replay the shrunk one: `swarmlink check {repo_path(c['minimal'], out)} --simulate`"
        )
        add("")
        if c["figure"] not in (None, "None"):
            add(f"![{c['family']} counterexample]({rel(c['figure'], out)})")
            add("")

    add(SECTIONS[8])
    add("")
    add("**Is the claim refuted?**  Rule: the claim is refuted on a family when at "
        "least one confirmed counterexample exists there (a `covered` trial whose "
        "run and dt/2 rerun both fail); the replay command reproduces it.")  # fmt: skip
    add("")
    rows = []
    refuted_any = False
    for fam, d in data.items():
        cov = [r for r in d["trials"] if r["verdict"] == "covered"]
        bad = [r["trial"] for r in cov if confirmed(r)]
        refuted_any |= bool(bad)
        replay = (f"`swarmlink study sample --family {fam} --seed {SEED} --index "
                  f"{bad[0]} -o cx.json && swarmlink check cx.json --simulate`"
                  if bad else "-")  # fmt: skip
        why = ""
        if bad:
            kinds = Counter(
                "infeasible direction" if str(r["outcome"]) == "success"
                else str(r["outcome"]) for r in cov if confirmed(r))  # fmt: skip
            why = ", ".join(f"{k} {v}" for k, v in sorted(kinds.items()))
        rows.append([f"`{fam}`", len(cov), len(bad), why or "-",
                     "**yes**" if bad else "no", replay])  # fmt: skip
    L += table(["family", "covered trials", "confirmed counterexamples", "how they fail",
                "refuted", "replay (first one)"], rows)  # fmt: skip
    add("**Which part of the conclusion fails?**  The conclusion has two parts. "
        "(a) *a feasible direction always exists*: refuted by a confirmed covered "
        "trial whose first run left a robot of a covered link without a feasible "
        "direction for that link's own constraints; "
        "(b) *the link is kept and both robots reach their goals*: refuted by a "
        "confirmed covered trial whose run and rerun both end other than "
        "`success` (the outcomes table shows which outcomes).")  # fmt: skip
    add("")
    rows = []
    for fam, d in data.items():
        cov = [r for r in d["trials"] if r["verdict"] == "covered" and confirmed(r)]
        a = [r["trial"] for r in cov if r["infeasible_on_covered"]]
        b = [r["trial"] for r in cov if str(r["outcome"]) != "success"
             and str(r["rerun_outcome"]) != "success"]  # fmt: skip
        rows.append([f"`{fam}`", len(a), "**yes**" if a else "no",
                     len(b), "**yes**" if b else "no",
                     ", ".join(map(str, sorted(set(a) | set(b))[:12])) or "-"])  # fmt: skip
    L += table(["family", "(a) trials", "(a) refuted", "(b) trials", "(b) refuted",
                "trial indices"], rows)  # fmt: skip
    add("**Does hypothesis 1 matter?**  Rule: yes on a family when the confirmed "
        "failure rate of trials that are `open` only because of hypothesis 1 and "
        "that of `covered` trials have disjoint 99% intervals; *no evidence* when "
        "they overlap; *undecided* when a group is empty.")  # fmt: skip
    add("")
    rows = []
    for fam, d in data.items():
        a = [r for r in d["trials"] if only_h1(r)]
        b = [r for r in d["trials"] if r["verdict"] == "covered"]
        ka, kb = sum(map(confirmed, a)), sum(map(confirmed, b))
        dj = disjoint((ka, len(a)), (kb, len(b)))
        ans = {None: "undecided", True: "**yes**", False: "no evidence"}[dj]
        rows.append([f"`{fam}`", rate(ka, len(a)), rate(kb, len(b)), ans])
    L += table(
        ["family", "open only because of H1", "covered", "hypothesis 1 matters"], rows
    )
    add("**Does `flow_same_side` matter among covered trials?**  Rule: yes on a "
        "family when the confirmed failure rates of `covered` trials whose "
        "`flow_same_side` check passes and of those where it fails have disjoint "
        "99% intervals; *no evidence* when they overlap; *undecided* when a group "
        "is empty.")  # fmt: skip
    add("")
    rows = []
    for fam, d in data.items():
        cov = [r for r in d["trials"] if r["verdict"] == "covered"]
        g = {
            st: [r for r in cov if (r["checks"] or {}).get("flow_same_side") == st]
            for st in ("pass", "fail")
        }
        kp, kf = sum(map(confirmed, g["pass"])), sum(map(confirmed, g["fail"]))
        dj = disjoint((kp, len(g["pass"])), (kf, len(g["fail"])))
        ans = {None: "undecided", True: "**yes**", False: "no evidence"}[dj]
        rows.append(
            [f"`{fam}`", rate(kp, len(g["pass"])), rate(kf, len(g["fail"])), ans]
        )
    L += table(["family", "covered, flow_same_side pass", "covered, flow_same_side fail",
                "flow_same_side matters"], rows)  # fmt: skip
    add("**Which condition best predicts a link's success?**  Rule: per family, "
        "the condition (hypothesis 1, `flow_same_side`, or both) with the fewest "
        "misclassified links FP + FN in the per-link table above; ties are named "
        "together; *undecided* when no link was judged.")  # fmt: skip
    add("")
    rows = []
    for fam in fams:
        p = pred_all[fam]
        judged = {k: v for k, v in p.items() if v["n"]}
        if not judged:
            rows.append([f"`{fam}`", "-", "undecided"])
            continue
        best = min(v["FP"] + v["FN"] for v in judged.values())
        names = [k for k, v in judged.items() if v["FP"] + v["FN"] == best]
        detail = "; ".join(
            f"{k}: FP {v['FP']}, FN {v['FN']}" for k, v in judged.items()
        )
        rows.append([f"`{fam}`", detail, " = ".join(f"**{n}**" for n in names)])
    L += table(["family", "FP, FN per condition", "best predictor"], rows)
    total_cov = sum(
        r["verdict"] == "covered" for d in data.values() for r in d["trials"]
    )
    total_bad = sum(r["verdict"] == "covered" and confirmed(r)
                    for d in data.values() for r in d["trials"])  # fmt: skip
    add("**In one sentence** (rule: 'refuted' if any family above is refuted, "
        "else 'not refuted' with the pooled one-sided 99% upper bound on the "
        "covered failure rate):")  # fmt: skip
    add("")
    if refuted_any:
        fl = [f for f, d in data.items()
              if any(r["verdict"] == "covered" and confirmed(r) for r in d["trials"])]  # fmt: skip
        add(f"> The conjecture as stated is **refuted**: {total_bad} of {total_cov} "
            f"covered trials ({', '.join(f'`{f}`' for f in fl)}) are confirmed "
            "counterexamples.")  # fmt: skip
    else:
        ub = study.zero_failure_upper(total_cov, CONFIDENCE) if total_cov else math.nan
        add(f"> **Not refuted** on these families: 0 confirmed failures in {total_cov} "
            f"covered trials; the covered failure rate is below {ub:.3g} with 99% "
            "confidence (pooled over the families).")  # fmt: skip
    add("")

    add(SECTIONS[9])
    add("")
    n_all = sum(len(d["all"]) for d in data.values())
    counts = ", ".join(f"{len(d['all'])} {f}" for f, d in data.items())
    names = ", ".join(f"`{f}`" for f in fams)
    add(f"- **Families sampled**: {names} only, {n_all} trials in all ({counts}). "
        "The evidence is about these generators (disk obstacles, cluster-to-cluster "
        "moves), not about all scenarios the conjecture speaks of; hypothesis 2 "
        "(convex obstacles) always holds here because every obstacle is a disk.")  # fmt: skip
    add(f"- **Precision**: with N trials and no failure the 99% upper bound is "
        f"about 4.6/N; the interval widths in the tables above are what these "
        f"sample sizes give (e.g. {rate(0, 30)} for 30 trials).")  # fmt: skip
    add("- **What a null result would not show**: zero confirmed failures would "
        "bound the failure rate on these families, not prove the conjecture; "
        "failures outside the families (other obstacle layouts, larger swarms, "
        "polygons) would go unseen.")  # fmt: skip
    add("- **What a counterexample does show**: a confirmed one is a specific "
        "scenario, replayable by the command given, on which the simulator "
        "(margin mode, exact per-step link certification, dt and dt/2) does not "
        "deliver the conjecture's conclusion.  It refutes the claim for Algorithm 1 "
        "as implemented here (margin mode, the paper's alpha, prioritised "
        "dropping); a different reading of the paper's control law might fare "
        "differently, which this study does not test.")  # fmt: skip
    add("- **Per-link failures are not independent**: a link fails also when one "
        "of its robots misses its goal, so one stalled run fails every link of the "
        "robots that did not arrive; the per-link tables and the predictor counts "
        "weigh large swarms' stalls heavily.  The trial-level tables do not have "
        "this problem.")  # fmt: skip
    add("- **Discretisation**: a failure counts only when the dt/2 rerun fails too; "
        "a smaller dt could still clear some confirmed failures, and "
        "`infeasible_direction` events are counted per tick.")  # fmt: skip
    add("- **Margin bands**: the families draw only problems whose links hold "
        "with margin mode's margins at both ends (`analysis.margin_band_links` "
        "is empty), since margin mode never lets a link inside a band grow "
        "longer or pass closer; problems whose links start or end within "
        "`range_margin` of `rho_max` (or within `los_margin` of an obstacle) are "
        "not sampled, and a failure on one would not count.")  # fmt: skip
    if meta["quick"]:
        add("- **This is the --quick run**: a handful of `tiny` trials to check "
            "that the report renders; its numbers mean nothing.")  # fmt: skip
    from analysis.families import FAMILIES

    skipped = [f for f in FAMILIES if f not in data]
    if skipped:
        add(f"- **Families not sampled** in this run (time budget): "
            f"{', '.join(f'`{f}`' for f in skipped)}.")  # fmt: skip
    busy = sum(
        float(r.get("trial_seconds") or 0) for d in data.values() for r in d["all"]
    )
    add(f"- Run time of this invocation: {meta['seconds']:.0f} s with "
        f"{meta['workers']} worker(s); the trials themselves took {busy:.0f} s "
        "of worker wall-clock time in all (sum of `trial_seconds`), on a shared, "
        "loaded 2-core machine.")  # fmt: skip
    add("")
    return "\n".join(L)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a few tiny trials (< 2 min)")
    ap.add_argument("--out", type=Path, default=None,
                    help="output directory (default: papers/; required with --quick "
                         "unless you want papers/quick)")  # fmt: skip
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument(
        "--shrink-seconds",
        type=float,
        default=None,
        help="wall-clock budget for shrinking (default 600, quick 15)",
    )
    ap.add_argument("--render-only", action="store_true",
                    help="re-render from the existing databases")  # fmt: skip
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    plan = QUICK if args.quick else FULL
    out = args.out or (ROOT / "papers" / ("quick" if args.quick else ""))
    out.mkdir(parents=True, exist_ok=True)
    if args.render_only:
        dbs = {
            f: out / "study" / f"{f}.db"
            for f in plan
            if (out / "study" / f"{f}.db").exists()
        }
    else:
        dbs = run_studies(plan, out, args.workers)
    data = {f: load(db) for f, db in dbs.items()}
    budget = args.shrink_seconds if args.shrink_seconds is not None else (
        15.0 if args.quick else 600.0)  # fmt: skip
    summary = out / "study" / "counterexamples.json"
    if args.render_only and summary.exists():
        cx = json.loads(summary.read_text(encoding="utf-8"))
    else:
        cx = shrink_counterexamples(data, out, budget)
        summary.write_text(json.dumps(cx, indent=1, default=str), encoding="utf-8")
    fdir = out / "study" / "figures"
    fdir.mkdir(parents=True, exist_ok=True)
    figs = [rates_figure(data, fdir / "rates.png")]
    try:
        figs += study.report_plots(list(dbs.values()), fdir)
    except study.StudyMismatch as exc:  # databases of another schema version
        print(f"no study plots: {exc}")
    status = git("status", "--porcelain", "--untracked-files=no")
    commit = git("rev-parse", "--short", "HEAD")
    snap = Path(analysis.__file__).resolve().parents[1]
    if (snap / "SNAPSHOT_COMMIT").exists():  # run from an exported copy
        commit = (snap / "SNAPSHOT_COMMIT").read_text().strip()[:7]
        st = snap / "SNAPSHOT_STATUS"  # optional: `git status` of the export
        status = st.read_text().strip() if st.exists() else ""
    meta = {
        "quick": args.quick,
        "when": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "version": data[next(iter(data))]["study"]["package_version"] if data else "?",
        "commit": commit,
        "dirty": bool(status) and status != "unknown",
        "seconds": time.perf_counter() - t0,
        "workers": args.workers,
    }
    run_file = out / "study" / "run.json"  # the run's own facts, kept for re-renders
    if args.render_only and run_file.exists():
        meta.update(json.loads(run_file.read_text(encoding="utf-8")))
    else:
        keep = ("when", "commit", "dirty", "seconds", "workers")
        run_file.write_text(json.dumps({k: meta[k] for k in keep}), encoding="utf-8")
    text = render(data, cx, figs, out, meta)
    (out / "conjecture.md").write_text(text, encoding="utf-8")
    print(f"wrote {out / 'conjecture.md'} ({time.perf_counter() - t0:.0f} s)")
    missing = [s for s in SECTIONS if s not in text]
    if missing:
        print(f"missing sections: {missing}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
