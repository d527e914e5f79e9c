"""Figures from results.  Plotting never computes a result and never shows a window.

Every function returns a :class:`matplotlib.figure.Figure` built without pyplot (no
global state, no interactive backend: rendering to a file uses Agg), with units on
every axis.  Convert with :func:`figure_svg` / :func:`figure_png` for reports.

Every function also takes ``ax=``: an existing Axes (or, for the multi-axis plots, a
sequence of Axes) to draw into -- e.g. a subplot of a notebook figure made with
pyplot -- and then returns that Axes' figure.  Axes never use offset notation
("1e-5+8.307e-1"); curves of one plot differ in line style as well as colour, and
a curve lying on another one says so in the legend.

One job per module: :mod:`~suspctl.plotting.axes` (shared plumbing: axes, labels,
styles), :mod:`~suspctl.plotting.histories` (time histories),
:mod:`~suspctl.plotting.frequency` (frequency responses and margins),
:mod:`~suspctl.plotting.poles` (pole maps), :mod:`~suspctl.plotting.tradeoffs` (Pareto
fronts, scatter, limits, gain studies) and :mod:`~suspctl.plotting.export` (SVG/PNG).
Every name is importable from ``suspctl.plotting`` as before.
"""

from .axes import axes_for, label_axes
from .export import figure_png, figure_svg
from .frequency import plot_frequency_responses
from .histories import plot_response, plot_responses, plot_road, plot_trace
from .poles import plot_poles
from .tradeoffs import plot_gain_studies, plot_limits, plot_pareto, plot_scatter

__all__ = [
    "plot_responses",
    "plot_response",
    "plot_frequency_responses",
    "plot_poles",
    "plot_road",
    "axes_for",
    "label_axes",
    "plot_pareto",
    "plot_scatter",
    "plot_limits",
    "plot_gain_studies",
    "plot_trace",
    "figure_svg",
    "figure_png",
]
