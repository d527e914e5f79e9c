"""Figures from results.  Plotting never computes a result and never shows a window.

Every function returns a :class:`matplotlib.figure.Figure` built without pyplot (no
global state, no interactive backend: rendering to a file uses Agg), with units on
every axis.  Convert with :func:`figure_svg` / :func:`figure_png` for reports.
"""

from __future__ import annotations

import base64
import io

import numpy as np
from matplotlib.figure import Figure

from .signals import label as signal_label
from .signals import unit as signal_unit

__all__ = [
    "plot_responses",
    "plot_frequency_responses",
    "plot_poles",
    "plot_road",
    "plot_pareto",
    "plot_scatter",
    "plot_limits",
    "plot_gain_studies",
    "figure_svg",
    "figure_png",
]

_ANGLE_TO_DEG = {"rad": ("deg", np.degrees(1.0)), "rad/s": ("deg/s", np.degrees(1.0)),
                 "rad/s²": ("deg/s²", np.degrees(1.0))}


def _scale(name: str, degrees: bool) -> tuple[float, str]:
    u = signal_unit(name)
    if degrees and u in _ANGLE_TO_DEG:
        new, k = _ANGLE_TO_DEG[u]
        return k, new
    return 1.0, u


def plot_responses(responses: dict, outputs: list[str], title: str | None = None,
                   degrees: bool = True, t_range=None, figsize=None) -> Figure:
    """Time histories of ``outputs`` for several responses (one axis per output).

    Parameters
    ----------
    responses : dict
        ``{legend label: Response}`` (:class:`suspctl.sim.Response`).
    outputs : list of str
        Signal names; angles are shown in degrees when ``degrees``.
    """
    n = len(outputs)
    fig = Figure(figsize=figsize or (7.5, 1.9 * n + 0.8), layout="constrained")
    axes = fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0]
    for ax, name in zip(axes, outputs):
        k, u = _scale(name, degrees)
        for lab, resp in responses.items():
            if name in resp:
                ax.plot(resp.t, k * resp[name], label=lab, lw=1.2)
        ax.set_ylabel(f"{signal_label(name, with_unit=False)}\n[{u}]", fontsize=8)
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    if t_range is not None:
        axes[-1].set_xlim(*t_range)
    if len(responses) > 1:
        axes[0].legend(fontsize=8, loc="best")
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def plot_frequency_responses(curves: dict, title: str | None = None, db: bool = True,
                             phase: bool = True) -> Figure:
    """Bode magnitude (and phase) of several :class:`FrequencyResponse` curves.

    ``curves`` maps legend labels to frequency responses; frequency axis in Hz.
    """
    fig = Figure(figsize=(7.5, 5.2 if phase else 3.2), layout="constrained")
    axes = fig.subplots(2 if phase else 1, 1, sharex=True, squeeze=False)[:, 0]
    units = set()
    for lab, fr in curves.items():
        mag = fr.magnitude_db if db else fr.magnitude
        axes[0].semilogx(fr.f, mag, label=lab, lw=1.2)
        if phase:
            axes[1].semilogx(fr.f, fr.phase_deg, lw=1.2)
        units.add(f"{signal_unit(fr.output)} per {signal_unit(fr.input)}")
    unit_text = " | ".join(sorted(units))
    axes[0].set_ylabel(f"magnitude [dB re 1 {unit_text}]" if db else f"magnitude [{unit_text}]",
                       fontsize=8)
    if phase:
        axes[1].set_ylabel("phase [deg]")
    axes[-1].set_xlabel("frequency [Hz]")
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def plot_poles(analyses: dict, title: str | None = None) -> Figure:
    """Pole map of one or more :class:`ModalAnalysis` results, modes named.

    Axes in rad/s: real part (decay rate) and imaginary part (damped frequency).
    """
    fig = Figure(figsize=(7.5, 4.2), layout="constrained")
    ax = fig.subplots()
    markers = "xo+sd^v"
    for k, (lab, an) in enumerate(analyses.items()):
        lam = np.array([m.eigenvalue for m in an.damped])
        ax.plot(lam.real, lam.imag, markers[k % len(markers)], label=lab, ms=7,
                mfc="none" if markers[k % len(markers)] in "osd^v" else None)
        ax.plot(lam.real, -lam.imag, markers[k % len(markers)], color=ax.lines[-1].get_color(),
                ms=7, mfc="none" if markers[k % len(markers)] in "osd^v" else None)
        if k == 0:
            for m in an.damped:
                ax.annotate(m.name, (m.eigenvalue.real, m.eigenvalue.imag), fontsize=7,
                            xytext=(4, 4), textcoords="offset points")
    ax.axvline(0.0, color="k", lw=0.8)
    ax.set_xlabel("real part [rad/s]")
    ax.set_ylabel("imaginary part [rad/s]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)
    return fig


def plot_road(t, signals: dict, title: str | None = None) -> Figure:
    """Road inputs over time: ``signals`` maps input names (``road_fl`` ...) to samples."""
    fig = Figure(figsize=(7.5, 2.6), layout="constrained")
    ax = fig.subplots()
    for name, y in signals.items():
        k = 1000.0 if signal_unit(name) == "m" else 1.0
        ax.plot(t, k * np.asarray(y), label=name, lw=1.1)
    units = {signal_unit(n) for n in signals}
    ax.set_ylabel("road [mm]" if units == {"m"} else f"road [{', '.join(sorted(units))}]")
    ax.set_xlabel("time [s]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, ncol=4)
    if title:
        ax.set_title(title, fontsize=10)
    return fig


def plot_pareto(F: np.ndarray, xlabel: str, ylabel: str, knee=None, others: dict | None = None,
                title: str | None = None) -> Figure:
    """Pareto front ``F`` (n, 2) with an optional knee point and labelled extra points
    (``others = {label: (x, y)}``, e.g. published designs)."""
    fig = Figure(figsize=(6.5, 4.4), layout="constrained")
    ax = fig.subplots()
    F = np.asarray(F, dtype=float)
    order = np.argsort(F[:, 0])
    ax.plot(F[order, 0], F[order, 1], "o-", ms=3, lw=0.8, label="Pareto front")
    if knee is not None:
        ax.plot(knee[0], knee[1], "r*", ms=14, label="knee (chosen)")
    for lab, (x, y) in (others or {}).items():
        ax.plot(x, y, "s", ms=7, mfc="none", label=lab)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)
    return fig


def plot_scatter(points: dict, xlabel: str, ylabel: str, size: dict | None = None,
                 title: str | None = None) -> Figure:
    """Labelled scatter of designs (``points = {label: (x, y)}``), e.g. a comfort vs
    road-holding trade-off; ``size`` optionally encodes a third metric."""
    fig = Figure(figsize=(6.5, 4.4), layout="constrained")
    ax = fig.subplots()
    for lab, (x, y) in points.items():
        s = 40 if size is None else 40 + 400 * size[lab] / max(size.values())
        ax.scatter([x], [y], s=s, label=lab, alpha=0.8)
        ax.annotate(lab, (x, y), fontsize=8, xytext=(5, 5), textcoords="offset points")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    if title:
        ax.set_title(title, fontsize=10)
    return fig


def plot_limits(points: dict, xlabel: str, title: str | None = None) -> Figure:
    """Comfort against the use of the limit set, one marker per design.

    ``points = {label: (comfort, usage, within)}``: ``usage`` is the largest ratio of a
    peak to its limit (travel/stroke, tyre-load ratio/1, force/force limit), so the
    line at 1 is the limit set; filled markers meet every limit, hollow ones do not.
    """
    fig = Figure(figsize=(6.5, 4.4), layout="constrained")
    ax = fig.subplots()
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
    ax.set_xlabel(xlabel)
    ax.set_ylabel("largest peak / limit [-]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    if title:
        ax.set_title(title, fontsize=10)
    return fig


def plot_gain_studies(studies: dict, response_label: str, degrees: bool = True,
                      title: str | None = None) -> Figure:
    """Parametric gain studies (:class:`suspctl.design.PidStudy`): RMS and overshoot of
    the step response against each gain (log axes)."""
    fig = Figure(figsize=(7.5, 5.0), layout="constrained")
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    k = np.degrees(1.0) if degrees else 1.0
    unit = "deg" if degrees else signal_unit(response_label)
    for gain, s in studies.items():
        ax1.loglog(s.values, k * s.rms, "o-", ms=3, label=gain)
        ax2.semilogx(s.values, np.where(np.isfinite(s.overshoot_pct), s.overshoot_pct, np.nan),
                     "o-", ms=3, label=gain)
    ax1.set_ylabel(f"RMS {response_label} [{unit}]")
    ax2.set_ylabel(f"{response_label} overshoot [%]")
    ax2.set_xlabel("gain, others zero [N·m/rad | N·m/(rad·s) | N·m·s/rad]")
    for ax in (ax1, ax2):
        ax.grid(True, which="both", alpha=0.3)
    ax1.legend(fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def figure_svg(fig: Figure, salt: str = "suspctl") -> str:
    """The figure as an inline SVG string: no metadata (no date: the same figure gives
    the same text) and clip-path ids salted by ``salt``, which must differ between
    figures inlined in one page."""
    import matplotlib

    buf = io.StringIO()
    with matplotlib.rc_context({"svg.hashsalt": salt}):
        fig.savefig(buf, format="svg",
                    metadata={"Date": None, "Creator": None, "Format": None, "Type": None})
    text = buf.getvalue()
    start = text.find("<svg")
    return text[start:] if start >= 0 else text


def figure_png(fig: Figure, dpi: int = 110) -> str:
    """The figure as a base64 PNG data URI."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")
