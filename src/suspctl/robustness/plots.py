"""Figures of robustness results (histograms, worst case versus a quantity).

Like :mod:`suspctl.plotting`: figures from results, built without pyplot, never
computing a result.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ..plotting import axes_for, label_axes

__all__ = ["plot_histograms", "plot_worst_versus"]


def plot_histograms(samples: dict, xlabel: str, limit: float | None = None,
                    title: str | None = None, bins: int = 40, ax=None) -> Figure:
    """Overlaid histograms (probability density) of one metric per design; infinite
    values (unstable samples) are counted in the legend, not drawn.

    Parameters
    ----------
    samples : dict
        ``{design label: array of the metric's values}``.
    xlabel : str
        Axis label: the metric and its unit.
    limit : float, optional
        A requirement's limit, drawn as a dashed line (metric's unit).
    title : str, optional
        Axes title.
    bins : int
        Number of bins, shared by all designs.
    ax : matplotlib.axes.Axes, optional
        Draw on this Axes instead of a new Figure.
    """
    fig, (ax,) = axes_for(ax, 1, (6.5, 4.0))
    finite = [np.asarray(v, float)[np.isfinite(v)] for v in samples.values()]
    allv = np.concatenate([f for f in finite if f.size]) if any(f.size for f in finite) else \
        np.array([0.0, 1.0])
    edges = np.linspace(allv.min(), allv.max() if allv.max() > allv.min() else allv.min() + 1,
                        bins + 1)
    for (lab, v), f in zip(samples.items(), finite):
        bad = int(np.size(v) - f.size)
        ax.hist(f, bins=edges, histtype="step", lw=1.2, density=True,
                label=lab + (f" ({bad} unstable/inf)" if bad else ""))
    if limit is not None:
        ax.axvline(limit, color="k", ls="--", lw=0.8, label=f"limit {limit:g}")
    label_axes(ax, xlabel, "probability density [1/unit]", title, legend=7)
    return fig


def plot_worst_versus(x, curves: dict, xlabel: str, ylabel: str, nominal: float | None = None,
                      title: str | None = None, ax=None) -> Figure:
    """Worst case of a metric against one uncertain quantity, one line per design.

    Parameters
    ----------
    x : array_like
        Values of the uncertain quantity (its unit).
    curves : dict
        ``{design label: worst metric at each x}``.
    xlabel, ylabel : str
        Axis labels with units.
    nominal : float, optional
        The quantity's nominal value, drawn as a dotted line.
    title : str, optional
        Axes title.
    ax : matplotlib.axes.Axes, optional
        Draw on this Axes instead of a new Figure.
    """
    fig, (ax,) = axes_for(ax, 1, (6.5, 4.0))
    for lab, y in curves.items():
        ax.plot(x, y, "o-", ms=3, lw=1.0, label=lab)
    if nominal is not None:
        ax.axvline(nominal, color="k", ls=":", lw=0.8, label="nominal")
    label_axes(ax, xlabel, ylabel, title, legend=7)
    return fig
