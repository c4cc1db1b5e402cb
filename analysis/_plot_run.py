"""Figures and animations of simulated runs.

Private implementation of :func:`analysis.plot.plot_run` and
:func:`analysis.plot.animate`.  Links are drawn green while they hold with
no constraint near, orange when a range or line-of-sight constraint is
active (within ``range_margin`` / ``los_margin`` of failing) and red when
lost.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ._plot_report import _axes, _world

__all__ = ["plot_run", "animate", "link_states"]

_KEPT, _ACTIVE, _LOST = "tab:green", "tab:orange", "tab:red"


def link_states(result, scenario, k: int) -> np.ndarray:
    """State of each link of G* at tick ``k``: 0 kept, 1 constraint active, 2 lost.

    Examples
    --------
    >>> from analysis import Scenario, SimulationResult
    >>> from topo import Disk, SphereWorld
    >>> s = Scenario(SphereWorld(Disk([0, 0], 5)), [[0, 0], [1, 0]], [[0, 1], [1, 1]],
    ...              [(0, 1)], 3.0)
    >>> r = SimulationResult.empty(2, s.links)
    >>> r.positions[0] = s.starts
    >>> link_states(r, s, 0).tolist()
    [0]
    """
    from ._sim.geometry import link_clearance

    P = result.positions[k]
    L = scenario.link_array
    if len(L) == 0:
        return np.zeros(0, int)
    d = np.hypot(*(P[L[:, 1]] - P[L[:, 0]]).T)
    c = link_clearance(scenario.world, P[L[:, 0]], P[L[:, 1]])
    ctl = scenario.control
    lost = (d > scenario.rho_max) | (c < 0)
    act = (d >= scenario.rho_max - ctl.range_margin) | (c <= ctl.los_margin)
    return np.where(lost, 2, np.where(act, 1, 0))


def _tick(result, time) -> int:
    if time is None:
        return len(result.times) - 1
    return int(np.clip(np.searchsorted(result.times, time, side="right") - 1, 0, None))


def _draw_links(ax, scenario, P, states, lw=1.6):
    artists = []
    for (i, j), st in zip(scenario.links, states, strict=True):
        color = (_KEPT, _ACTIVE, _LOST)[st]
        (ln,) = ax.plot(
            *P[[i, j]].T, color=color, lw=lw, ls="--" if st == 2 else "-", zorder=4
        )
        artists.append(ln)
    return artists


def plot_run(result, scenario, ax=None, snapshots: int = 4, time: float | None = None):
    """Trajectories of a run, with snapshots of the swarm like the paper's frames.

    Parameters
    ----------
    result : SimulationResult
    scenario : Scenario
    ax : matplotlib.axes.Axes, optional
    snapshots : int
        Faint snapshots of robots and links at evenly spaced ticks (0: none).
    time : float, optional
        Draw the run only up to this time (a frame); default: the whole run.

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from analysis import Scenario, simulate
    >>> from topo import Disk, SphereWorld
    >>> s = Scenario(SphereWorld(Disk([0, 0], 5)), [[0, 0], [1, 0]], [[0, 1], [1, 1]],
    ...              [(0, 1)], 3.0)
    >>> ax = plot_run(simulate(s, dt=0.1), s)
    >>> ax.get_aspect()
    1.0
    """
    ax = _axes(ax)
    _world(ax, scenario.world)
    k = _tick(result, time)
    X = result.positions[: k + 1]
    for i in range(X.shape[1]):
        ax.plot(X[:, i, 0], X[:, i, 1], color="tab:blue", lw=0.8, alpha=0.6, zorder=2)
    ax.scatter(
        *scenario.goals.T, marker="x", color="black", s=30, zorder=3, label="goals"
    )
    if snapshots > 0 and k > 0:
        for s_k in np.linspace(0, k, snapshots + 2)[1:-1].astype(int):
            P = result.positions[s_k]
            for (i, j), st in zip(
                scenario.links, link_states(result, scenario, s_k), strict=True
            ):
                ax.plot(
                    *P[[i, j]].T,
                    color=(_KEPT, _ACTIVE, _LOST)[st],
                    lw=0.8,
                    alpha=0.45,
                    zorder=3,
                )
            ax.scatter(*P.T, s=14, color="tab:red", alpha=0.45, zorder=4)
    P = result.positions[k]
    _draw_links(ax, scenario, P, link_states(result, scenario, k))
    ax.scatter(
        *P.T, s=36, color="tab:red", edgecolor="black", lw=0.5, zorder=5, label="robots"
    )
    title = f"t = {result.times[k]:.2f} s"
    ax.set_title(title if time is not None else f"outcome {result.outcome}, {title}")
    if time is not None:  # a frame: the caller's figure carries the legend
        return ax
    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], color=c, lw=1.5, label=lab)
        for c, lab in (
            (_KEPT, "link kept"),
            (_ACTIVE, "constraint active"),
            (_LOST, "link lost"),
        )
    ]
    handles += [
        Line2D([], [], color="tab:blue", lw=0.8, label="trajectories"),
        Line2D([], [], ls="", marker="x", color="black", label="goals"),
    ]
    ax.legend(handles=handles, loc="lower left", fontsize=7, framealpha=0.85)
    return ax


def animation_format(path) -> str:
    """The animation format of ``path`` (``".gif"`` or ``".mp4"``), or ValueError.

    What :func:`animate` accepts: a ``.gif`` (Pillow), or an ``.mp4`` when
    imageio-ffmpeg is installed.  Callers check a path with it before a long
    run.

    Examples
    --------
    >>> animation_format("run.GIF")
    '.gif'
    >>> animation_format("run.png")
    Traceback (most recent call last):
    ...
    ValueError: animation must be .gif or .mp4, got 'run.png'
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"animation must be .gif or .mp4, got {p.name!r}")
    if suffix == ".mp4":
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            raise ValueError(
                "an .mp4 animation needs imageio-ffmpeg (pip install imageio-ffmpeg)"
            ) from None
    return suffix


def animate(
    result, scenario, path, *, fps: int = 20, max_frames: int = 200, dpi: int = 90
):
    """Write an animation of a run: GIF (Pillow) or MP4 (imageio-ffmpeg).

    Links are green when kept, orange when a constraint is active and red
    when lost, with a time label.  At most ``max_frames`` evenly spaced ticks
    (always the first and the last) are drawn.

    Returns
    -------
    pathlib.Path
        The file written.

    Raises
    ------
    ValueError
        For a suffix other than ``.gif`` / ``.mp4``, or ``.mp4`` without
        imageio-ffmpeg.

    Examples
    --------
    >>> import matplotlib, tempfile, pathlib
    >>> matplotlib.use("Agg")
    >>> from analysis import Scenario, simulate
    >>> from topo import Disk, SphereWorld
    >>> s = Scenario(SphereWorld(Disk([0, 0], 5)), [[0, 0], [1, 0]], [[0, 1], [1, 1]],
    ...              [(0, 1)], 3.0)
    >>> out = animate(simulate(s, dt=0.1), s, pathlib.Path(tempfile.mkdtemp()) / "a.gif",
    ...               max_frames=5)
    >>> out.stat().st_size > 0
    True
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    p = Path(path)
    suffix = animation_format(p)
    if suffix == ".mp4":
        import imageio_ffmpeg
    T = len(result.times)
    ticks = np.unique(np.linspace(0, T - 1, min(max_frames, T)).astype(int))
    fig = Figure(figsize=(6.4, 6.4), dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    _world(ax, scenario.world)
    ax.scatter(*scenario.goals.T, marker="x", color="black", s=30, zorder=3)
    fig.tight_layout()
    # static background drawn once; the moving artists are blitted on it
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    trails = [
        ax.plot([], [], color="tab:blue", lw=0.8, alpha=0.6, animated=True)[0]
        for _ in range(scenario.n_robots)
    ]
    links = [
        ax.plot([], [], lw=1.6, zorder=4, animated=True)[0] for _ in scenario.links
    ]
    dots = ax.scatter(
        *result.positions[0].T,
        s=36,
        color="tab:red",
        edgecolor="black",
        lw=0.5,
        zorder=5,
        animated=True,
    )
    label = ax.text(
        0.02, 0.97, "", transform=ax.transAxes, va="top", fontsize=10, animated=True
    )
    frames = []
    for k in ticks:
        P = result.positions[k]
        for i, ln in enumerate(trails):
            ln.set_data(
                result.positions[: k + 1, i, 0], result.positions[: k + 1, i, 1]
            )
        states = link_states(result, scenario, k)
        for (i, j), ln, st in zip(scenario.links, links, states, strict=True):
            ln.set_data(*P[[i, j]].T)
            ln.set_color((_KEPT, _ACTIVE, _LOST)[st])
            ln.set_linestyle("--" if st == 2 else "-")
        dots.set_offsets(P)
        label.set_text(f"t = {result.times[k]:.2f} s")
        canvas.restore_region(background)
        for art in (*trails, *links, dots, label):
            ax.draw_artist(art)
        canvas.blit(fig.bbox)
        frames.append(np.asarray(canvas.buffer_rgba())[..., :3].copy())
    if suffix == ".gif":
        from matplotlib.colors import to_rgb
        from PIL import Image

        # one palette for every frame: quantize a strip holding the first
        # and last frames and swatches of the link colours, then map frames
        # onto it without dithering (fast)
        sw = np.zeros((8, frames[0].shape[1], 3), np.uint8)
        for c, col in enumerate((_KEPT, _ACTIVE, _LOST, "tab:blue", "tab:red")):
            sw[:, c * 8 : c * 8 + 8] = np.round(np.array(to_rgb(col)) * 255)
        strip = Image.fromarray(np.concatenate([frames[0], frames[-1], sw]))
        pal = strip.quantize(colors=64, method=Image.Quantize.MEDIANCUT)
        imgs = [
            Image.fromarray(f).quantize(palette=pal, dither=Image.Dither.NONE)
            for f in frames
        ]
        imgs[0].save(
            p,
            save_all=True,
            append_images=imgs[1:],
            duration=int(round(1000 / fps)),
            loop=0,
        )
    else:
        h, w = frames[0].shape[:2]
        gen = imageio_ffmpeg.write_frames(str(p), (w, h), fps=fps, macro_block_size=1)
        gen.send(None)
        for f in frames:
            gen.send(np.ascontiguousarray(f))
        gen.close()
    return p
