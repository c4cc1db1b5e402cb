"""Shared plumbing for the ``papers/fig*.py`` scripts (not a public API).

Each script parses ``--out DIR`` (default ``papers/figures``), prints one
line per check it makes (``ok`` or ``FAIL``) and exits 1 when any check
failed, 0 otherwise.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
FIGURES = ROOT / "papers" / "figures"

if str(ROOT) not in sys.path:  # run as `python papers/figN.py` from anywhere
    sys.path.insert(0, str(ROOT))


def parser(description: str) -> argparse.ArgumentParser:
    """An argument parser with the common ``--out DIR`` option."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument(
        "--out",
        type=Path,
        default=FIGURES,
        help=f"directory for the PNGs (default: {FIGURES.relative_to(ROOT)})",
    )
    return p


class Checks:
    """Print each check as it is made; remember whether any failed."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.failed: list[str] = []
        self.written: list[Path] = []

    def __call__(self, ok: bool, text: str) -> bool:
        print(f"  [{'ok' if ok else 'FAIL'}] {text}")
        if not ok:
            self.failed.append(text)
        return bool(ok)

    def save(self, fig, out: Path, filename: str, dpi: int = 130) -> Path:
        out.mkdir(parents=True, exist_ok=True)
        path = out / filename
        fig.savefig(path, dpi=dpi, bbox_inches="tight")
        self.written.append(path)
        print(f"  wrote {path}")
        return path

    def exit_status(self) -> int:
        if self.failed:
            print(f"{self.name}: {len(self.failed)} check(s) FAILED")
            return 1
        print(f"{self.name}: all checks passed")
        return 0
