"""analysis.plot.plot_run and animate: headless, equal aspect, files written."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from PIL import Image  # noqa: E402

from analysis import simulate  # noqa: E402
from analysis._plot_run import link_states  # noqa: E402
from analysis.plot import animate, plot_run  # noqa: E402

from .test_simulate import range_case  # noqa: E402


@pytest.fixture(scope="module")
def run():
    s = range_case()  # robot 1 runs ahead: paper mode loses the link
    return s, simulate(s), simulate(s, mode="paper")


def test_plot_run_draws_on_given_axes(run, tmp_path):
    s, r, _ = run
    fig, ax = plt.subplots()
    out = plot_run(r, s, ax=ax, snapshots=3)
    assert out is ax and ax.get_aspect() == 1.0
    assert ax.get_title() == f"outcome {r.outcome}, t = {r.times[-1]:.2f} s"
    assert {t.get_text() for t in ax.get_legend().get_texts()} >= {
        "link kept",
        "link lost",
    }
    fig.savefig(tmp_path / "a.png")
    plt.close(fig)
    assert (tmp_path / "a.png").stat().st_size > 0


def test_frame_at_a_time(run):
    s, r, _ = run
    ax = plot_run(r, s, snapshots=0, time=1.0)
    assert ax.get_title() == "t = 1.00 s"
    plt.close(ax.figure)


def test_link_states_follow_margins(run):
    s, r, paper = run
    states = np.array([link_states(r, s, k)[0] for k in range(len(r.times))])
    assert 2 not in states and 1 in states  # margin mode: active, never lost
    lost = [link_states(paper, s, k)[0] for k in range(len(paper.times))]
    assert 2 in lost


def test_animate_gif(run, tmp_path):
    s, r, _ = run
    p = animate(r, s, tmp_path / "a.gif", max_frames=12)
    im = Image.open(p)
    assert im.format == "GIF" and im.n_frames == 12


def test_animate_refuses_other_suffixes(run, tmp_path):
    s, r, _ = run
    with pytest.raises(ValueError, match="gif or .mp4"):
        animate(r, s, tmp_path / "a.avi")
