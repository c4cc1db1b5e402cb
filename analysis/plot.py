"""Figures of scenarios, navigation functions, reports and runs (matplotlib).

Every function draws on a given :class:`matplotlib.axes.Axes` (``ax=None``
makes a new figure) and returns the Axes; all of them work headless (Agg).
"""

from __future__ import annotations

__all__: list[str] = []

from ._plot_report import plot_navfn, plot_report, plot_scenario  # noqa: E402

__all__ += ["plot_scenario", "plot_navfn", "plot_report"]

from ._plot_run import animate, animation_format, plot_run  # noqa: E402

__all__ += ["plot_run", "animate", "animation_format"]
