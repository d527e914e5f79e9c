"""Shared figure plumbing: axes, labels with units, line styles and angle units.

It gives the axes a plot draws into (new or given), labels with units, line styles,
angle units, and labels placed clear of each other.

Moved verbatim from the former ``plotting.py`` (issue 25); :mod:`suspctl.plotting`
re-exports the public names.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ..signals import unit as signal_unit

__all__ = ["axes_for", "label_axes"]


_ANGLE_TO_DEG = {"rad": ("deg", np.degrees(1.0)), "rad/s": ("deg/s", np.degrees(1.0)),
                 "rad/s²": ("deg/s²", np.degrees(1.0))}


_STYLES = ("-", "--", ":", "-.")


def axes_for(ax, n: int, figsize, sharex: bool = True):
    """The Figure and ``n`` Axes a plot draws on: the caller's, or those of a new
    constrained-layout Figure stacked in one column.

    Parameters
    ----------
    ax : matplotlib.axes.Axes, sequence of Axes or None
        Axes to draw on (exactly ``n``), or None for a new Figure.
    n : int
        Number of Axes the plot needs.
    figsize : tuple of float
        (width, height) of a new Figure [inch].
    sharex : bool
        New Axes share the x axis.

    Returns
    -------
    (Figure, list of Axes)

    Raises
    ------
    ValueError
        ``ax`` holds a number of Axes other than ``n``.
    """
    if ax is None:
        fig = Figure(figsize=figsize, layout="constrained")
        return fig, list(fig.subplots(n, 1, sharex=sharex, squeeze=False)[:, 0])
    axes = list(ax) if isinstance(ax, (list, tuple, np.ndarray)) else [ax]
    if len(axes) != n:
        raise ValueError(f"ax: this plot needs {n} Axes, got {len(axes)}")
    return axes[0].figure, axes


def label_axes(ax, xlabel: str, ylabel: str, title: str | None = None,
               legend: float | None = 8) -> None:
    """The finishing touches of a one-Axes plot: axis labels, a light grid, the
    legend and the title (10 pt).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The Axes.
    xlabel, ylabel : str
        Axis labels with units.
    title : str, optional
        Axes title.
    legend : float or None
        Font size of the legend [pt]; None: no legend.
    """
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    if legend is not None:
        ax.legend(fontsize=legend)
    if title:
        ax.set_title(title, fontsize=10)


def _plain(fig) -> None:
    """No offset notation or scientific multipliers on linear axes."""
    for a in fig.axes:
        for axis in (a.xaxis, a.yaxis):
            fmt = axis.get_major_formatter()
            if hasattr(fmt, "set_useOffset"):
                fmt.set_useOffset(False)


def _same(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape:
        return False
    scale = max(float(np.nanmax(np.abs(b))) if b.size else 0.0, 1e-300)
    return bool(np.nanmax(np.abs(a - b)) <= 1e-3 * scale)


def _overlap_labels(curves: dict) -> dict:
    """Legend labels, with "(on top of X)" for a curve equal to an earlier one."""
    labels, seen = {}, []
    for lab, (x, y) in curves.items():
        twin = next((other for other, ox, oy in seen if _same(ox, x) and _same(oy, y)), None)
        labels[lab] = lab if twin is None else f"{lab} (on top of {twin})"
        seen.append((lab, x, y))
    return labels


def _place_labels(ax, points, fontsize: float = 7.0, avoid=()) -> None:
    """Annotate ``(x, y, text)`` points, moving each label to the first offset whose
    box overlaps neither a label already placed nor a marker at ``avoid`` (x, y)
    (display coordinates)."""
    fig = ax.figure
    ax.autoscale_view()
    dpi = fig.dpi
    h = fontsize * dpi / 72.0 * 1.3
    placed = []
    for p in avoid:  # (x, y) or (x, y, radius [pt])
        px, py = ax.transData.transform(p[:2])
        r = (p[2] if len(p) > 2 else 5.0) * dpi / 72.0
        placed.append((px - r, py - r, px + r, py + r))
    offsets = [(4, 4), (4, -12), (-4, 8), (4, 16), (-4, -20), (4, 28), (4, -32), (4, 40),
               (16, 0), (-16, 0), (16, -14), (-16, 14), (24, 10), (-24, -10)]
    for x, y, text, *radius in points:
        if radius:  # start outside the point's own marker
            offsets_here = [(dx + np.sign(dx) * radius[0], dy) for dx, dy in offsets]
        else:
            offsets_here = offsets
        px, py = ax.transData.transform((x, y))
        w = 0.62 * fontsize * dpi / 72.0 * len(text)
        best = offsets_here[0]
        for dx, dy in offsets_here:
            ox, oy = px + dx * dpi / 72.0, py + dy * dpi / 72.0
            x0, x1 = (ox, ox + w) if dx >= 0 else (ox - w, ox)
            box = (x0, oy, x1, oy + h)
            if not any(box[0] < b[2] and b[0] < box[2] and box[1] < b[3] and b[1] < box[3]
                       for b in placed):
                best = (dx, dy)
                placed.append(box)
                break
        else:
            placed.append((px, py, px + w, py + h))
        ax.annotate(text, (x, y), fontsize=fontsize, xytext=best, textcoords="offset points",
                    ha="left" if best[0] >= 0 else "right")


def _scale(name: str, degrees: bool) -> tuple[float, str]:
    u = signal_unit(name)
    if degrees and u in _ANGLE_TO_DEG:
        new, k = _ANGLE_TO_DEG[u]
        return k, new
    return 1.0, u


#: legend keywords that put it beside the axes, never over the data
_OUTSIDE = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "borderaxespad": 0.0}
