"""Time-history plots: responses, road inputs and results against one parameter.

They plot responses by output, one response, road inputs, and results traced against one
parameter.

Moved verbatim from the former ``plotting.py`` (issue 25); :mod:`suspctl.plotting`
re-exports the public names.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ..signals import label as signal_label
from ..signals import unit as signal_unit
from .axes import (
    _OUTSIDE,
    _STYLES,
    _overlap_labels,
    _plain,
    _scale,
    axes_for,
)

__all__ = ["plot_response", "plot_responses", "plot_road", "plot_trace"]


def plot_responses(responses: dict, outputs: list[str], title: str | None = None,
                   degrees: bool = True, t_range=None, figsize=None, ax=None) -> Figure:
    """Time histories of ``outputs`` for several responses (one axis per output).

    Parameters
    ----------
    responses : dict
        ``{legend label: Response}`` (:class:`suspctl.sim.Response`).
    outputs : list of str
        Signal names; angles are shown in degrees when ``degrees``.
    title : str, optional
        Figure title.
    degrees : bool
        Show angles [rad, rad/s, rad/s²] in degrees.
    t_range : (float, float), optional
        Time window shown [s].
    figsize : (float, float), optional
        Size of a new figure [inch] (default grows with the number of outputs).
    ax : Axes or sequence of Axes, optional
        One Axes per output to draw into (default: a new figure).

    Returns
    -------
    matplotlib.figure.Figure
    """
    if isinstance(outputs, str):
        outputs = [outputs]
    n = len(outputs)
    fig, axes = axes_for(ax, n, figsize or (7.5, 1.9 * n + 0.8))
    for a, name in zip(axes, outputs):
        k, u = _scale(name, degrees)
        curves = {lab: (resp.t, k * resp[name]) for lab, resp in responses.items()
                  if name in resp}
        labels = _overlap_labels(curves)
        for i, (lab, (t, y)) in enumerate(curves.items()):
            a.plot(t, y, _STYLES[i % len(_STYLES)], label=labels[lab], lw=1.3)
        a.set_ylabel(f"{signal_label(name, with_unit=False)}\n[{u}]", fontsize=8)
        a.grid(True, alpha=0.3)
        if len(curves) > 1 and labels != {k_: k_ for k_ in curves}:
            a.legend(**_OUTSIDE, fontsize=7)
    axes[-1].set_xlabel("time [s]")
    if t_range is not None:
        axes[-1].set_xlim(*t_range)
        for a in axes:  # the y range of the window shown, not of the whole run
            a.relim(visible_only=True)
            lo_hi = [(ln.get_xdata(), ln.get_ydata()) for ln in a.get_lines()]
            ys = [np.asarray(y)[(np.asarray(x) >= t_range[0]) & (np.asarray(x) <= t_range[1])]
                  for x, y in lo_hi]
            ys = [y for y in ys if y.size]
            if ys:
                y0, y1 = min(y.min() for y in ys), max(y.max() for y in ys)
                pad = 0.06 * (y1 - y0) or 1e-12
                a.set_ylim(y0 - pad, y1 + pad)
    if len(responses) > 1 and not axes[0].get_legend():
        axes[0].legend(**_OUTSIDE, fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    _plain(fig)
    return fig


def plot_response(response, outputs, title: str | None = None, degrees: bool = True,
                  t_range=None, ax=None) -> Figure:
    """Named signals of one :class:`~suspctl.sim.Response` (``Response.plot``).

    Parameters
    ----------
    response : Response
        The time response.
    outputs : str or list of str
        Signal names, one panel each.
    title, degrees, t_range, ax
        As in :func:`plot_responses`.

    """
    return plot_responses({response.name or "response": response}, outputs, title=title,
                          degrees=degrees, t_range=t_range, ax=ax)


def plot_road(t, signals: dict, title: str | None = None, ax=None) -> Figure:
    """Road inputs over time.

    Parameters
    ----------
    t : array_like
        Times [s].
    signals : dict
        ``{road input name (road_fl ...): samples at t}`` [m, or m/s for road_vel].
    title : str, optional
        Axes title.
    ax : Axes, optional
        Draw on this Axes instead of a new Figure.
    """
    fig, (ax,) = axes_for(ax, 1, (7.5, 2.6))
    scaled = {n: (t, (1000.0 if signal_unit(n) == "m" else 1.0) * np.asarray(y))
              for n, y in signals.items()}
    labels = _overlap_labels(scaled)
    for i, (name, (tt, y)) in enumerate(scaled.items()):
        ax.plot(tt, y, _STYLES[i % len(_STYLES)], label=labels[name], lw=1.2)
    units = {signal_unit(n) for n in signals}
    ax.set_ylabel("road [mm]" if units == {"m"} else f"road [{', '.join(sorted(units))}]")
    ax.set_xlabel("time [s]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    if title:
        ax.set_title(title, fontsize=10)
    _plain(fig)
    return fig


def plot_trace(x, panels: dict, xlabel: str, refs: dict | None = None, logy=(),
               title: str | None = None) -> Figure:
    """Results traced against one parameter (e.g. tuned gains against a force limit).

    ``panels = {ylabel: {label: y values}}`` draws one panel per entry (log x axis,
    log y for the panels named in ``logy``); ``refs = {ylabel: {label: value}}`` adds
    dashed horizontal reference lines (e.g. a published value).

    Parameters
    ----------
    x : array_like
        Values of the parameter (log axis), in the unit of ``xlabel``.
    panels : dict
        ``{ylabel: {label: y values at x}}``, one panel each.
    xlabel : str
        Label of the parameter axis, with unit.
    refs : dict, optional
        ``{ylabel: {label: value}}`` reference lines.
    logy : sequence of str
        Panels (ylabels) drawn with a log y axis.
    title : str, optional
        Figure title.
    """
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    x = np.asarray(x, dtype=float)
    fig = Figure(figsize=(7.0, 2.3 * len(panels) + 0.6), layout="constrained")
    axes = fig.subplots(len(panels), 1, sharex=True, squeeze=False)[:, 0]
    dashes = [(5, 2), (2, 2), (6, 2, 1, 2), (1, 1)]
    for ax, (ylabel, series) in zip(axes, panels.items()):
        for lab, y in series.items():
            ax.plot(x, np.asarray(y, dtype=float), "o-", ms=4, label=lab)
        for k, (lab, v) in enumerate((refs or {}).get(ylabel, {}).items()):
            ax.axhline(v, lw=1.2, color=f"C{len(series) + k}", dashes=dashes[k % len(dashes)],
                       label=lab)
        ax.set_xscale("log")
        if ylabel in logy:
            ax.set_yscale("log")
        ax.set_ylabel(ylabel, fontsize=8)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    axes[-1].set_xticks(x)
    axes[-1].xaxis.set_major_formatter(ScalarFormatter())
    axes[-1].xaxis.set_minor_formatter(NullFormatter())
    axes[-1].set_xlabel(xlabel)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig
