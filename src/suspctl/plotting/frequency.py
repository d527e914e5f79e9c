"""Frequency-response plots (magnitude, optionally phase) with their loop margins marked.

Moved verbatim from the former ``plotting.py`` (issue 25); :mod:`suspctl.plotting`
re-exports the public names.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ..signals import unit as signal_unit
from .axes import (
    _STYLES,
    _overlap_labels,
    _plain,
    axes_for,
)

__all__ = ["plot_frequency_responses"]


def plot_frequency_responses(curves: dict, title: str | None = None, db: bool = True,
                             phase: bool = True, margins: dict | None = None,
                             ax=None) -> Figure:
    """Bode magnitude (and phase) of several :class:`FrequencyResponse` curves.

    Parameters
    ----------
    curves : dict
        ``{legend label: FrequencyResponse}``; frequency axis in Hz.
    title : str, optional
        Figure title.
    db : bool
        Magnitude in dB (else the linear gain on a log axis).
    phase : bool
        Add a phase panel [deg].
    margins : dict, optional
        ``{label: loop_margins(...)}`` (:func:`suspctl.analysis.loop_margins`) of loop
        transfers among ``curves``: the gain margin is marked on the magnitude at the
        phase crossover, the phase margin on the phase at the gain crossover.
    ax : Axes or (Axes, Axes), optional
        Magnitude (and phase) Axes to draw into.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if not isinstance(curves, dict):
        curves = {"": curves}
    fig, axes = axes_for(ax, 2 if phase else 1, (7.5, 5.2 if phase else 3.2))
    units = set()
    labels = _overlap_labels({lab: (fr.f, fr.response) for lab, fr in curves.items()})
    for i, (lab, fr) in enumerate(curves.items()):
        style = _STYLES[i % len(_STYLES)]
        mag = fr.magnitude_db if db else fr.magnitude
        line, = axes[0].semilogx(fr.f, mag, style, label=labels[lab] or None, lw=1.3)
        if phase:
            axes[1].semilogx(fr.f, fr.phase_deg, style, lw=1.3, color=line.get_color())
        units.add(f"{signal_unit(fr.output)} per {signal_unit(fr.input)}")
        m = (margins or {}).get(lab)
        if m:
            _mark_margins(axes, fr, m, db, phase, line.get_color())
    units.discard("? per ?")  # a loop transfer (inject -> loop): dimensionless
    unit_text = " | ".join(sorted(units))
    if not unit_text:
        axes[0].set_ylabel("loop gain [dB]" if db else "loop gain [-]", fontsize=8)
    else:
        axes[0].set_ylabel(f"magnitude [dB re 1 {unit_text}]" if db
                           else f"magnitude [{unit_text}]", fontsize=8)
    if phase:
        axes[1].set_ylabel("phase [deg]")
    axes[-1].set_xlabel("frequency [Hz]")
    for a in axes:
        a.grid(True, which="both", alpha=0.3)
    if any(labels.values()):
        axes[0].legend(fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    _plain(fig)
    return fig


def _mark_margins(axes, fr, m: dict, db: bool, phase: bool, color) -> None:
    """Gain-margin and phase-margin markers (dashed lines, text in dB / deg)."""
    f_pc, f_gc = m.get("phase_crossover_hz"), m.get("gain_crossover_hz")
    gm_db, pm = m.get("gain_margin_db"), m.get("phase_margin_deg")
    if f_pc is not None and np.isfinite(f_pc) and f_pc >= 0 and np.isfinite(gm_db):
        mag_at = -gm_db if db else 10 ** (-gm_db / 20)
        f_pc = f_pc if f_pc > 0 else float(fr.f[0])  # crossover at DC: mark the left end
        axes[0].axvline(f_pc, color=color, ls="--", lw=0.8)
        axes[0].axhline(0.0 if db else 1.0, color="0.4", lw=0.6)
        axes[0].annotate("", (f_pc, 0.0 if db else 1.0), xytext=(f_pc, mag_at),
                         arrowprops={"arrowstyle": "<->", "color": color, "lw": 1.0})
        where = "0 Hz" if m.get("phase_crossover_hz") == 0 else f"{f_pc:.3g} Hz"
        axes[0].annotate(f"GM {gm_db:.1f} dB at {where}", (f_pc, mag_at),
                         xytext=(5, -10), textcoords="offset points", fontsize=7, color=color)
    if phase and f_gc is not None and np.isfinite(f_gc) and f_gc > 0 and np.isfinite(pm):
        ph = np.interp(np.log10(f_gc), np.log10(fr.f), fr.phase_deg)
        ref = ph - pm
        axes[1].axvline(f_gc, color=color, ls="--", lw=0.8)
        axes[1].axhline(ref, color="0.4", lw=0.6)
        axes[1].annotate("", (f_gc, ref), xytext=(f_gc, ph),
                         arrowprops={"arrowstyle": "<->", "color": color, "lw": 1.0})
        axes[1].annotate(f"PM {pm:.1f}° at {f_gc:.3g} Hz", (f_gc, ph), xytext=(5, 5),
                         textcoords="offset points", fontsize=7, color=color)
