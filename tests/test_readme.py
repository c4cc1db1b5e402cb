"""The README's library examples run as written.

Convention: a fenced ```` ```python ```` block whose previous line is
``<!-- doctest -->`` is an example; it is run from the repository root in a
fresh namespace and must not raise (its own asserts are the checks).  Other
blocks are sketches and are not run.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
BLOCK = re.compile(r"^<!-- doctest -->\n```python\n(.*?)^```", re.M | re.S)


def _blocks() -> list[tuple[int, str]]:
    text = README.read_text(encoding="utf-8")
    return [
        (text.count("\n", 0, m.start()) + 2, m.group(1)) for m in BLOCK.finditer(text)
    ]


BLOCKS = _blocks()


def test_library_examples_for_other_planners_are_marked():
    text = "\n".join(code for _, code in BLOCKS)
    for api in ("NavigationFunctions", "feasible_direction", "Controller",
                "crossing_word", "comm_graph"):  # fmt: skip
        assert api in text, f"no doctest block uses {api}"


def test_marker_only_before_python_fences():
    lines = README.read_text(encoding="utf-8").splitlines()
    marks = [k for k, line in enumerate(lines) if line.strip() == "<!-- doctest -->"]
    assert len(marks) == len(BLOCKS)
    assert all(lines[k + 1] == "```python" for k in marks)


@pytest.mark.parametrize("line, code", BLOCKS, ids=[f"line{n}" for n, _ in BLOCKS])
def test_readme_block_runs(line: int, code: str, monkeypatch):
    monkeypatch.chdir(ROOT)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    exec(compile(code, f"README.md:{line}", "exec"), {"__name__": "__readme__"})  # noqa: S102
