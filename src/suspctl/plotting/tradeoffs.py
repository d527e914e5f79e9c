"""Plots of design trade-offs: Pareto fronts, peaks against limits and gain studies.

They plot Pareto fronts, scatter of designs, peaks against limits, and parametric gain
studies.

Moved verbatim from the former ``plotting.py`` (issue 25); :mod:`suspctl.plotting`
re-exports the public names.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ..signals import unit as signal_unit
from .axes import (
    _STYLES,
    _place_labels,
    _plain,
    axes_for,
    label_axes,
)

__all__ = ["plot_gain_studies", "plot_limits", "plot_pareto", "plot_scatter"]


def plot_pareto(F: np.ndarray, xlabel: str, ylabel: str, knee=None, others: dict | None = None,
                title: str | None = None, ax=None) -> Figure:
    """Pareto front with an optional knee point and labelled extra points.

    Parameters
    ----------
    F : numpy.ndarray
        Objective values (n, 2) of the front, in the units of the axis labels.
    xlabel, ylabel : str
        Axis labels with units.
    knee : (float, float), optional
        The chosen point, marked with a star.
    others : dict, optional
        ``{label: (x, y)}``, e.g. published designs.
    title : str, optional
        Axes title.
    ax : Axes, optional
        Draw on this Axes instead of a new Figure.
    """
    fig, (ax,) = axes_for(ax, 1, (6.5, 4.4))
    F = np.asarray(F, dtype=float)
    order = np.argsort(F[:, 0])
    ax.plot(F[order, 0], F[order, 1], "o-", ms=3, lw=0.8, label="Pareto front")
    if knee is not None:
        ax.plot(knee[0], knee[1], "r*", ms=14, label="knee (chosen)")
    for lab, (x, y) in (others or {}).items():
        ax.plot(x, y, "s", ms=7, mfc="none", label=lab)
    label_axes(ax, xlabel, ylabel, title)
    _plain(fig)
    return fig


def plot_scatter(points: dict, xlabel: str, ylabel: str, size: dict | None = None,
                 title: str | None = None, ax=None) -> Figure:
    """Labelled scatter of designs (``points = {label: (x, y)}``), e.g. a comfort vs
    road-holding trade-off.  Labels are moved apart where points lie close together.

    Parameters
    ----------
    points : dict
        ``{label: (x, y)}`` in the units of the axis labels.
    xlabel, ylabel : str
        Axis labels with units.
    size : dict, optional
        ``{label: value}`` of a third metric, encoded as marker size.
    title : str, optional
        Axes title.
    ax : Axes, optional
        Draw on this Axes instead of a new Figure.
    """
    fig, (ax,) = axes_for(ax, 1, (6.5, 4.4))
    radius = {}
    for lab, (x, y) in points.items():
        s = 40 if size is None else 40 + 400 * size[lab] / max(size.values())
        ax.scatter([x], [y], s=s, label=lab, alpha=0.8)
        radius[lab] = 0.5 * np.sqrt(s)  # marker radius [pt]
    ax.margins(0.12)
    _place_labels(ax, [(x, y, lab, radius[lab]) for lab, (x, y) in points.items()],
                  fontsize=8, avoid=[(x, y, radius[lab]) for lab, (x, y) in points.items()])
    label_axes(ax, xlabel, ylabel, title, legend=None)
    _plain(fig)
    return fig


def plot_limits(points: dict, xlabel: str, title: str | None = None, ax=None) -> Figure:
    """Comfort against the use of the limit set, one marker per design.

    ``points = {label: (comfort, usage, within)}``: ``usage`` is the largest ratio of a
    peak to its limit (travel/stroke, tyre-load ratio/1, force/force limit), so the
    line at 1 is the limit set; filled markers meet every limit, hollow ones do not.

    Parameters
    ----------
    points : dict
        ``{label: (comfort, usage, within)}``: comfort in the unit of ``xlabel``, usage
        [-], within (bool) every limit met.
    xlabel : str
        Label of the comfort axis, with unit.
    title : str, optional
        Axes title.
    ax : Axes, optional
        Draw on this Axes instead of a new Figure.
    """
    fig, (ax,) = axes_for(ax, 1, (6.5, 4.4))
    for i, (lab, (x, y, within)) in enumerate(points.items()):
        colour = f"C{i % 10}"
        ax.scatter([x], [y], s=60, marker="o" if within else "X", alpha=0.85,
                   facecolors=colour if within else "none", edgecolors=colour,
                   label=lab if within else f"{lab} (outside limits)")
        ax.annotate(lab, (x, y), fontsize=8, xytext=(5, 5), textcoords="offset points")
    ax.axhline(1.0, color="k", lw=1, ls="--")
    ax.annotate("limit set (stroke, tyre-load ratio 1, force)", (0.01, 1.0),
                xycoords=("axes fraction", "data"), fontsize=7, xytext=(0, 3),
                textcoords="offset points")
    label_axes(ax, xlabel, "largest peak / limit [-]", title, legend=7)
    return fig


def plot_gain_studies(studies: dict, response_label: str, degrees: bool = True,
                      title: str | None = None, ax=None) -> Figure:
    """Parametric gain studies (:class:`suspctl.design.PidStudy`): RMS and overshoot of
    the step response against each gain (log axes).

    The overshoot axis turns symmetric-logarithmic (linear to 10 %, logarithmic
    above) when one sweep overshoots by more than 100 %, so a sweep that explodes
    does not flatten the others.

    Parameters
    ----------
    studies : dict
        ``{gain name: PidStudy}``.
    response_label : str
        Name of the response signal, for the axis labels.
    degrees : bool
        Show an angular response's RMS in degrees.
    title : str, optional
        Figure title.
    ax : (Axes, Axes), optional
        RMS and overshoot Axes to draw into.
    """
    fig, (ax1, ax2) = axes_for(ax, 2, (7.5, 5.0))
    k = np.degrees(1.0) if degrees else 1.0
    unit = "deg" if degrees else signal_unit(response_label)
    worst = 0.0
    for i, (gain, s) in enumerate(studies.items()):
        style = _STYLES[i % len(_STYLES)]
        ax1.loglog(s.values, k * s.rms, "o" + style, ms=3, label=gain)
        over = np.where(np.isfinite(s.overshoot_pct), s.overshoot_pct, np.nan)
        if np.isfinite(over).any():
            worst = max(worst, float(np.nanmax(over)))
        ax2.semilogx(s.values, over, "o" + style, ms=3, label=gain)
    if worst > 100.0:
        ax2.set_yscale("symlog", linthresh=10.0, linscale=1.0)
        ax2.set_ylabel(f"{response_label} overshoot [%]\n(linear to 10 %, log above)")
    else:
        ax2.set_ylabel(f"{response_label} overshoot [%]")
    ax1.set_ylabel(f"RMS {response_label} [{unit}]")
    ax2.set_xlabel("gain, others zero [N·m/rad | N·m/(rad·s) | N·m·s/rad]")
    for a in (ax1, ax2):
        a.grid(True, which="both", alpha=0.3)
    ax1.legend(fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    _plain(fig)
    return fig
