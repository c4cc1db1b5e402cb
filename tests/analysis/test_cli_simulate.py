"""``swarmlink simulate``: exit statuses, outputs, refusals (CliRunner + one subprocess)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from analysis import Control, Scenario, SimulationResult, save_scenario
from analysis.cli import main
from topo import Disk, Polygon, SphereWorld, World

from .test_simulate import range_case

FIG7 = Path(__file__).resolve().parents[2] / "examples" / "fig7.json"
DISK = SphereWorld(Disk([0, 0], 10), [Disk([0, 0], 1)])


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def write(tmp_path, s: Scenario, name="s.json"):
    p = tmp_path / name
    save_scenario(s, p)
    return p


@pytest.fixture
def easy(tmp_path):
    w = SphereWorld(Disk([0, 0], 10), [Disk([0, 3], 1)])
    s = Scenario(
        w,
        [[-5, 0], [-3, 0]],
        [[3, 0], [5, 0]],
        [(0, 1)],
        3.0,
        Control(dt=0.05, max_time=30),
    )
    return write(tmp_path, s)


@pytest.fixture
def deadlock(tmp_path):
    s = Scenario(
        DISK,
        [[-3, 0.5], [-3, -0.5]],
        [[3, 0.5], [3, -0.5]],
        [(0, 1)],
        3.0,
        Control(dt=0.05, max_time=25, stall_window=5.0),
    )
    return write(tmp_path, s)


def test_success_exits_0_and_writes_outputs(easy, tmp_path):
    out, png, gif = tmp_path / "run.json", tmp_path / "run.png", tmp_path / "run.gif"
    r = run("simulate", easy, "--out", out, "--plot", png, "--animate", gif)
    assert r.exit_code == 0, r.output
    assert r.stdout.startswith("s.json: success after")
    assert "links of G* kept throughout: yes" in r.stdout
    run_ = SimulationResult.load(out)
    assert run_.outcome == "success"
    assert png.read_bytes()[:4] == b"\x89PNG"
    assert gif.read_bytes()[:3] == b"GIF"


def test_json_summary(easy):
    r = run("simulate", easy, "--json", "--coupling", "one_sided")
    assert r.exit_code == 0
    d = json.loads(r.stdout)
    assert d["outcome"] == "success" and d["options"]["coupling"] == "one_sided"
    assert set(d) >= {"time", "events", "min_range_margin", "shortened_steps"}


def test_negative_outcome_exits_3(deadlock):
    r = run("simulate", deadlock, "--json")
    assert r.exit_code == 3
    assert json.loads(r.stdout)["outcome"] in ("stalled", "blocked")


def test_paper_mode_link_lost_exits_3(tmp_path):
    s = range_case()  # robot 1 runs ahead: paper mode loses the link
    r = run("simulate", write(tmp_path, s), "--mode", "paper")
    assert r.exit_code == 3
    assert "link_lost" in r.stdout and "deepest violation" in r.stdout


def test_links_broken_at_start_exit_3_one_line(tmp_path):
    s = Scenario(DISK, [[-3, 0], [3, 0]], [[-3, 2], [3, 2]], [(0, 1)], 8.0)
    r = run("simulate", write(tmp_path, s))
    assert r.exit_code == 3
    assert r.stdout == ""
    assert r.stderr == (
        "Error: link (0, 1) does not hold at the start: no line of sight\n"
    )


def test_polygon_world_exit_2_one_line(tmp_path):
    w = World(Disk([0, 0], 10), [Polygon([[-2, -2], [-1, -2], [-1, -1]])])
    s = Scenario(w, [[-5, 0]], [[5, 0]], [], 3.0)
    r = run("simulate", write(tmp_path, s))
    assert r.exit_code == 2
    assert r.stderr == (
        "Error: world.obstacles[0]: polygon obstacle: simulation needs a sphere world\n"
    )
    assert "Traceback" not in r.output


def test_bad_usage_exit_2(easy, tmp_path):
    assert run("simulate", easy, "--mode", "fast").exit_code == 2
    assert run("simulate", tmp_path / "missing.json").exit_code == 2
    r = run("simulate", easy, "--animate", tmp_path / "a.avi")
    assert r.exit_code == 2
    assert r.stderr == (
        "Error: --animate: animation must be .gif or .mp4, got 'a.avi'\n"
    )


def _no_simulation(monkeypatch):
    """Make any simulation fail loudly: the refusals must come before it."""
    import analysis.simulation

    def boom(*a, **k):
        raise AssertionError("simulated although an output path is bad")

    monkeypatch.setattr(analysis.simulation, "simulate", boom)


@pytest.mark.parametrize("bad", ["--out", "--plot", "--animate"])
def test_unwritable_output_refused_before_the_run(easy, tmp_path, monkeypatch, bad):
    _no_simulation(monkeypatch)
    paths = {
        "--out": tmp_path / "run.json",
        "--plot": tmp_path / "run.png",
        "--animate": tmp_path / "run.gif",
    }
    paths[bad] = tmp_path / "no-such-dir" / paths[bad].name
    args = [x for o, p in paths.items() for x in (o, p)]
    r = run("simulate", easy, *args)
    assert r.exit_code == 2
    assert r.stderr == (
        f"Error: {bad}: directory {tmp_path / 'no-such-dir'} does not exist\n"
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.json"]


def test_output_is_a_directory_refused(easy, tmp_path, monkeypatch):
    _no_simulation(monkeypatch)
    for option in ("--out", "--plot", "--animate"):
        r = run("simulate", easy, option, tmp_path)
        assert r.exit_code == 2, option
        assert "is a directory" in r.stderr and "Traceback" not in r.output


def test_failing_writer_leaves_nothing(easy, tmp_path):
    """--out succeeds but --plot fails: neither file (nor a temporary) remains."""
    out, bad_plot = tmp_path / "run.json", tmp_path / "run.notaformat"
    r = run("simulate", easy, "--out", out, "--plot", bad_plot)
    assert r.exit_code == 2
    assert r.stderr.startswith("Error: --plot: ") and r.stderr.count("\n") == 1
    assert "Traceback" not in r.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.json"]


def test_outputs_replace_existing_files_only_on_success(easy, tmp_path):
    out = tmp_path / "run.json"
    out.write_text("old")
    r = run("simulate", easy, "--out", out, "--plot", tmp_path / "p.notaformat")
    assert r.exit_code == 2 and out.read_text() == "old"
    r = run("simulate", easy, "--out", out)
    assert r.exit_code == 0 and SimulationResult.load(out).outcome == "success"


def test_real_subprocess(easy):
    p = subprocess.run(
        [
            sys.executable,
            "-c",
            "from analysis.cli import main; main()",
            "simulate",
            str(easy),
            "--json",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["outcome"] == "success"


def test_huge_world_is_bad_input_not_an_overflow(tmp_path):
    """A radius the loader used to accept crashed the run (OverflowError, exit 1)."""
    p = tmp_path / "huge.json"
    d = json.loads(FIG7.read_text())
    d["world"]["boundary"]["radius"] = 1e308
    p.write_text(json.dumps(d))
    r = run("simulate", p)
    assert r.exit_code == 2 and r.stdout == ""
    assert r.stderr == (
        "Error: world.boundary.radius: must be at most 1e+12 in magnitude, got 1e+308\n"
    )
    assert isinstance(r.exception, SystemExit)
    assert sorted(q.name for q in tmp_path.iterdir()) == ["huge.json"]


@pytest.mark.parametrize(
    ("option", "value"), [("--dt", "nan"), ("--dt", "inf"), ("--max-time", "nan")]
)
def test_non_finite_step_options_refused(easy, monkeypatch, option, value):
    _no_simulation(monkeypatch)
    r = run("simulate", easy, option, value)
    assert r.exit_code == 2 and "Traceback" not in r.output
    # NaN passes click's FloatRange (comparisons are false): the callback
    # names it; inf is above the range's maximum (1e12)
    assert r.stderr.splitlines()[-1].startswith(
        f"Error: Invalid value for '{option}': "
    )
    assert ("must be finite, got nan" in r.stderr) == (value == "nan")


def test_dt_above_max_time_refused_like_the_file_key(easy, monkeypatch):
    _no_simulation(monkeypatch)  # easy: dt 0.05, max_time 30
    r = run("simulate", easy, "--dt", "1", "--max-time", "0.5")
    assert r.exit_code == 2
    assert r.stderr == "Error: --dt: dt 1.0 exceeds max_time 0.5\n"
    r = run("simulate", easy, "--max-time", "0.01")
    assert r.exit_code == 2
    assert r.stderr == "Error: --max-time: dt 0.05 exceeds max_time 0.01\n"
