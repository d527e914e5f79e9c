"""Pole (and zero) maps of modal analyses, with an inset where a pole cluster needs a zoom.

Moved verbatim from the former ``plotting.py`` (issue 25); :mod:`suspctl.plotting`
re-exports the public names.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from .axes import (
    _OUTSIDE,
    _place_labels,
    _plain,
    axes_for,
)

__all__ = ["plot_poles"]


def plot_poles(analyses: dict, title: str | None = None, zeros: dict | None = None,
               zeta_grid=(0.05, 0.1, 0.2, 0.3, 0.5, 0.7), ax=None) -> Figure:
    """Pole map of one or more :class:`ModalAnalysis` results, modes named, with
    optional zeros and a grid of constant damping ratio.

    Parameters
    ----------
    analyses : dict
        ``{legend label: ModalAnalysis}``; the first one's modes are labelled (modes
        of one name lying close together get one label, "wheel hop ×4").
    title : str, optional
        Axes title.
    zeros : dict, optional
        ``{legend label: array of complex zeros}`` [rad/s], drawn as open circles.
    zeta_grid : sequence of float
        Damping ratios drawn as dotted rays from the origin (empty: none).
    ax : Axes, optional
        Draw on this Axes instead of a new Figure.

    Axes in rad/s: real part (decay rate) and imaginary part (damped frequency).
    """
    cut = _zoom_cut([m.eigenvalue for an in analyses.values() for m in an.damped])
    zax = None
    if ax is None and cut is not None:
        # the slow poles crowd near the origin: a second panel zoomed on them
        fig = Figure(figsize=(11.0, 4.6), layout="constrained")
        ax, zax = fig.subplots(1, 2, width_ratios=[3, 2])
    else:
        fig, (ax,) = axes_for(ax, 1, (7.5, 4.6))
    markers = "x+sd^v*"
    for k, (lab, an) in enumerate(analyses.items()):
        lam = np.array([m.eigenvalue for m in an.damped])
        mk = markers[k % len(markers)]
        hollow = mk in "sd^v"
        line, = ax.plot(lam.real, lam.imag, mk, label=lab, ms=8 - k, mew=1.4,
                        mfc="none" if hollow else None)
        ax.plot(lam.real, -lam.imag, mk, color=line.get_color(), ms=8 - k, mew=1.4,
                mfc="none" if hollow else None)
    for lab, z in (zeros or {}).items():
        z = np.asarray(z, dtype=complex).ravel()
        z = z[np.isfinite(z)]
        if z.size:
            ax.plot(z.real, z.imag, "o", mfc="none", ms=8, mew=1.2, label=lab)
    ax.margins(x=0.04, y=0.16)
    if analyses:
        first = next(iter(analyses.values()))
        groups: list[list] = []
        for m in first.damped:
            for g in groups:
                if g[0].name == m.name and abs(g[0].eigenvalue - m.eigenvalue) <= 0.08 * abs(m.eigenvalue):
                    g.append(m)
                    break
            else:
                groups.append([m])
        points = []
        for g in groups:
            lam = np.mean([m.eigenvalue for m in g])
            text = g[0].name + (f" ×{len(g)}" if len(g) > 1 else "")
            points.append((lam.real, abs(lam.imag), text))
        points.sort(key=lambda p: (p[1], p[0]))
        avoid = [(z.real, z.imag) for an in analyses.values() for m in an.damped
                 for z in (m.eigenvalue, np.conj(m.eigenvalue))]
        avoid += [(z.real, z.imag) for zs in (zeros or {}).values()
                  for z in np.asarray(zs, dtype=complex).ravel() if np.isfinite(z)]
        _place_labels(ax, points, avoid=avoid)
    ax.axvline(0.0, color="k", lw=0.8)
    ax.axhline(0.0, color="k", lw=0.5)
    if zeta_grid:
        ax.autoscale_view()
        x0, _ = ax.get_xlim()
        y0, y1 = ax.get_ylim()
        r = np.hypot(min(x0, -1e-9), max(abs(y0), abs(y1))) * 1.5
        for zeta in zeta_grid:
            ang = np.arccos(zeta)
            for sgn in (1, -1):
                ax.plot([0, -r * zeta], [0, sgn * r * np.sin(ang)], ":", color="0.55", lw=0.7,
                        zorder=0)
            yl = 0.93 * y1
            xl = -yl / np.tan(ang) if ang > 1e-9 else x0
            if xl <= x0:  # the ray leaves through the left edge: label it there
                xl = 0.97 * x0
                yl = -xl * np.tan(ang)
            if x0 < xl < 0 and y0 < yl < y1:
                ax.annotate(f"ζ={zeta:g}", (xl, yl), fontsize=6.5, color="0.4",
                            xytext=(2, 0), textcoords="offset points", ha="left")
        ax.set_xlim(x0, max(ax.get_xlim()[1], 0.05 * abs(x0)))
        ax.set_ylim(y0, y1)
    ax.set_xlabel("real part [rad/s]")
    ax.set_ylabel("imaginary part [rad/s]")
    ax.grid(True, alpha=0.25)
    if zax is None:
        ax.legend(**_OUTSIDE, fontsize=8, framealpha=0.9)
    else:
        fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", fontsize=8,
                   ncol=4)
    if title:
        ax.set_title(title, fontsize=10)
    if zax is not None:
        for line in ax.get_lines():
            x, y = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
            keep = np.hypot(x, y) <= cut
            if keep.any() and line.get_marker() not in (None, "None", ""):
                zax.plot(x[keep], y[keep], line.get_marker(), color=line.get_color(),
                         ms=line.get_markersize() - 1, mew=1.2, mfc=line.get_markerfacecolor())
        zax.axvline(0.0, color="k", lw=0.6)
        zax.axhline(0.0, color="k", lw=0.4)
        zax.set_xlim(-1.1 * cut, 0.1 * cut)
        zax.set_ylim(-1.1 * cut, 1.1 * cut)
        zax.set_xlabel("real part [rad/s]")
        zax.set_title(f"zoom on the slow poles, |s| <= {cut:.3g} rad/s", fontsize=9)
        zax.grid(True, alpha=0.25)
    _plain(fig)
    return fig


def _zoom_cut(poles) -> float | None:
    """Radius of the slow poles' cluster when the poles' magnitudes have a gap of more
    than 4x (body modes next to wheel hop): where a zoom shows what the full map
    squeezes; None when the map already shows them."""
    mags = np.sort(np.abs(np.asarray(poles, dtype=complex)))
    mags = mags[mags > 0]
    if mags.size < 2:
        return None
    ratio = mags[1:] / mags[:-1]
    k = int(np.argmax(ratio))
    return float(1.25 * mags[k]) if ratio[k] > 4.0 else None
