"""``papers/run_study.py --quick`` runs end to end and renders every section."""

from __future__ import annotations

import sqlite3
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "papers" / "run_study.py"


def _sections() -> list[str]:
    text = SCRIPT.read_text(encoding="utf-8")
    start = text.index("SECTIONS = (")
    block = text[start : text.index(")", start)]
    return [line.strip().strip('",') for line in block.splitlines()[1:] if "##" in line]


def test_quick_study_renders_every_section(tmp_path: Path):
    cmd = [sys.executable, str(SCRIPT), "--quick", "--out", str(tmp_path)]
    cmd += ["--shrink-seconds", "5", "--workers", "2"]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    report = (tmp_path / "conjecture.md").read_text(encoding="utf-8")
    sections = _sections()
    assert len(sections) == 10
    for s in sections:
        assert s in report, s
    db = tmp_path / "study" / "tiny.db"
    with sqlite3.connect(db) as con:
        n = con.execute("SELECT COUNT(*) FROM trials").fetchone()[0]
        verdicts = dict(
            con.execute("SELECT verdict, COUNT(*) FROM trials GROUP BY verdict")
        )
    assert n == 3
    # the verdict table is computed from the database, not typed
    for v in ("covered", "open", "infeasible"):
        k = verdicts.get(v, 0)
        assert f"{k}/{n} = " in report
    assert "| `tiny` | 3 | 0 |" in report  # setup row: trials, errors
    for png in ("rates.png", "tiny-outcomes.png", "tiny-margins.png"):
        assert (tmp_path / "study" / "figures" / png).stat().st_size > 1000
    assert "(rule" in report or "Rule:" in report
